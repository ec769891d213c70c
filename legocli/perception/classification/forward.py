"""The brick CNN's forward pass in numpy: inference without torch.

:class:`NumpyBrickCnn` reads the state dict of :class:`~legocli.perception.classification.network.BrickCnn`
(numpy arrays, as :mod:`~legocli.perception.classification.torchfile` returns them) and runs the
network of :mod:`~legocli.perception.classification.layout` in eval mode. Each batch norm is folded
into the convolution before it (``w' = w g / sqrt(v + eps)``, ``b' = b - m g / sqrt(v + eps)`` with
the running mean ``m`` and variance ``v``); dropout is the identity. The result equals torch's to
~1e-7 in probabilities (float32 throughout, like torch; sums are taken in another order).

Convolutions run as one matrix product over the image's patches (im2col, channels last). The
products go through OpenCV's ``gemm``, not numpy's ``@``: numpy hands products of this size to a
multi-threaded BLAS whose threads, on a machine as busy as a sweep makes it, spin for 20-40 times
the product itself (measured on the old branch: 44 ms against 2.3 ms of CPU per crop).
"""

from __future__ import annotations

import cv2
import numpy as np

from legocli.catalog import NUM_CLASSES
from legocli.perception.classification.crops import HEIGHT_UNIT_M
from legocli.perception.classification.layout import (
    BATCH_NORM_EPS,
    HEAD_HIDDEN_INDEX,
    HEAD_OUTPUT_INDEX,
    HEIGHT_SCALE_M,
    HIDDEN,
    INPUT_CHANNELS,
    LUMA,
    SIDE_FEATURES,
    SIDE_LAYERS,
    TOP_FEATURES,
    TOP_LAYERS,
    module_indices,
    state_keys,
)


def input_channels(crops: np.ndarray) -> np.ndarray:
    """The two input channels (height, luminance over the crop's brightest) of stored crops (N, 4, H, W).

    The same arithmetic as ``BrickCnn.inputs``, in float32.
    """
    x = crops.astype(np.float32)
    luma = np.tensordot(np.asarray(LUMA, np.float32), x[:, :3], axes=([0], [1]))[:, None]
    luma = luma / np.maximum(luma.max(axis=(2, 3), keepdims=True), np.float32(1.0))
    height = x[:, 3:4] * np.float32(HEIGHT_UNIT_M / HEIGHT_SCALE_M)
    return np.concatenate([height, luma], axis=1)


def _linear(x: np.ndarray, weight: np.ndarray, bias: np.ndarray) -> np.ndarray:
    """``x @ weight + bias`` in float32 on one thread; x (M, K), weight (K, N), bias (N,)."""
    return cv2.gemm(np.ascontiguousarray(x, np.float32), weight, 1.0, None, 0.0) + bias


def _conv_relu(x: np.ndarray, weight: np.ndarray, bias: np.ndarray, stride: int) -> np.ndarray:
    """Zero-padded convolution (padding ``kernel // 2``), then ReLU.

    Channels last: x (N, H, W, C); ``weight`` (k * k * C, O) with rows in (ky, kx, c) order;
    returns (N, H', W', O).
    """
    k = round((weight.shape[0] / x.shape[3]) ** 0.5)
    pad = k // 2
    padded = np.pad(x, ((0, 0), (pad, pad), (pad, pad), (0, 0)))
    n, h, w, c = padded.shape
    h_out, w_out = (h - k) // stride + 1, (w - k) // stride + 1
    s_n, s_h, s_w, s_c = padded.strides
    patches = np.lib.stride_tricks.as_strided(
        padded, (n, h_out, w_out, k, k, c), (s_n, s_h * stride, s_w * stride, s_h, s_w, s_c), writeable=False
    )
    out = _linear(patches.reshape(n * h_out * w_out, k * k * c), weight, bias)
    np.maximum(out, 0.0, out=out)
    return out.reshape(n, h_out, w_out, -1)


def _pool(x: np.ndarray) -> np.ndarray:
    """2 x 2 max pooling of (N, H, W, C), an odd last row or column dropped (as ``MaxPool2d(2)``)."""
    h, w = x.shape[1] // 2 * 2, x.shape[2] // 2 * 2
    return np.maximum(
        np.maximum(x[:, 0:h:2, 0:w:2], x[:, 1:h:2, 0:w:2]), np.maximum(x[:, 0:h:2, 1:w:2], x[:, 1:h:2, 1:w:2])
    )


