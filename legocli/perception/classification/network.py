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
the 11 classes.
"""

from __future__ import annotations

import torch
from torch import nn

from legocli.catalog import NUM_CLASSES
from legocli.perception.classification.crops import CROP_HEIGHT_PX, CROP_WIDTH_PX, HEIGHT_UNIT_M, SIDE_CROP_PX

HEIGHT_SCALE_M = 0.06
"""Height giving 1.0 in the height channel, metres."""
TOP_WIDTHS = (16, 32, 64, 64)
"""Output channels of the top branch's four convolutions."""
SIDE_WIDTHS = (16, 32, 32)
"""Output channels of the side branch's three convolutions."""
HIDDEN = 64
"""Width of the hidden linear layer."""
LUMA = (0.299, 0.587, 0.114)
"""ITU-R BT.601 luma weights of red, green and blue."""


def _conv(c_in: int, c_out: int, kernel: int, stride: int = 1) -> list[nn.Module]:
    return [
        nn.Conv2d(c_in, c_out, kernel, stride=stride, padding=kernel // 2, bias=False),
        nn.BatchNorm2d(c_out),
        nn.ReLU(inplace=True),
    ]


class BrickCnn(nn.Module):
    """Top crop and side crop -> class logits (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__()
        t1, t2, t3, t4 = TOP_WIDTHS
        self.top = nn.Sequential(
            *_conv(2, t1, 5, stride=2),
            *_conv(t1, t2, 3),
            nn.MaxPool2d(2),
            *_conv(t2, t3, 3),
            nn.MaxPool2d(2),
            *_conv(t3, t4, 3),
            nn.Flatten(),
        )
        s1, s2, s3 = SIDE_WIDTHS
        self.side = nn.Sequential(
            *_conv(2, s1, 5, stride=2),
            *_conv(s1, s2, 3),
            nn.MaxPool2d(2),
            *_conv(s2, s3, 3),
            nn.MaxPool2d(2),
            nn.Flatten(),
        )
        top_features = t4 * (CROP_HEIGHT_PX // 8) * (CROP_WIDTH_PX // 8)
        side_features = s3 * (SIDE_CROP_PX // 8) ** 2
        self.head = nn.Sequential(
            nn.Linear(top_features + side_features, HIDDEN),
            nn.ReLU(inplace=True),
            nn.Dropout(0.2),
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
