"""The brick CNN's layout as data: widths, kernels, strides and where the pooling goes.

Both networks are built from this description and read the same state dict: the torch one that
trains (:class:`legocli.perception.classification.network.BrickCnn`) and the numpy one that runs in
a mission (:class:`legocli.perception.classification.forward.NumpyBrickCnn`). This module imports
no torch and no numpy.

A branch is a sequence of layers: ``("conv", out_channels, kernel, stride)`` is a convolution
(zero padding ``kernel // 2``, no bias) followed by a batch norm and a ReLU, three torch modules;
``("pool",)`` is a 2 x 2 max pooling, one module. A branch ends with a flatten (C, H, W order).
"""

from __future__ import annotations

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
"""Dropout before the last linear layer (training only; the identity at inference)."""
BATCH_NORM_EPS = 1e-5
"""Epsilon of the batch norms (torch's default for ``BatchNorm2d``)."""

TOP_LAYERS = (
    ("conv", TOP_WIDTHS[0], 5, 2),
    ("conv", TOP_WIDTHS[1], 3, 1),
    ("pool",),
    ("conv", TOP_WIDTHS[2], 3, 1),
    ("pool",),
    ("conv", TOP_WIDTHS[3], 3, 1),
)
"""The top branch on a 40 x 64 crop: to 20 x 32, then 10 x 16, then 5 x 8."""
SIDE_LAYERS = (
    ("conv", SIDE_WIDTHS[0], 5, 2),
    ("conv", SIDE_WIDTHS[1], 3, 1),
    ("pool",),
    ("conv", SIDE_WIDTHS[2], 3, 1),
    ("pool",),
)
"""The side branch on a 32 x 32 crop: to 16 x 16, then 8 x 8, then 4 x 4."""
TOP_FEATURES = TOP_WIDTHS[-1] * (CROP_HEIGHT_PX // 8) * (CROP_WIDTH_PX // 8)
"""Length of the top branch's flattened output."""
SIDE_FEATURES = SIDE_WIDTHS[-1] * (SIDE_CROP_PX // 8) ** 2
"""Length of the side branch's flattened output."""
HEAD_HIDDEN_INDEX, HEAD_OUTPUT_INDEX = 0, 3
"""Indices of the two linear layers in the head's ``Sequential`` (linear, ReLU, dropout, linear)."""


def module_indices(layers) -> list[int]:
    """Index in the torch ``Sequential`` of each layer's first module (a conv takes three, a pool one)."""
    out, index = [], 0
    for layer in layers:
        out.append(index)
        index += 3 if layer[0] == "conv" else 1
    return out


def state_keys() -> list[str]:
    """The names of the network's state dict (parameters and batch-norm buffers), in torch's order."""
    keys = []
    for name, layers in (("top", TOP_LAYERS), ("side", SIDE_LAYERS)):
        for layer, index in zip(layers, module_indices(layers), strict=True):
            if layer[0] == "conv":
                keys.append(f"{name}.{index}.weight")
                norm = ("weight", "bias", "running_mean", "running_var", "num_batches_tracked")
                keys += [f"{name}.{index + 1}.{p}" for p in norm]
    return keys + [f"head.{i}.{p}" for i in (HEAD_HIDDEN_INDEX, HEAD_OUTPUT_INDEX) for p in ("weight", "bias")]
