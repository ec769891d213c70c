"""``replay --verify``: does a fresh simulation of the recorded run give the recorded run?

The trace holds everything a run depends on: the configuration and seed (metadata), the map and the
world (attachments). The caller re-runs the episode from :func:`rerun_config` and the trace's map
and world, then :func:`compare` checks every event (simulated time, kind, text) and the final
summary (``/kpi``: per-brick results, stops, KPIs) against the recording. Simulation is
deterministic, so anything but an exact match (to the microsecond for times) is a mismatch.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from legocli.config import Config, config_from_dict
from legocli.errors import ConfigError, TraceFormatError
from legocli.formats.summary_fields import WALL_CLOCK_FIELDS
from legocli.trace.reader import Trace

IGNORED_SUMMARY_KEYS = ("command", "config", *WALL_CLOCK_FIELDS)
"""Summary keys that may differ between a run and its re-run (the re-run writes no trace)."""
TIME_TOLERANCE_S = 1e-6
"""Event times are recorded in nanoseconds and summaries round them to microseconds."""
MAX_REPORTED = 10
"""Differences listed before the rest are only counted."""


@dataclass
class VerifyReport:
    """Outcome of a comparison: ``matched`` is True when nothing differs."""

    events_recorded: int
    events_rerun: int
    summary_compared: bool
    differences: list[str] = field(default_factory=list)

    @property
    def matched(self) -> bool:
        """Whether every event and the final summary match."""
        return not self.differences


def rerun_config(trace: Trace) -> Config:
    """The recorded configuration, with tracing off for the re-run (it changes no simulated value).

    Raises:
        TraceFormatError: when the recorded configuration is not one this legocli understands.
    """
    try:
        cfg = config_from_dict(trace.config)
    except (ConfigError, TypeError, ValueError) as exc:
        raise TraceFormatError(trace.path, None, f"its recorded config cannot be used: {exc}") from None
    return cfg.replace(trace=dataclasses.replace(cfg.trace, enabled=False))


def _plain(value: Any) -> Any:
    """JSON round trip: tuples become lists, so recorded and fresh values compare alike."""
    return json.loads(json.dumps(value))


def _diff(path: str, a: Any, b: Any, out: list[str]) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b), key=str):
            if key not in a:
                out.append(f"{path}.{key}: missing in the trace, {b[key]!r} in the re-run")
            elif key not in b:
                out.append(f"{path}.{key}: {a[key]!r} in the trace, missing in the re-run")
            else:
                _diff(f"{path}.{key}", a[key], b[key], out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} items in the trace, {len(b)} in the re-run")
        for k, (x, y) in enumerate(zip(a, b, strict=False)):
            _diff(f"{path}[{k}]", x, y, out)
    elif _is_number(a) and _is_number(b):
        if not math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12):
            out.append(f"{path}: {a!r} in the trace, {b!r} in the re-run")
    elif a != b or isinstance(a, bool) != isinstance(b, bool):
        out.append(f"{path}: {a!r} in the trace, {b!r} in the re-run")


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def compare(trace: Trace, summary: Mapping[str, Any]) -> VerifyReport:
    """Compare a re-run's summary (summary.json content, with its ``events``) with the trace."""
    recorded = [(e.time_s, e.kind, e.message) for e in trace.events]
    fresh = [(float(e["time_s"]), e["kind"], e["message"]) for e in summary.get("events", [])]
    report = VerifyReport(len(recorded), len(fresh), trace.kpi is not None)
    diffs = report.differences
    for k, (a, b) in enumerate(zip(recorded, fresh, strict=False)):
        if a[1:] != b[1:] or abs(a[0] - b[0]) > TIME_TOLERANCE_S:
            diffs.append(
                f"event {k + 1}: trace has {a[0]:.6f} s {a[1]} {a[2]!r}, re-run has {b[0]:.6f} s {b[1]} {b[2]!r}"
            )
    if len(recorded) != len(fresh):
        diffs.append(f"the trace has {len(recorded)} events, the re-run {len(fresh)}")
    if trace.kpi is not None:
        drop = set(IGNORED_SUMMARY_KEYS)
        old = _plain({k: v for k, v in trace.kpi.get("summary", {}).items() if k not in drop})
        new = _plain({k: v for k, v in summary.items() if k not in drop})
        _diff("summary", old, new, diffs)
    if len(diffs) > MAX_REPORTED:
        extra = len(diffs) - MAX_REPORTED
        del diffs[MAX_REPORTED:]
        diffs.append(f"... and {extra} more difference(s)")
    return report
