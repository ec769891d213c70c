"""Comparing a run's folder with a golden one recorded before a change that must not change behaviour.

OUTPUT.txt must be byte for byte the same; world.json too, apart from its ``map`` field (the map's
path or label, which depends on where the map was found; ``map_text`` holds its content and must
match). summary.json must hold every key of the golden one with the same value, apart from the
wall-clock fields, ``command`` and ``map``; keys added since (new config fields, new summary
fields) are allowed.

Usable as a script: ``python tests/golden_compare.py GOLDEN_DIR NEW_DIR`` compares every run folder
(any folder holding an OUTPUT.txt) under GOLDEN_DIR with the same relative folder under NEW_DIR.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

IGNORED_SUMMARY_KEYS = (
    "wall_time_s",
    "setup_wall_time_s",
    "real_time_factor",
    "total_wall_time_s",
    "total_real_time_factor",
    "command",
    "map",
)
"""Top-level summary.json keys that may differ: wall clock, the command line, the map's label."""


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, indent=2, allow_nan=False, ensure_ascii=True) + "\n"


def _subset_differences(golden, new, where: str) -> list[str]:
    """Where ``new`` differs from ``golden``, keys only in ``new`` allowed (recursively)."""
    if isinstance(golden, dict):
        if not isinstance(new, dict):
            return [f"{where}: expected an object, got {new!r}"]
        out = []
        for key, value in golden.items():
            if key not in new:
                out.append(f"{where}.{key}: missing")
            else:
                out += _subset_differences(value, new[key], f"{where}.{key}")
        return out
    if isinstance(golden, list):
        if not isinstance(new, list) or len(new) != len(golden):
            return [f"{where}: expected a list of {len(golden)}, got {new!r}"[:300]]
        out = []
        for i, (g, n) in enumerate(zip(golden, new, strict=True)):
            out += _subset_differences(g, n, f"{where}[{i}]")
        return out
    if type(golden) is not type(new) or golden != new:
        return [f"{where}: expected {golden!r}, got {new!r}"]
    return []


def compare_run(golden_dir: Path, new_dir: Path) -> list[str]:
    """Differences between two run folders (empty when the new one reproduces the golden one)."""
    golden_dir, new_dir = Path(golden_dir), Path(new_dir)
    out = []
    if (golden_dir / "OUTPUT.txt").read_bytes() != (new_dir / "OUTPUT.txt").read_bytes():
        out.append("OUTPUT.txt differs")
    golden_world_text = (golden_dir / "world.json").read_text(encoding="utf-8")
    new_world_text = (new_dir / "world.json").read_text(encoding="utf-8")
    golden_world, new_world = json.loads(golden_world_text), json.loads(new_world_text)
    if _canonical(new_world) != new_world_text:
        out.append("world.json is not in canonical form")
    golden_world.pop("map", None)
    new_world.pop("map", None)
    if _canonical(golden_world) != _canonical(new_world):
        out.append("world.json differs (map label aside)")
    golden_summary = json.loads((golden_dir / "summary.json").read_text(encoding="utf-8"))
    new_summary = json.loads((new_dir / "summary.json").read_text(encoding="utf-8"))
    for key in IGNORED_SUMMARY_KEYS:
        golden_summary.pop(key, None)
    out += _subset_differences(golden_summary, new_summary, "summary")
    return out


def run_folders(root: Path) -> list[Path]:
    """Every folder under ``root`` that holds a run's OUTPUT.txt, relative to ``root``, sorted."""
    return sorted(p.parent.relative_to(root) for p in Path(root).rglob("OUTPUT.txt"))


def main(argv: list[str]) -> int:
    golden_root, new_root = Path(argv[0]), Path(argv[1])
    failed = 0
    folders = run_folders(golden_root)
    for rel in folders:
        diffs = (
            compare_run(golden_root / rel, new_root / rel) if (new_root / rel / "OUTPUT.txt").is_file() else ["missing"]
        )
        print(f"{rel}: {'identical' if not diffs else 'DIFFERENT'}")
        for d in diffs[:10]:
            print(f"    {d}")
        failed += bool(diffs)
    print(f"{len(folders) - failed}/{len(folders)} identical")
    return 1 if failed or not folders else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
