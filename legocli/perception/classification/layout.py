"""The brick CNN's layout as data: its layers, widths and parameter names, without torch.

Both implementations of the network read it: :class:`~legocli.perception.classification.network.BrickCnn`
(torch, for training) and :mod:`~legocli.perception.classification.forward` (numpy, what a run
uses), so the two cannot disagree on a width or a parameter's name. See
:mod:`~legocli.perception.classification.network` for what the layers do.

A branch is a tuple of layers: ``("conv", out_channels, kernel, stride)`` is a convolution (zero
padding ``kernel // 2``, no bias) followed by a batch norm and a ReLU, three torch modules;
``("pool",)`` is a 2 x 2 max pooling, one module. Parameters are named as torch names them in
``nn.Sequential``: ``<branch>.<module index>.<parameter>``.
"""

from __future__ import annotations

from legocli.catalog import NUM_CLASSES
from legocli.perception.classification.crops import CROP_HEIGHT_PX, CROP_WIDTH_PX, SIDE_CROP_PX

HEIGHT_SCALE_M = 0.06
"""Height giving 1.0 in the height channel, metres."""
LUMA = (0.299, 0.587, 0.114)
"""ITU-R BT.601 luma weights of red, green and blue."""
INPUT_CHANNELS = 2
"""Channels the network makes of a stored crop: height and normalised luminance."""
TOP_WIDTHS = (16, 32, 64, 64)
"""Output channels of the top branch's four convolutions."""
SIDE_WIDTHS = (16, 32, 32)
"""Output channels of the side branch's three convolutions."""
HIDDEN = 64
"""Width of the hidden linear layer."""
DROPOUT = 0.2
"""Dropout before the output layer while training (the identity at inference)."""
BATCH_NORM_EPS = 1e-5
"""The batch norms' epsilon (torch's default)."""

TOP_LAYERS = (
    ("conv", TOP_WIDTHS[0], 5, 2),
    ("conv", TOP_WIDTHS[1], 3, 1),
    ("pool",),
    ("conv", TOP_WIDTHS[2], 3, 1),
    ("pool",),
    ("conv", TOP_WIDTHS[3], 3, 1),
)
"""The top branch, on (2, 40, 64): to (16, 20, 32), (32, 20, 32), (32, 10, 16), (64, 10, 16), (64, 5, 8), (64, 5, 8)."""
SIDE_LAYERS = (
    ("conv", SIDE_WIDTHS[0], 5, 2),
    ("conv", SIDE_WIDTHS[1], 3, 1),
    ("pool",),
    ("conv", SIDE_WIDTHS[2], 3, 1),
    ("pool",),
)
"""The side branch, on (2, 32, 32): to (16, 16, 16), (32, 16, 16), (32, 8, 8), (32, 8, 8), (32, 4, 4)."""
TOP_FEATURES = TOP_WIDTHS[-1] * (CROP_HEIGHT_PX // 8) * (CROP_WIDTH_PX // 8)
"""Length of the top branch's flattened output (channels, rows, columns)."""
SIDE_FEATURES = SIDE_WIDTHS[-1] * (SIDE_CROP_PX // 8) ** 2
"""Length of the side branch's flattened output."""
HEAD_HIDDEN_INDEX = 0
"""Module index of the head's hidden linear layer (then ReLU, dropout)."""
HEAD_OUTPUT_INDEX = 3
"""Module index of the head's output linear layer."""


def module_indices(layers) -> list[int]:
    """The ``nn.Sequential`` index of each layer's first module (a conv's convolution)."""
    out, index = [], 0
    for layer in layers:
        out.append(index)
        index += 3 if layer[0] == "conv" else 1
    return out


def parameter_shapes() -> dict[str, tuple[int, ...]]:
    """Every trained parameter and batch-norm buffer of the network, by state-dict name, with its shape."""
    shapes: dict[str, tuple[int, ...]] = {}
    for name, layers in (("top", TOP_LAYERS), ("side", SIDE_LAYERS)):
        channels = INPUT_CHANNELS
        for layer, index in zip(layers, module_indices(layers), strict=True):
            if layer[0] != "conv":
                continue
            _, width, kernel, _ = layer
            shapes[f"{name}.{index}.weight"] = (width, channels, kernel, kernel)
            for buffer in ("weight", "bias", "running_mean", "running_var"):
                shapes[f"{name}.{index + 1}.{buffer}"] = (width,)
            shapes[f"{name}.{index + 1}.num_batches_tracked"] = ()
            channels = width
    shapes[f"head.{HEAD_HIDDEN_INDEX}.weight"] = (HIDDEN, TOP_FEATURES + SIDE_FEATURES)
    shapes[f"head.{HEAD_HIDDEN_INDEX}.bias"] = (HIDDEN,)
    shapes[f"head.{HEAD_OUTPUT_INDEX}.weight"] = (NUM_CLASSES, HIDDEN)
    shapes[f"head.{HEAD_OUTPUT_INDEX}.bias"] = (NUM_CLASSES,)
    return shapes
