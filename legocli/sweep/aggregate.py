"""Aggregate statistics of a sweep: pure functions from per-seed summaries to numbers.

Nothing here reads files, prints or depends on the machine, except the ``timing`` section, which
gathers the wall-clock fields (:data:`legocli.formats.summary_fields.WALL_CLOCK_FIELDS`) so that the rest
of the aggregate is identical for the same seeds whatever ran them.

Sources: the Wilson score interval is from E. B. Wilson, "Probable inference, the law of
succession, and statistical inference", JASA 22 (1927); percentiles interpolate linearly between
order statistics (Hyndman & Fan's definition 7, numpy's default); the interval of a mean is
Student's t interval, with the t distribution's closed form for whole degrees of freedom
(Abramowitz & Stegun, Handbook of Mathematical Functions, 26.7.3-5).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Sequence

from legocli.catalog import NUM_CLASSES, brick

Z_95 = 1.959963984540054
"""Standard normal quantile of 0.975: a two-sided 95 % interval."""

FAILED_STATUSES = ("failed", "timeout")
"""Row statuses of seeds whose episode produced no summary."""


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion.

    Args:
        successes: number of successes, ``0 <= successes <= n``.
        n: number of trials; 0 gives the uninformative ``(0, 1)``.
        z: normal quantile of the interval (default: 95 %).

    Returns:
        ``(low, high)``, both in [0, 1].
    """
    if not 0 <= successes <= n:
        raise ValueError(f"successes must be in [0, {n}], got {successes}")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    z2n = z * z / n
    centre = (p + z2n / 2.0) / (1.0 + z2n)
    half = z / (1.0 + z2n) * math.sqrt(p * (1.0 - p) / n + z2n / (4.0 * n))
    # At 0/n and n/n the bound is exactly 0 or 1; say so rather than leave a rounding error.
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high


def percentile(values: Sequence[float], q: float) -> float:
    """The ``q``-th percentile (0-100) with linear interpolation between order statistics.

    Raises:
        ValueError: for no values or ``q`` outside [0, 100].
    """
    if not values:
        raise ValueError("percentile of no values")
    if not 0.0 <= q <= 100.0:
        raise ValueError(f"q must be in [0, 100], got {q}")
    ordered = sorted(values)
    pos = (len(ordered) - 1) * q / 100.0
    lo = math.floor(pos)
    hi = min(lo + 1, len(ordered) - 1)
    return ordered[lo] + (ordered[hi] - ordered[lo]) * (pos - lo)


