"""Output folders: refuse one that cannot be written or already holds a different run.

A run's folder is identified by the ``summary.json`` in it (assignment, seed, map, config); a sweep's
folder by its ``sweep.json`` (assignment, map, config: a sweep may add seeds to its own folder).
Writing a run into a folder of the *same* run overwrites it; a different run is refused unless the
user forces it. Every check happens before anything is written, so a refused command leaves the
file system as it was.

A killed run leaves at most temporary files (``.trace.mcap.partial``, ``.<name>.<pid>.<hex>.tmp``
of :mod:`legocli.formats.atomic`), never a half-written output; :func:`prepare_run_folder` removes
them when the next run of the folder starts.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from legocli.errors import OutputError

RUN_OUTPUTS = ("summary.json", "OUTPUT.txt", "world.json", "trace.mcap")
"""The files of a run folder; ``summary.json`` first, as it marks a complete run."""
SUMMARY_NAME = "summary.json"
SWEEP_NAME = "sweep.json"
TRACE_PARTIAL_NAME = ".trace.mcap.partial"
"""Where the trace of a run in progress is written (renamed to ``trace.mcap`` when complete)."""
_ATOMIC_TMP_RE = re.compile(r"\.(?P<name>.+)\.(?P<pid>[0-9]+)\.[0-9a-f]+\.tmp")


@dataclass(frozen=True)
class RunIdentity:
    """What makes two runs the same run: their results depend on nothing else.

    Attributes:
        assignment: the assignment number.
        seed: the run's seed (None for a sweep, whose folder holds many seeds).
        map: the map as the summary names it (``summary["map"]``).
        config: ``Config.to_dict()``.
    """

    assignment: int
    seed: int | None
    map: str
    config: dict[str, Any]

    def differences(self, recorded: Any) -> list[str]:
        """How a recorded summary (or a sweep's ``sweep`` section) differs from this run; [] when it is this run."""
        if not isinstance(recorded, dict):
            return ["it is not a legocli result"]
        out = []
        if recorded.get("assignment") != self.assignment:
            out.append(f"assignment {recorded.get('assignment')!r}, not {self.assignment}")
        if self.seed is not None and recorded.get("seed") != self.seed:
            out.append(f"seed {recorded.get('seed')!r}, not {self.seed}")
        if recorded.get("map") != self.map:
            out.append(f"map {recorded.get('map')!r}, not {self.map!r}")
        out.extend(_config_differences(recorded.get("config"), _canonical(self.config)))
        return out


def _canonical(obj: Any) -> Any:
    """``obj`` as it reads back from JSON (tuples become lists)."""
    return json.loads(json.dumps(obj))


def _config_differences(recorded: Any, expected: dict[str, Any]) -> list[str]:
    if recorded == expected:
        return []
    if not isinstance(recorded, dict):
        return ["no configuration"]
    sections = sorted(k for k in set(recorded) | set(expected) if recorded.get(k) != expected.get(k))
    return [f"another configuration ({', '.join(f'config.{k}' for k in sections)})"]


def check_writable_folder(out_dir: str | Path, flag: str = "--out") -> None:
    """Refuse an output folder that cannot be created or written.

    Args:
        out_dir: the folder (it need not exist yet).
        flag: the command-line flag that named it, for the message.

    Raises:
        OutputError: when the path is a file, lies inside a file, or the folder (or the existing
            folder it would be created in) is not writable.
    """
    path = Path(out_dir)
    where = f"{flag} {path}"
    try:
        if path.is_dir():
            if not os.access(path, os.W_OK | os.X_OK):
                raise OutputError(f"{where}: the folder is not writable")
            return
        if path.exists():
            raise OutputError(f"{where}: is a file, expected a folder")
        if path.is_symlink():
            raise OutputError(f"{where}: is a broken symbolic link, expected a folder")
        ancestor = path.absolute().parent
        while not ancestor.exists() and not ancestor.is_symlink() and ancestor != ancestor.parent:
            ancestor = ancestor.parent
    except (OSError, ValueError) as err:
        raise OutputError(f"{where}: not a usable folder ({_reason(err)})") from None
    if not ancestor.is_dir():
        raise OutputError(f"{where}: cannot create the folder, {ancestor} is not a folder")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputError(f"{where}: cannot create the folder, {ancestor} is not writable")


def _reason(err: BaseException) -> str:
    return err.strerror if isinstance(err, OSError) and err.strerror else str(err)


def _read_json(path: Path) -> tuple[bool, Any]:
    """(exists, content); content is None when the file exists but is not JSON."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return False, None
    except (OSError, UnicodeDecodeError):
        return True, None
    try:
        return True, json.loads(text)
    except ValueError:
        return True, None


def check_previous_run(out_dir: str | Path, identity: RunIdentity, force: bool, flag: str = "--out") -> bool:
    """Refuse a run folder that holds another run's ``summary.json``, unless ``force``.

    Returns:
        True when the folder holds a previous run (the same one, or another one that ``force``
        allows to overwrite); False when it holds none.

    Raises:
        OutputError: when it holds a different run (or an unreadable summary) and ``force`` is False.
    """
    exists, summary = _read_json(Path(out_dir) / SUMMARY_NAME)
    if not exists:
        return False
    differences = identity.differences(summary) if summary is not None else ["its summary.json is not JSON"]
    if differences and not force:
        raise OutputError(
            f"{flag} {out_dir}: the folder holds a different run ({'; '.join(differences)}); "
            "use --force to overwrite it, or choose another folder"
        )
    return True


def check_previous_sweep(
    out_dir: str | Path, identity: RunIdentity, force: bool, flag: str = "--out", grid: dict | None = None
) -> None:
    """Refuse a sweep folder whose ``sweep.json`` belongs to another sweep (assignment, map, config, grid).

    Args:
        grid: the sweep's ``{key: [values]}`` (its cells' folders hold other settings under another grid).

    Raises:
        OutputError: when it does and ``force`` is False.
    """
    exists, doc = _read_json(Path(out_dir) / SWEEP_NAME)
    if not exists or force:
        return
    recorded = doc.get("sweep") if isinstance(doc, dict) else None
    differences = identity.differences(recorded) if recorded is not None else ["its sweep.json is not a legocli sweep"]
    if isinstance(recorded, dict) and _canonical(recorded.get("grid") or {}) != _canonical(grid or {}):
        differences.append(f"grid {recorded.get('grid') or {}}, not {grid or {}}")
    if differences:
        raise OutputError(
            f"{flag} {out_dir}: the folder holds a different sweep ({'; '.join(differences)}); "
            "use --force to overwrite it, or choose another folder"
        )


def stale_temporary_files(out_dir: str | Path) -> list[Path]:
    """Temporary files a killed run left in a folder: the partial trace, atomic writes of dead processes."""
    folder = Path(out_dir)
    if not folder.is_dir():
        return []
    found = []
    for path in sorted(folder.iterdir()):
        if path.name == TRACE_PARTIAL_NAME:
            found.append(path)
            continue
        match = _ATOMIC_TMP_RE.fullmatch(path.name)
        if match and match["name"] in RUN_OUTPUTS and not _alive(int(match["pid"])):
            found.append(path)
    return found


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True  # another user's live process, or a pid no process can have: leave its file
    return True


def prepare_run_folder(out_dir: str | Path, identity: RunIdentity, force: bool = False, flag: str = "--out") -> None:
    """Check a run folder, then make it ready: stale temporary files and a previous run's outputs go.

    The previous run's ``summary.json`` is removed first, so a run killed after this point leaves a
    folder without a summary (no complete run), never one that mixes two runs' files.

    Raises:
        OutputError: for a folder that cannot be written or holds a different run (nothing is
            changed then), or when removing the old files fails.
    """
    check_writable_folder(out_dir, flag)
    previous = check_previous_run(out_dir, identity, force, flag)
    folder = Path(out_dir)
    try:
        for path in stale_temporary_files(folder):
            path.unlink(missing_ok=True)
        if previous:
            for name in RUN_OUTPUTS:
                (folder / name).unlink(missing_ok=True)
    except OSError as err:
        raise OutputError(f"{flag} {out_dir}: cannot remove old files ({_reason(err)})") from None
