"""The brick CNN: two small convolutional branches, a top crop and a side crop, one head.

Input: stored crops (:mod:`legocli.perception.classification.crops`) as float, uint8 values: the top crop
(N, 4, 40, 64) and the side crop (N, 4, 32, 32; all zeros when there is none). The network turns
each into two channels itself, so training and inference cannot disagree on it:

* height above the floor divided by :data:`HEIGHT_SCALE_M` (the tallest brick is ~1);
* luminance divided by the crop's brightest pixel: brick colour and light intensity drop out,
  shading (light direction on slopes and studs) stays.

Top branch: a 5x5 convolution with stride 2 (to 20 x 32), then 3x3 convolutions with max pooling
(10 x 16, 5 x 8), each with batch norm and ReLU. Side branch: the same on 32 x 32 (16, 8, 4).
Both maps are flattened (position matters: where the slope is with respect to the studs) and go
through two linear layers. About 270 k parameters, ~1.1 MB of float32 weights. Output: logits of
the 11 classes. The layers, widths and parameter names are data in
:mod:`~legocli.perception.classification.layout`.

This torch module is what training fits (:mod:`legocli.learning.train`); a run classifies with the
same network in numpy (:mod:`~legocli.perception.classification.forward`), so it never imports torch.
"""

from __future__ import annotations

import torch
from torch import nn

from legocli.catalog import NUM_CLASSES
from legocli.perception.classification.crops import HEIGHT_UNIT_M
from legocli.perception.classification.layout import (
    DROPOUT,
    HEIGHT_SCALE_M,
    HIDDEN,
    INPUT_CHANNELS,
    LUMA,
    SIDE_FEATURES,
    SIDE_LAYERS,
    TOP_FEATURES,
    TOP_LAYERS,
)


def _branch(layers) -> nn.Sequential:
    """The modules of a branch of :mod:`~legocli.perception.classification.layout`, then a flatten."""
    modules: list[nn.Module] = []
    channels = INPUT_CHANNELS
    for layer in layers:
        if layer[0] == "pool":
            modules.append(nn.MaxPool2d(2))
            continue
        _, width, kernel, stride = layer
        modules += [
            nn.Conv2d(channels, width, kernel, stride=stride, padding=kernel // 2, bias=False),
            nn.BatchNorm2d(width),
            nn.ReLU(inplace=True),
        ]
        channels = width
    return nn.Sequential(*modules, nn.Flatten())


class BrickCnn(nn.Module):
    """Top crop and side crop -> class logits (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__()
        self.top = _branch(TOP_LAYERS)
        self.side = _branch(SIDE_LAYERS)
        self.head = nn.Sequential(
            nn.Linear(TOP_FEATURES + SIDE_FEATURES, HIDDEN),
            nn.ReLU(inplace=True),
            nn.Dropout(DROPOUT),
            nn.Linear(HIDDEN, NUM_CLASSES),
        )
        self.register_buffer("luma", torch.tensor(LUMA).view(1, 3, 1, 1), persistent=False)

    def inputs(self, crops: torch.Tensor) -> torch.Tensor:
        """The two input channels (height, normalised luminance) of stored crops (N, 4, H, W) as float."""
        luma = (crops[:, :3] * self.luma).sum(dim=1, keepdim=True)
        luma = luma / luma.amax(dim=(2, 3), keepdim=True).clamp_min(1.0)
        height = crops[:, 3:4] * (HEIGHT_UNIT_M / HEIGHT_SCALE_M)
        return torch.cat([height, luma], dim=1)

    def forward(self, top: torch.Tensor, side: torch.Tensor) -> torch.Tensor:
        """Logits (N, 11) of top crops (N, 4, 40, 64) and side crops (N, 4, 32, 32), uint8 values as float."""
        features = torch.cat([self.top(self.inputs(top)), self.side(self.inputs(side))], dim=1)
        return self.head(features)


def parameter_count(model: nn.Module) -> int:
    """Number of trained parameters."""
    return sum(p.numel() for p in model.parameters())