def t_within(t: float, df: int) -> float:
    """P(|T| <= t) for Student's t with ``df`` (whole, >= 1) degrees of freedom, ``t >= 0``."""
    theta = math.atan(t / math.sqrt(df))
    c2 = math.cos(theta) ** 2
    term, total = 1.0, 1.0
    if df % 2:  # odd: 2/pi (theta + sin cos (1 + 2/3 cos^2 + 2*4/(3*5) cos^4 + ...))
        for k in range(1, (df - 1) // 2):
            term *= c2 * (2 * k) / (2 * k + 1)
            total += term
        inner = math.sin(theta) * math.cos(theta) * total if df > 1 else 0.0
        return 2.0 / math.pi * (theta + inner)
    for k in range(1, df // 2):  # even: sin (1 + 1/2 cos^2 + 1*3/(2*4) cos^4 + ...)
        term *= c2 * (2 * k - 1) / (2 * k)
        total += term
    return math.sin(theta) * total


def t_quantile_95(df: int) -> float:
    """The t with ``P(|T| <= t) = 0.95`` for ``df`` degrees of freedom (12.71 for 1, 1.96 for many)."""
    if df > 100:  # Cornish-Fisher expansion around the normal quantile (A&S 26.7.5): error < 1e-6 here
        z = Z_95
        return z + (z**3 + z) / (4 * df) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)
    lo, hi = 0.0, 1.0
    while t_within(hi, df) < 0.95:
        hi *= 2.0
    for _ in range(100):  # bisection to well below float resolution of the answer
        mid = (lo + hi) / 2.0
        lo, hi = (mid, hi) if t_within(mid, df) < 0.95 else (lo, mid)
    return (lo + hi) / 2.0


def mean_interval(values: Sequence[float]) -> list[float] | None:
    """95 % Student t interval ``[low, high]`` of the mean of the values (None for fewer than 2)."""
    if len(values) < 2:
        return None
    mean = statistics.fmean(values)
    half = t_quantile_95(len(values) - 1) * statistics.stdev(values) / math.sqrt(len(values))
    return [mean - half, mean + half]


def describe(values: Iterable[float | None]) -> dict:
    """Count, mean (with its 95 % t interval ``ci95``), median, 95th percentile, min and max of the
    values that are not None.

    Every statistic is None when there is no value (``ci95`` also when there is only one).
    """
    vals = [float(v) for v in values if v is not None]
    if not vals:
        return {"n": 0, "mean": None, "ci95": None, "median": None, "p95": None, "min": None, "max": None}
    return {
        "n": len(vals),
        "mean": statistics.fmean(vals),
        "ci95": mean_interval(vals),
        "median": statistics.median(vals),
        "p95": percentile(vals, 95.0),
        "min": min(vals),
        "max": max(vals),
    }


def proportion(successes: int, n: int) -> dict:
    """A proportion with its 95 % Wilson interval (``rate`` None when ``n`` is 0)."""
    return {
        "successes": successes,
        "n": n,
        "rate": successes / n if n else None,
        "wilson95": list(wilson_interval(successes, n)),
    }


def episode_success(summary: dict) -> bool:
    """Did the episode do all its work right?

    In order of preference: the summary's own ``success`` flag; else, when bricks carry
    ``in_right_basket`` (assignments with baskets), the mission completed and every true brick is
    in its basket; else (assignment 1, no baskets) the mission completed and every true brick was
    reported with its right class.
    """
    if isinstance(summary.get("success"), bool):
        return summary["success"]
    truth = [b for b in summary["bricks"] if b.get("true_class") is not None]
    if not summary["completed"]:
        return False
    if any("in_right_basket" in b for b in summary["bricks"]):
        return all(b.get("in_right_basket") is True for b in truth)
    return all(b["correct_class"] for b in truth)


def confusion(summaries: Iterable[dict], n_classes: int = NUM_CLASSES) -> dict:
    """Confusion matrix over every brick of every summary.

    Returns:
        ``matrix[true][estimated]`` counts of matched bricks, ``not_reported[true]`` true bricks the
        robot never reported, ``spurious[estimated]`` reports with no true brick.
    """
    matrix = [[0] * n_classes for _ in range(n_classes)]
    not_reported = [0] * n_classes
    spurious = [0] * n_classes
    for summary in summaries:
        for b in summary["bricks"]:
            true_c, est_c = b.get("true_class"), b.get("estimated_class")
            if true_c is not None and est_c is not None:
                matrix[true_c][est_c] += 1
            elif true_c is not None:
                not_reported[true_c] += 1
            elif est_c is not None:
                spurious[est_c] += 1
    return {"matrix": matrix, "not_reported": not_reported, "spurious": spurious}


def per_class_accuracy(conf: dict) -> list[dict]:
    """Fraction of the true bricks of each class that were reported with that class.

    A brick never reported counts as wrong. Classes with no brick have ``rate`` None.
    """
    rows = []
    for c, counts in enumerate(conf["matrix"]):
        n = sum(counts) + conf["not_reported"][c]
        rows.append({"class": c, "name": brick(c).name, **proportion(counts[c], n)})
    return rows


def route_vs_oracle(summaries: Sequence[dict]) -> dict | None:
    """Route length over the oracle's (shortest possible) route length, when summaries carry both.

    Looks for ``route_length_m`` and ``oracle_route_length_m`` in each summary; None when no
    summary has them (assignments without a route choice).
    """
    pairs = [
        (s["route_length_m"], s["oracle_route_length_m"])
        for s in summaries
        if s.get("route_length_m") is not None and s.get("oracle_route_length_m")
    ]
    if not pairs:
        return None
    ratios = [length / oracle for length, oracle in pairs]
    return {
        "route_length_m": describe(length for length, _ in pairs),
        "ratio_to_oracle": describe(ratios),
        "optimal": proportion(sum(r <= 1.0 + 1e-9 for r in ratios), len(ratios)),
    }


def timing(summaries: Sequence[dict], peak_rss_mib: Iterable[float | None] = ()) -> dict:
    """Wall-clock figures (machine dependent): real-time factor per episode and pooled, memory."""
    mission_s = sum(s["mission_time_s"] for s in summaries)
    wall_s = sum(s["wall_time_s"] for s in summaries)
    peaks = [p for p in peak_rss_mib if p is not None]
    return {
        "real_time_factor": describe(s["real_time_factor"] for s in summaries),
        "pooled_real_time_factor": mission_s / wall_s if wall_s > 0 else None,
        "mission_time_total_s": mission_s,
        "episode_wall_total_s": wall_s,
        "peak_rss_mib_max": max(peaks) if peaks else None,
    }


def aggregate(rows: Sequence[dict], summaries: Sequence[dict]) -> dict:
    """All aggregates of a sweep.

    Args:
        rows: one row per seed that ran (status ``ok``, ``incomplete``, ``failed`` or ``timeout``;
            optional ``peak_rss_mib``).
        summaries: the summaries of the seeds that produced one.

    Returns:
        JSON-ready dict: ``episodes`` (counts), ``success`` (rate with Wilson interval over every
        seed that ran; a failed seed counts as no success), ``kpi`` (each KPI key present:
        :func:`describe`), ``localization_error_m`` (over all bricks), ``classification``,
        ``route`` (or None) and ``timing`` (the only machine-dependent part).
    """
    statuses = [r["status"] for r in rows]
    kpi_keys = sorted({k for s in summaries for k in s.get("kpi", {})})
    conf = confusion(summaries)
    truth = [b for s in summaries for b in s["bricks"] if b.get("true_class") is not None]
    failed_seeds = sum(st in FAILED_STATUSES for st in statuses)
    return {
        "episodes": {
            "ran": len(rows),
            "ok": statuses.count("ok"),
            "incomplete": statuses.count("incomplete"),
            "failed": statuses.count("failed"),
            "timeout": statuses.count("timeout"),
        },
        "success": proportion(sum(episode_success(s) for s in summaries), len(summaries) + failed_seeds),
        "kpi": {k: describe(s["kpi"].get(k) for s in summaries) for k in kpi_keys},
        "localization_error_m": describe(b.get("localization_error_m") for s in summaries for b in s["bricks"]),
        "classification": {
            "accuracy": proportion(sum(bool(b["correct_class"]) for b in truth), len(truth)),
            "per_class": per_class_accuracy(conf),
            "confusion": conf,
        },
        "route": route_vs_oracle(summaries),
        "timing": timing(summaries, (r.get("peak_rss_mib") for r in rows)),
    }


def column_stats(rows: Sequence[dict], columns: Iterable[str]) -> dict:
    """:func:`describe` of each numeric per-seed column (KPI keys are looked up in ``row["kpi"]``).

    Booleans count as 0/1, so the mean of ``success`` is the success rate; missing values are skipped.
    """
    stats = {}
    for col in columns:
        values = [r.get(col, r.get("kpi", {}).get(col)) for r in rows]
        numbers = [float(v) for v in values if isinstance(v, (int, float))]
        if numbers:
            stats[col] = describe(numbers)
    return stats


def deterministic_part(agg: dict) -> dict:
    """The aggregate without its machine-dependent ``timing`` section."""
    return {k: v for k, v in agg.items() if k != "timing"}
