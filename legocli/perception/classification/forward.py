"""The brick CNN's forward pass without torch, with results that cannot depend on how sums are ordered.

:class:`ExactBrickCnn` runs the network of :mod:`~legocli.perception.classification.layout` in eval
mode from a state dict of numpy arrays (:mod:`~legocli.perception.classification.torchfile` reads
one): each batch norm folded into the convolution before it (``w' = w g / sqrt(v + eps)``,
``b' = b - m g / sqrt(v + eps)``, running mean ``m`` and variance ``v``), dropout the identity,
convolutions as one matrix product over the image's patches (channels last).

Why not just float32 like torch: a float sum's last bits depend on the order of its terms, and the
order of a matrix product's terms depends on the library's blocking and its thread count (numpy's
OpenBLAS runs multi-threaded in a plain run and on one thread in a dask or ray worker, whose
environment sets ``OPENBLAS_NUM_THREADS=1``), so the same crop gave probabilities that differed in
the 10th digit from one sweep executor to another. Here every matrix product is exact instead:

* each product's two operands are put on a grid first, weights per layer, activations per crop:
  ``x`` becomes ``q 2^(e - b)`` with an integer ``|q| <= 2^b`` where ``|x| < 2^e`` (rounded to
  nearest: a power-of-two scaling and a rounding, both exact and elementwise);
* with ``b_x + b_w = 52 - ceil(log2 K)`` bits for a product of ``K`` terms, every term and every
  partial sum is an integer multiple of the grid's step below ``2^52`` steps, which float64 holds
  exactly, so any order of summation, any blocking, thread count or fused multiply-add gives the
  same exact result.

The grids keep 20-23 bits (a relative step of ~1e-6 of each crop's largest activation), about what
float32 keeps, so the probabilities equal torch's to ~1e-6 (tested); everything else (bias, ReLU,
pooling, the input channels) is elementwise float64, which rounds the same everywhere, and the
softmax is taken one value at a time with :func:`math.exp`. The products go through OpenCV's
``gemm`` (one thread, no spinning thread pool as numpy's BLAS has on a busy machine); exactness
does not rest on it.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from legocli.catalog import NUM_CLASSES
from legocli.perception.classification.crops import HEIGHT_UNIT_M
from legocli.perception.classification.layout import (
    BATCH_NORM_EPS,
    HEAD_HIDDEN_INDEX,
    HEAD_OUTPUT_INDEX,
    HEIGHT_SCALE_M,
    LUMA,
    SIDE_LAYERS,
    TOP_LAYERS,
    module_indices,
    parameter_shapes,
)

EXACT_BITS = 52
"""Bits of float64's significand that an exact sum may fill (53 minus one of margin)."""


def grid_bits(terms: int) -> tuple[int, int]:
    """(activation bits, weight bits) for an exact product of ``terms`` terms (see the module docstring)."""
    total = EXACT_BITS - max(terms - 1, 0).bit_length()  # bit_length(K - 1) = ceil(log2 K)
    return total - total // 2, total // 2


def on_grid(x: np.ndarray, bits: int) -> np.ndarray:
    """``x`` (N, ...) rounded, per item of the first axis, to multiples of ``2^(e - bits)`` where ``|x| < 2^e``."""
    largest = np.abs(x).reshape(x.shape[0], -1).max(axis=1)
    scale = np.ldexp(1.0, bits - np.frexp(largest)[1]).reshape((-1,) + (1,) * (x.ndim - 1))
    return np.rint(x * scale) / scale


