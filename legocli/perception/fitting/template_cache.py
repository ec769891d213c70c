"""The top-view templates kept on disk between runs, so each process need not build them (~0.4 s).

The file is ``templates-<key>.npz`` in the user's cache folder: ``$LEGOCLI_CACHE_DIR``, else
``$XDG_CACHE_HOME/legocli``, else ``~/.cache/legocli``; ``LEGOCLI_CACHE_DIR=off`` turns the cache off.
The key is a SHA-256 of everything the templates could depend on: the source of every module of
the legocli package (any change of the code makes a new key), the versions of Python, numpy and
OpenCV and the machine's platform. A cached template is therefore the one this very code would
build here, bit for bit (a test checks it). Arrays only, no pickle: loading runs no code from the
file. A missing, damaged or unwritable file only means building them again.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import platform
import sys
import tempfile
from functools import cache
from pathlib import Path

import cv2
import numpy as np

from legocli.catalog import BRICKS
from legocli.perception.fitting.templates import HeightMap, Template, build_all_templates

FORMAT = 2
"""Version of the file's layout (2: every template's arrays in one ``values`` array, read at once;
1 had one array each, and reading its 216 members took longer than inflating them all)."""
_ARRAYS = ("R_frame_brick", "t_frame_brick_m", "top_m", "low_m", "high_m", "triangles_m")
_PACKAGE = Path(__file__).resolve().parents[2]


def cache_folder() -> Path | None:
    """Where the cache file lives, or None when ``LEGOCLI_CACHE_DIR`` is ``off``."""
    configured = os.environ.get("LEGOCLI_CACHE_DIR")
    if configured is not None:
        return None if configured.strip().lower() == "off" else Path(configured)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "legocli"


def cache_key() -> str:
    """SHA-256 (hex, 24 digits) of the package's sources, the libraries' versions and the platform."""
    digest = hashlib.sha256(f"{FORMAT} {sys.version} {np.__version__} {cv2.__version__}".encode())
    digest.update(platform.platform().encode())
    for path in sorted(_PACKAGE.rglob("*.py")):
        digest.update(path.relative_to(_PACKAGE).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:24]


def _to_arrays(templates) -> dict[str, np.ndarray]:
    chunks, meta, offset = [], [], 0
    for t in templates:
        where = {}
        for name in _ARRAYS:
            value = np.asarray(getattr(t.heights, name) if name in ("top_m", "low_m", "high_m") else getattr(t, name))
            chunks.append(value.astype(np.float64, copy=False).ravel())
            where[name] = [offset, list(value.shape)]
            offset += value.size
        meta.append(
            {
                "brick": t.brick.index,
                "rest": t.rest,
                "pose": t.pose,
                "sizes": [t.size_long_m, t.size_short_m, t.top_m],
                "centre_uv_m": list(t.centre_uv_m),
                "spans_m": [[axis, sign, [list(s) for s in spans]] for (axis, sign), spans in t.spans_m.items()],
                "flags": [t.rectangular, t.turn_symmetric],
                "origin_uv_m": list(t.heights.origin_uv_m),
                "arrays": where,
            }
        )
    # The meta's floats are written as repr, so read back exactly; the arrays' values are float64 already.
    return {"meta": np.array(json.dumps(meta)), "values": np.concatenate(chunks)}


def _from_arrays(data) -> tuple[Template, ...]:
    values = data["values"]
    values.setflags(write=False)  # the templates' arrays are views of it: shared, never written
    out = []
    for m in json.loads(str(data["meta"])):
        a = {
            name: values[start : start + math.prod(shape)].reshape(shape)
            for name, (start, shape) in m["arrays"].items()
        }
        spans = {(axis, sign): tuple(tuple(s) for s in spans) for axis, sign, spans in m["spans_m"]}
        out.append(
            Template(
                brick=BRICKS[m["brick"]],
                rest=m["rest"],
                pose=m["pose"],
                R_frame_brick=a["R_frame_brick"],
                t_frame_brick_m=a["t_frame_brick_m"],
                size_long_m=m["sizes"][0],
                size_short_m=m["sizes"][1],
                top_m=m["sizes"][2],
                centre_uv_m=tuple(m["centre_uv_m"]),
                spans_m=spans,
                rectangular=m["flags"][0],
                turn_symmetric=m["flags"][1],
                heights=HeightMap(tuple(m["origin_uv_m"]), a["top_m"], a["low_m"], a["high_m"]),
                triangles_m=a["triangles_m"],
            )
        )
    return tuple(out)


@cache
def all_templates() -> tuple[Template, ...]:
    """Every class in every resting orientation (:func:`~legocli.perception.fitting.templates.build_all_templates`),
    read from the cache file when there is one for this code, else built and written to it; once per process."""
    return load_or_build(build_all_templates)


def load_or_build(build) -> tuple[Template, ...]:
    """The templates from the cache file, or ``build()``'s (then written to the cache, atomically).

    Args:
        build: makes the templates.
    """
    folder = cache_folder()
    if folder is None:
        return build()
    path = folder / f"templates-{cache_key()}.npz"
    try:
        with np.load(path, allow_pickle=False) as data:
            return _from_arrays(data)
    except (OSError, ValueError, KeyError, IndexError, TypeError, json.JSONDecodeError):
        pass  # none yet, or damaged: build them
    templates = build()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".templates-", suffix=".npz", delete=False) as tmp:
            np.savez_compressed(tmp, **_to_arrays(templates))
        os.replace(tmp.name, path)
    except OSError:
        pass  # a read-only home: the run goes on with the built templates
    return templates
