"""Silencing what PyBullet's C code prints (its build banner on import, every merged link on a load).

No pybullet import here: :mod:`legocli.sim` uses this to import pybullet itself quietly.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys


def _flush_c_stdio() -> None:
    # C's stdout is fully buffered when it is not a terminal (unless Python runs with -u): what the
    # C code printed would otherwise reach the real stdout when the process exits.
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # no C library to ask (e.g. Windows): nothing to flush there
        pass


@contextlib.contextmanager
def native_output_silenced():
    """Send what native code prints to stdout/stderr inside the block to the null device.

    Python-level and C-level streams are flushed before and after, and the file descriptors are
    restored, so legocli's own output (tables on stdout, progress on stderr) stays whole.
    """
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:
            stream.flush()
    _flush_c_stdio()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        _flush_c_stdio()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)
