"""A private Xvfb display for the GUI tests, and a screenshot of it (libX11 through ctypes).

``Xvfb`` comes from Debian's ``xvfb`` package (``.ci/run`` installs it); without it the tests that
need a display are skipped.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import shutil
import subprocess
from contextlib import contextmanager

import numpy as np

SCREEN = (1280, 800)


@contextmanager
def xvfb_display():
    """Start ``Xvfb`` on a free display number; yields its name (``:N``); stops it afterwards."""
    read_fd, write_fd = os.pipe()
    w, h = SCREEN
    proc = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write_fd), "-screen", "0", f"{w}x{h}x24", "-nolisten", "tcp"],
        pass_fds=(write_fd,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write_fd)
    try:
        with os.fdopen(read_fd) as f:
            number = f.readline().strip()
        if not number:
            raise RuntimeError("Xvfb did not start")
        yield f":{number}"
    finally:
        proc.terminate()
        proc.wait(10)


def have_xvfb() -> bool:
    """Whether Xvfb and libX11 are here."""
    return shutil.which("Xvfb") is not None and ctypes.util.find_library("X11") is not None


class _XImage(ctypes.Structure):
    _fields_ = [
        ("width", ctypes.c_int),
        ("height", ctypes.c_int),
        ("xoffset", ctypes.c_int),
        ("format", ctypes.c_int),
        ("data", ctypes.c_void_p),
        ("byte_order", ctypes.c_int),
        ("bitmap_unit", ctypes.c_int),
        ("bitmap_bit_order", ctypes.c_int),
        ("bitmap_pad", ctypes.c_int),
        ("depth", ctypes.c_int),
        ("bytes_per_line", ctypes.c_int),
        ("bits_per_pixel", ctypes.c_int),
    ]


def screenshot(display: str) -> np.ndarray:
    """The whole screen of ``display`` as an RGB image (H, W, 3) uint8 (24-bit TrueColor screens)."""
    x11 = ctypes.CDLL(ctypes.util.find_library("X11"))
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x11.XDefaultRootWindow.restype = ctypes.c_ulong
    x11.XDefaultRootWindow.argtypes = [ctypes.c_void_p]
    x11.XGetImage.restype = ctypes.POINTER(_XImage)
    x11.XGetImage.argtypes = [ctypes.c_void_p, ctypes.c_ulong] + [ctypes.c_int] * 2 + [ctypes.c_uint] * 2
    x11.XGetImage.argtypes += [ctypes.c_ulong, ctypes.c_int]
    x11.XFree.argtypes = [ctypes.c_void_p]
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    dpy = x11.XOpenDisplay(display.encode())
    if not dpy:
        raise RuntimeError(f"cannot open display {display}")
    try:
        w, h = SCREEN
        image = x11.XGetImage(dpy, x11.XDefaultRootWindow(dpy), 0, 0, w, h, 0xFFFFFFFF, 2)  # ZPixmap
        if not image:
            raise RuntimeError("XGetImage failed")
        img = image.contents
        if img.bits_per_pixel != 32:
            raise RuntimeError(f"expected a 32-bit image, got {img.bits_per_pixel}")
        buf = ctypes.string_at(img.data, img.bytes_per_line * img.height)
        bgrx = np.frombuffer(buf, np.uint8).reshape(img.height, img.bytes_per_line // 4, 4)[:, : img.width]
        rgb = bgrx[:, :, 2::-1].copy()
        x11.XFree(ctypes.cast(img.data, ctypes.c_void_p))
        x11.XFree(ctypes.cast(image, ctypes.c_void_p))
        return rgb
    finally:
        x11.XCloseDisplay(dpy)
