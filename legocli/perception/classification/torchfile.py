"""Reading a ``torch.save`` file of plain data and tensors without importing torch.

A file written by ``torch.save`` is a zip archive: ``<name>/data.pkl`` is a pickle in which every
tensor is a call of ``torch._utils._rebuild_tensor_v2(storage, offset, size, stride, ...)`` and
every storage a persistent id ``("storage", <torch.FloatStorage etc.>, key, location, numel)``
whose bytes are the archive member ``<name>/data/<key>``, in the byte order named by
``<name>/byteorder`` (little-endian when absent). This is the layout every torch since 1.6 writes.

Like ``torch.load(..., weights_only=True)``, the unpickler admits only those few globals (and an
``OrderedDict``), so reading a file runs no code from it. Tensors come back as numpy arrays
(copies, so the archive can be closed). Importing torch costs ~1.7 s of CPU; this costs ~10 ms,
which is what lets a mission run the CNN without torch (:mod:`~legocli.perception.classification.cnn`).
"""

from __future__ import annotations

import collections
import io
import pickle
import zipfile
import zlib
from pathlib import Path

import numpy as np

_STORAGE_DTYPES = {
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
"""torch's storage classes as they are named in the pickle, and their element types."""


_DAMAGE = (zipfile.BadZipFile, zlib.error, pickle.UnpicklingError, EOFError, KeyError, IndexError)
_DAMAGE += (ValueError, TypeError, OverflowError)
"""What reading a damaged archive raises (the zip layer, the unpickler on truncated or odd data)."""


class TorchFileError(ValueError):
    """The file is not a readable ``torch.save`` archive of plain data and tensors."""


class _StorageType:
    """Stands for a ``torch.<X>Storage`` class in the pickle: only its element type matters."""

    def __init__(self, name: str) -> None:
        self.dtype = np.dtype(_STORAGE_DTYPES[name])


def _rebuild_tensor(storage, offset, size, stride, requires_grad=False, backward_hooks=None, metadata=None):
    """A numpy copy of the tensor viewing ``storage`` from ``offset`` with ``size`` and ``stride`` (elements).

    The view is checked to lie inside the storage: a damaged or hostile file must not make
    ``as_strided`` read outside the buffer.
    """
    offset, size, stride = int(offset), tuple(int(n) for n in size), tuple(int(s) for s in stride)
    if len(size) != len(stride) or offset < 0 or min(size, default=1) < 0 or min(stride, default=0) < 0:
        raise TorchFileError(f"tensor of size {size}, stride {stride}, offset {offset} is malformed")
    if 0 not in size:
        last = offset + sum((n - 1) * s for n, s in zip(size, stride, strict=True))
        if last >= storage.size:
            raise TorchFileError(f"tensor of size {size} reaches past its storage of {storage.size} elements")
    strides = tuple(s * storage.itemsize for s in stride)
    return np.array(np.lib.stride_tricks.as_strided(storage[offset:], shape=size, strides=strides))


class _Unpickler(pickle.Unpickler):
    """Unpickles ``data.pkl`` with tensors read from the archive's storages; any other global is refused."""

    def __init__(self, data: bytes, archive: zipfile.ZipFile, prefix: str, byteorder: str) -> None:
        super().__init__(io.BytesIO(data))
        self._archive = archive
        self._prefix = prefix
        self._byteorder = "<" if byteorder == "little" else ">"

    def find_class(self, module: str, name: str):
        if (module, name) == ("collections", "OrderedDict"):
            return collections.OrderedDict
        if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
            return _rebuild_tensor
        if module == "torch" and name in _STORAGE_DTYPES:
            return _StorageType(name)
        raise pickle.UnpicklingError(f"global {module}.{name} is not allowed in a weights file")

    def persistent_load(self, pid):
        if not (isinstance(pid, tuple) and len(pid) == 5 and pid[0] == "storage"):
            raise pickle.UnpicklingError(f"unknown persistent id {pid!r}")
        _, storage_type, key, _location, numel = pid
        if not isinstance(storage_type, _StorageType):
            raise pickle.UnpicklingError(f"unknown storage type {storage_type!r}")
        raw = self._archive.read(f"{self._prefix}/data/{key}")
        dtype = storage_type.dtype.newbyteorder(self._byteorder)
        return np.frombuffer(raw, dtype=dtype, count=int(numel)).astype(storage_type.dtype)


def load(path: str | Path):
    """The object stored in a ``torch.save`` file, with numpy arrays for its tensors.

    Raises:
        TorchFileError: not a zip archive of that layout, a damaged one, or one that needs globals
            beyond plain containers and tensors.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            pickles = [n for n in names if n.endswith("/data.pkl") and n.count("/") == 1]
            if len(pickles) != 1:
                raise TorchFileError("no data.pkl at the top of the archive")
            prefix = pickles[0].split("/")[0]
            byteorder = archive.read(f"{prefix}/byteorder").decode() if f"{prefix}/byteorder" in names else "little"
            return _Unpickler(archive.read(pickles[0]), archive, prefix, byteorder).load()
    except TorchFileError:
        raise
    except _DAMAGE as err:
        raise TorchFileError(f"{type(err).__name__}: {err}") from err
