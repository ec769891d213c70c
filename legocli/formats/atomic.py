"""Atomic file writes: a reader sees the old file or the new one, never half of one.

The text goes to a temporary file in the same folder (so the final rename stays on one file
system), is flushed and fsync'ed, then :func:`os.replace` puts it in place; the folder is fsync'ed
too so the rename survives a crash. JSON is canonical (sorted keys, two-space indent, floats as
Python's shortest round-trip repr, ASCII only), so the same data always gives the same bytes.
"""

from __future__ import annotations

import json
import os
import secrets
from pathlib import Path
from typing import Any


def dumps_json(obj: Any) -> str:
    """Canonical JSON text of ``obj``, ending with a newline.

    Raises:
        ValueError: for NaN or infinite floats (JSON has no such numbers).
        TypeError: for values JSON cannot hold.
    """
    return json.dumps(obj, sort_keys=True, indent=2, allow_nan=False, ensure_ascii=True) + "\n"


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` as UTF-8 to ``path`` atomically, with the line ends exactly as given.

    The parent folder must exist. The new file gets the usual permissions (0666 minus the umask).

    Raises:
        OSError: when the folder cannot be written; no partial file is left behind.
    """
    write_bytes_atomic(path, text.encode("utf-8"))


def write_bytes_atomic(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`write_text_atomic`).

    Raises:
        OSError: when the folder cannot be written; no partial file is left behind.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    # os.open with mode 0o666 lets the kernel apply the umask, unlike tempfile's fixed 0o600.
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_folder(path.parent)


def write_json_atomic(path: str | Path, obj: Any) -> None:
    """Write :func:`dumps_json` of ``obj`` to ``path`` atomically.

    Raises:
        ValueError: for NaN or infinite floats (nothing is written).
        TypeError: for values JSON cannot hold (nothing is written).
        OSError: when the folder cannot be written.
    """
    write_text_atomic(path, dumps_json(obj))


def _fsync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return  # some platforms (Windows) cannot open a folder; the rename is still atomic there
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems refuse fsync on a folder; the data itself is already synced
    finally:
        os.close(fd)
