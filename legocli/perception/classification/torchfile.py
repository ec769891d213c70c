"""Reading a ``torch.save`` file of plain data and tensors without importing torch.

``torch.save`` (torch 1.6 and later) writes a zip archive with one top folder ``<name>/``:
``data.pkl`` is a pickle of the saved object in which each tensor is a call
``torch._utils._rebuild_tensor_v2(storage, offset, size, stride, requires_grad, hooks[, metadata])``
and each storage a persistent id ``("storage", torch.<X>Storage, key, location, numel)`` whose bytes
are the member ``<name>/data/<key>``, in the byte order of ``<name>/byteorder`` (little when absent).

The unpickler admits only those globals and ``collections.OrderedDict``, as
``torch.load(..., weights_only=True)`` admits plain data, so reading a file runs no code of it.
Tensors come back as numpy arrays of their own (the archive can be closed). Importing torch costs
~2 s of CPU; reading the shipped weights this way ~10 ms.
"""

from __future__ import annotations

import collections
import io
import pickle
import zipfile
import zlib
from pathlib import Path

import numpy as np

STORAGE_DTYPES = {
    "FloatStorage": np.float32,
    "DoubleStorage": np.float64,
    "HalfStorage": np.float16,
    "LongStorage": np.int64,
    "IntStorage": np.int32,
    "ShortStorage": np.int16,
    "CharStorage": np.int8,
    "ByteStorage": np.uint8,
    "BoolStorage": np.bool_,
}
"""torch's storage classes, as the pickle names them, and their element types."""
_DAMAGED = (zipfile.BadZipFile, zlib.error, pickle.UnpicklingError, EOFError, KeyError, IndexError)
_DAMAGED += (ValueError, TypeError, OverflowError, AttributeError)
"""What reading a damaged archive raises (the zip layer, the unpickler on truncated or odd data)."""


class TorchFileError(ValueError):
    """The file is not a readable ``torch.save`` archive of plain data and tensors."""


class _Storage:
    """Stands for a ``torch.<X>Storage`` class in the pickle: only its element type matters."""

    def __init__(self, name: str) -> None:
        self.dtype = np.dtype(STORAGE_DTYPES[name])


def _rebuild_tensor(storage, offset, size, stride, requires_grad=False, hooks=None, metadata=None) -> np.ndarray:
    """A numpy copy of the tensor that views ``storage`` from ``offset`` with ``size`` and ``stride`` (elements).

    The view is checked to lie inside the storage first: a damaged file must not make the strided
    view read outside its buffer.
    """
    offset, size, stride = int(offset), tuple(int(n) for n in size), tuple(int(s) for s in stride)
    if len(size) != len(stride) or offset < 0 or min(size, default=1) < 0 or min(stride, default=0) < 0:
        raise TorchFileError(f"a tensor of size {size}, stride {stride} and offset {offset} is malformed")
    if 0 not in size:
        last = offset + sum((n - 1) * s for n, s in zip(size, stride, strict=True))
        if last >= storage.size:
            raise TorchFileError(f"a tensor of size {size} reaches past its storage of {storage.size} elements")
    strides = tuple(s * storage.itemsize for s in stride)
    return np.array(np.lib.stride_tricks.as_strided(storage[offset:], shape=size, strides=strides))


class _Unpickler(pickle.Unpickler):
    """Unpickles ``data.pkl``, tensors read from the archive's storages; any other global is refused."""

    def __init__(self, archive: zipfile.ZipFile, prefix: str, byteorder: str) -> None:
        super().__init__(io.BytesIO(archive.read(f"{prefix}/data.pkl")))
        self._archive = archive
        self._prefix = prefix
        self._byteorder = "<" if byteorder == "little" else ">"

    def find_class(self, module: str, name: str):
        if (module, name) == ("collections", "OrderedDict"):
            return collections.OrderedDict
        if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
            return _rebuild_tensor
        if module == "torch" and name in STORAGE_DTYPES:
            return _Storage(name)
        raise pickle.UnpicklingError(f"global {module}.{name} is not allowed in a weights file")

    def persistent_load(self, pid):
        if not (isinstance(pid, tuple) and len(pid) == 5 and pid[0] == "storage"):
            raise pickle.UnpicklingError(f"unknown persistent id {pid!r}")
        _, storage, key, _location, numel = pid
        if not isinstance(storage, _Storage):
            raise pickle.UnpicklingError(f"unknown storage type {storage!r}")
        raw = self._archive.read(f"{self._prefix}/data/{key}")
        stored = np.frombuffer(raw, dtype=storage.dtype.newbyteorder(self._byteorder), count=int(numel))
        return stored.astype(storage.dtype)


def load(path: str | Path):
    """The object saved in a ``torch.save`` file, with numpy arrays for its tensors.

    Raises:
        TorchFileError: not a zip archive of that layout, a damaged one, or one that needs globals
            beyond plain containers and tensors.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            pickles = [n for n in names if n.count("/") == 1 and n.endswith("/data.pkl")]
            if len(pickles) != 1:
                raise TorchFileError("no data.pkl at the top of the archive")
            prefix = pickles[0].split("/")[0]
            order_name = f"{prefix}/byteorder"
            byteorder = archive.read(order_name).decode("ascii").strip() if order_name in names else "little"
            return _Unpickler(archive, prefix, byteorder).load()
    except TorchFileError:
        raise
    except _DAMAGED as err:
        raise TorchFileError(f"{type(err).__name__}: {err}") from err