def _array(state: dict, key: str, shape: tuple[int, ...]) -> np.ndarray:
    """``state[key]`` as float32, checked to have ``shape``.

    Raises:
        KeyError: the key is missing.
        ValueError: another shape.
    """
    if key not in state:
        raise KeyError(f"missing {key}")
    value = np.asarray(state[key], dtype=np.float32)
    if value.shape != shape:
        raise ValueError(f"{key} has shape {value.shape}, expected {shape}")
    return value


def _folded_branch(state: dict, name: str, layers) -> list[tuple[np.ndarray, np.ndarray, int] | None]:
    """Per layer of a branch: (weight (k*k*C, O), bias (O,), stride) of a conv with its batch norm folded
    in, or None for a pooling."""
    out: list[tuple[np.ndarray, np.ndarray, int] | None] = []
    channels = INPUT_CHANNELS
    for layer, index in zip(layers, module_indices(layers), strict=True):
        if layer[0] == "pool":
            out.append(None)
            continue
        _, width, kernel, stride = layer
        w = _array(state, f"{name}.{index}.weight", (width, channels, kernel, kernel))
        norm = ("weight", "bias", "running_mean", "running_var")
        gamma, beta, mean, var = (_array(state, f"{name}.{index + 1}.{p}", (width,)) for p in norm)
        scale = gamma / np.sqrt(var + np.float32(BATCH_NORM_EPS))
        folded = (w * scale[:, None, None, None]).transpose(2, 3, 1, 0).reshape(-1, width)
        out.append((np.ascontiguousarray(folded), beta - mean * scale, stride))
        channels = width
    return out


class NumpyBrickCnn:
    """The brick CNN in eval mode, from a state dict of numpy arrays with ``BrickCnn``'s keys.

    Args:
        state: parameter name -> array (the ``state_dict`` of a weights file).

    Raises:
        KeyError: a parameter is missing.
        ValueError: a parameter has the wrong shape, or a name is not the network's.
    """

    def __init__(self, state: dict) -> None:
        unknown = sorted(set(state) - set(state_keys()))
        if unknown:
            raise ValueError(f"unknown parameters {', '.join(unknown[:3])}")
        self.top = _folded_branch(state, "top", TOP_LAYERS)
        self.side = _folded_branch(state, "side", SIDE_LAYERS)
        head = f"head.{HEAD_HIDDEN_INDEX}", f"head.{HEAD_OUTPUT_INDEX}"
        hidden = _array(state, f"{head[0]}.weight", (HIDDEN, TOP_FEATURES + SIDE_FEATURES))
        output = _array(state, f"{head[1]}.weight", (NUM_CLASSES, HIDDEN))
        self.hidden = (np.ascontiguousarray(hidden.T), _array(state, f"{head[0]}.bias", (HIDDEN,)))
        self.output = (np.ascontiguousarray(output.T), _array(state, f"{head[1]}.bias", (NUM_CLASSES,)))

    @staticmethod
    def _features(x: np.ndarray, branch) -> np.ndarray:
        x = np.ascontiguousarray(x.transpose(0, 2, 3, 1))  # channels last while convolving
        for layer in branch:
            x = _pool(x) if layer is None else _conv_relu(x, *layer)
        return x.transpose(0, 3, 1, 2).reshape(x.shape[0], -1)  # flattened in torch's (C, H, W) order

    def logits(self, top: np.ndarray, side: np.ndarray) -> np.ndarray:
        """Logits (N, 11), float32, of uint8 top crops (N, 4, 40, 64) and side crops (N, 4, 32, 32)."""
        features = np.concatenate(
            [self._features(input_channels(top), self.top), self._features(input_channels(side), self.side)], axis=1
        )
        hidden = np.maximum(_linear(features, *self.hidden), 0.0)
        return _linear(hidden, *self.output)


def softmax(logits: np.ndarray) -> np.ndarray:
    """Row-wise softmax of (N, K) logits, in float64."""
    z = np.asarray(logits, dtype=np.float64)
    z = np.exp(z - z.max(axis=1, keepdims=True))
    return z / z.sum(axis=1, keepdims=True)
