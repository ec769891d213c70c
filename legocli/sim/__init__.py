"""The only package that imports pybullet: scene, robot, cameras, grasp constraint, stepping.

pybullet's C module prints ``pybullet build time: ...`` when it is first imported, on every run and in
every sweep worker, even with ``--quiet``. Every module of this package imports pybullet after this
file ran, so importing it here once, with the process's stdout and stderr sent to the null device,
keeps the banner out of every output; later ``import pybullet`` statements find the loaded module.
"""

from __future__ import annotations

import ctypes
import os
import sys


def _flush_c_stdio() -> None:
    # What the C library still buffers must reach the null device before the descriptors are put back.
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # no C library to ask (e.g. Windows): nothing buffered there
        pass


def _import_pybullet_quietly() -> None:
    if "pybullet" in sys.modules:
        return
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:
            stream.flush()
    saved = []
    try:
        null = os.open(os.devnull, os.O_WRONLY)
    except OSError:
        null = None
    try:
        if null is not None:
            for fd in (1, 2):
                try:
                    saved.append((fd, os.dup(fd)))
                    os.dup2(null, fd)
                except OSError:  # that descriptor is closed: nothing to hide there
                    pass
        import pybullet  # noqa: F401 - loaded once, quietly, for the modules of this package
    finally:
        _flush_c_stdio()
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        if null is not None:
            os.close(null)


_import_pybullet_quietly()