def exact_product(x: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """``x @ weight`` of grid values (x (M, K) per row's grid, weight (K, O) on one grid): exact."""
    return cv2.gemm(np.ascontiguousarray(x), weight, 1.0, None, 0.0)


def input_channels(crops: np.ndarray) -> np.ndarray:
    """Stored uint8 crops (N, 4, H, W) -> the network's input (N, H, W, 2), channels last, float64.

    The arithmetic of ``BrickCnn.inputs``: height over :data:`HEIGHT_SCALE_M`, then luminance over
    the crop's brightest (at least 1).
    """
    x = crops.astype(np.float64)
    luma = LUMA[0] * x[:, 0] + LUMA[1] * x[:, 1] + LUMA[2] * x[:, 2]
    luma = luma / np.maximum(luma.max(axis=(1, 2), keepdims=True), 1.0)
    height = x[:, 3] * (HEIGHT_UNIT_M / HEIGHT_SCALE_M)
    return np.stack([height, luma], axis=-1)


def _pool(x: np.ndarray) -> np.ndarray:
    """2 x 2 max pooling of (N, H, W, C), an odd last row or column dropped (as ``MaxPool2d(2)``)."""
    h, w = x.shape[1] // 2 * 2, x.shape[2] // 2 * 2
    rows = np.maximum(x[:, 0:h:2, 0:w], x[:, 1:h:2, 0:w])
    return np.maximum(rows[:, :, 0:w:2], rows[:, :, 1:w:2])


class _Conv:
    """One convolution with its batch norm folded in and the ReLU after it, on grid inputs."""

    def __init__(self, weight: np.ndarray, gamma, beta, mean, var, stride: int) -> None:
        out_channels, in_channels, kernel, _ = weight.shape
        scale = gamma / np.sqrt(var + BATCH_NORM_EPS)
        folded = (weight * scale[:, None, None, None]).transpose(2, 3, 1, 0).reshape(-1, out_channels)
        self.input_bits, weight_bits = grid_bits(folded.shape[0])
        self.weight = np.ascontiguousarray(on_grid(folded[None], weight_bits)[0])  # rows in (ky, kx, c) order
        self.bias = beta - mean * scale
        self.kernel, self.stride = kernel, stride

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """(N, H, W, C) -> (N, H', W', O): zero padding ``kernel // 2``, then the product, bias, ReLU."""
        k, s, pad = self.kernel, self.stride, self.kernel // 2
        padded = np.pad(on_grid(x, self.input_bits), ((0, 0), (pad, pad), (pad, pad), (0, 0)))
        n, h, w, c = padded.shape
        h_out, w_out = (h - k) // s + 1, (w - k) // s + 1
        sn, sh, sw, sc = padded.strides
        patches = np.lib.stride_tricks.as_strided(
            padded, (n, h_out, w_out, k, k, c), (sn, sh * s, sw * s, sh, sw, sc), writeable=False
        )
        y = exact_product(patches.reshape(n * h_out * w_out, k * k * c), self.weight) + self.bias
        return np.maximum(y, 0.0).reshape(n, h_out, w_out, -1)


class _Linear:
    """A linear layer on grid inputs: ``x @ W^T + b``."""

    def __init__(self, weight: np.ndarray, bias: np.ndarray) -> None:
        self.input_bits, weight_bits = grid_bits(weight.shape[1])
        self.weight = np.ascontiguousarray(on_grid(weight.T[None], weight_bits)[0])
        self.bias = bias

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return exact_product(on_grid(x, self.input_bits), self.weight) + self.bias


class ExactBrickCnn:
    """The brick CNN in eval mode, from a state dict of numpy arrays with ``BrickCnn``'s names.

    Args:
        state: parameter name -> array (a weights file's ``state_dict``).

    Raises:
        ValueError: a parameter is missing, has the wrong shape, or is not the network's.
    """

    def __init__(self, state: dict) -> None:
        shapes = parameter_shapes()
        if set(state) != set(shapes):
            missing, unknown = sorted(set(shapes) - set(state)), sorted(set(state) - set(shapes))
            raise ValueError(f"missing parameters {missing[:3]}, unknown ones {unknown[:3]}")
        for name, shape in shapes.items():
            if np.shape(state[name]) != shape:
                raise ValueError(f"{name} has shape {np.shape(state[name])}, expected {shape}")
        params = {k: np.asarray(v, dtype=np.float64) for k, v in state.items()}
        self.top = self._branch(params, "top", TOP_LAYERS)
        self.side = self._branch(params, "side", SIDE_LAYERS)
        hidden, output = f"head.{HEAD_HIDDEN_INDEX}", f"head.{HEAD_OUTPUT_INDEX}"
        self.hidden = _Linear(params[f"{hidden}.weight"], params[f"{hidden}.bias"])
        self.output = _Linear(params[f"{output}.weight"], params[f"{output}.bias"])

    @staticmethod
    def _branch(params: dict, name: str, layers) -> list:
        out: list = []
        for layer, index in zip(layers, module_indices(layers), strict=True):
            if layer[0] == "pool":
                out.append(_pool)
                continue
            norm = [params[f"{name}.{index + 1}.{p}"] for p in ("weight", "bias", "running_mean", "running_var")]
            out.append(_Conv(params[f"{name}.{index}.weight"], *norm, stride=layer[3]))
        return out

    @staticmethod
    def _features(crops: np.ndarray, branch: list) -> np.ndarray:
        x = input_channels(crops)
        for layer in branch:
            x = layer(x)
        return x.transpose(0, 3, 1, 2).reshape(x.shape[0], -1)  # flattened in torch's (C, H, W) order

    def logits(self, top: np.ndarray, side: np.ndarray) -> np.ndarray:
        """Logits (N, 11), float64, of uint8 top crops (N, 4, 40, 64) and side crops (N, 4, 32, 32), N >= 1."""
        features = np.concatenate([self._features(top, self.top), self._features(side, self.side)], axis=1)
        return self.output(np.maximum(self.hidden(features), 0.0))


def softmax(logits: np.ndarray) -> np.ndarray:
    """Row-wise softmax of (N, 11) logits, one :func:`math.exp` at a time in a fixed order (float64)."""
    out = np.empty((len(logits), NUM_CLASSES))
    for i, row in enumerate(np.asarray(logits, dtype=np.float64).tolist()):
        top = max(row)
        exps = [math.exp(v - top) for v in row]
        total = 0.0
        for e in exps:
            total += e
        out[i] = [e / total for e in exps]
    return out
