"""Known answers for the sweep's statistics: Wilson interval, percentiles, confusion, success."""

import pytest

from legocli.catalog import NUM_CLASSES
from legocli.formats.sweep_tables import aggregate_rows
from legocli.sweep.aggregate import (
    aggregate,
    column_stats,
    confusion,
    describe,
    deterministic_part,
    episode_success,
    per_class_accuracy,
    percentile,
    route_vs_oracle,
    t_quantile_95,
    wilson_interval,
)


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        (8, 10, 0.490, 0.943),
        (5, 10, 0.237, 0.763),
        (0, 10, 0.000, 0.278),
        (10, 10, 0.722, 1.000),
        (1, 1, 0.207, 1.000),
        (45, 50, 0.786, 0.957),
    ],
)
def test_wilson_interval_known_answers(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=5e-4)
    assert hi == pytest.approx(high, abs=5e-4)


def test_wilson_interval_edges():
    assert wilson_interval(0, 0) == (0.0, 1.0)
    assert wilson_interval(10, 10)[1] == 1.0 and wilson_interval(0, 10)[0] == 0.0
    lo, hi = wilson_interval(3, 7)
    assert 0.0 <= lo < 3 / 7 < hi <= 1.0
    with pytest.raises(ValueError):
        wilson_interval(4, 3)


def test_percentile_interpolates_linearly():
    values = list(range(1, 11))
    assert percentile(values, 95) == pytest.approx(9.55)
    assert percentile(values, 50) == pytest.approx(5.5)
    assert percentile(values, 0) == 1
    assert percentile(values, 100) == 10
    assert percentile([7.0], 95) == 7.0
    assert percentile([3, 1, 2], 50) == 2
    with pytest.raises(ValueError):
        percentile([], 50)


def test_describe_skips_none_and_reports_empty():
    d = describe([4.0, None, 1.0, 2.0, 3.0])
    # The mean's 95 % t interval: 2.5 +- t(0.975, 3) * s / sqrt(4), t = 3.182446, s = 1.290994.
    ci = [pytest.approx(2.5 - 2.054260, abs=1e-5), pytest.approx(2.5 + 2.054260, abs=1e-5)]
    assert d == {"n": 4, "mean": 2.5, "ci95": ci, "median": 2.5, "p95": pytest.approx(3.85), "min": 1.0, "max": 4.0}
    empty = {"n": 0, "mean": None, "ci95": None, "median": None, "p95": None, "min": None, "max": None}
    assert describe([None]) == empty
    assert describe([3.0])["ci95"] is None  # one value: no spread to tell


@pytest.mark.parametrize(
    "df, t",
    # Student's t, 0.975 quantile (any table, e.g. NIST/SEMATECH e-Handbook 1.3.6.7.2).
    [(1, 12.706), (2, 4.303), (3, 3.182), (4, 2.776), (5, 2.571), (9, 2.262), (10, 2.228), (30, 2.042), (100, 1.984)],
)
def test_t_quantile_matches_the_tables(df, t):
    assert t_quantile_95(df) == pytest.approx(t, abs=6e-4)


def test_t_quantile_is_continuous_where_it_switches_to_the_expansion():
    assert t_quantile_95(100) == pytest.approx(1.983972, abs=1e-5)
    assert t_quantile_95(101) == pytest.approx(1.983731, abs=1e-5)
    assert t_quantile_95(10**6) == pytest.approx(1.959966, abs=1e-5)


def _brick(true_class, estimated_class, error_m=0.005):
    correct = true_class is not None and true_class == estimated_class
    missing = true_class is None or estimated_class is None
    return {
        "true_class": true_class,
        "estimated_class": estimated_class,
        "localization_error_m": None if missing else error_m,
        "correct_class": correct,
    }


def _summary(bricks, completed=True, mission_time_s=40.0, **extra):
    return {
        "completed": completed,
        "bricks": bricks,
        "mission_time_s": mission_time_s,
        "wall_time_s": 1.0,
        "real_time_factor": mission_time_s,
        "kpi": {"KPI-1-1_mission_time_s": mission_time_s},
        **extra,
    }


def test_confusion_and_per_class_accuracy():
    summaries = [
        _summary([_brick(0, 0), _brick(0, 1), _brick(2, None)]),
        _summary([_brick(0, 0), _brick(None, 5), _brick(1, 1)]),
    ]
    conf = confusion(summaries)
    assert conf["matrix"][0][0] == 2 and conf["matrix"][0][1] == 1 and conf["matrix"][1][1] == 1
    assert sum(map(sum, conf["matrix"])) == 4
    assert conf["not_reported"][2] == 1 and sum(conf["not_reported"]) == 1
    assert conf["spurious"][5] == 1 and sum(conf["spurious"]) == 1
    acc = per_class_accuracy(conf)
    assert len(acc) == NUM_CLASSES
    assert acc[0]["successes"] == 2 and acc[0]["n"] == 3 and acc[0]["rate"] == pytest.approx(2 / 3)
    assert acc[1]["rate"] == 1.0
    assert acc[2]["rate"] == 0.0 and acc[2]["n"] == 1  # never reported counts as wrong
    assert acc[3]["rate"] is None and acc[3]["wilson95"] == [0.0, 1.0]
    assert acc[0]["name"] == "X1_Y1_Z2"


def test_episode_success_rules():
    right = [_brick(0, 0), _brick(3, 3)]
    assert episode_success(_summary(right))
    assert not episode_success(_summary(right, completed=False))
    assert not episode_success(_summary([_brick(0, 0), _brick(3, 4)]))
    basket = [{**_brick(0, 0), "in_right_basket": True}, {**_brick(3, 4), "in_right_basket": True}]
    assert episode_success(_summary(basket))  # with baskets, the basket decides
    basket[1]["in_right_basket"] = False
    assert not episode_success(_summary(basket))
    assert not episode_success(_summary(right, success=False))  # the summary's own flag wins


def test_route_vs_oracle_only_when_present():
    assert route_vs_oracle([_summary([])]) is None
    summaries = [
        _summary([], route_length_m=10.0, oracle_route_length_m=10.0),
        _summary([], route_length_m=12.0, oracle_route_length_m=10.0),
        _summary([]),
    ]
    route = route_vs_oracle(summaries)
    assert route["ratio_to_oracle"]["n"] == 2
    assert route["ratio_to_oracle"]["mean"] == pytest.approx(1.1)
    assert route["optimal"]["successes"] == 1 and route["optimal"]["n"] == 2


def test_aggregate_counts_failed_seeds_as_no_success():
    summaries = [_summary([_brick(0, 0)], mission_time_s=30.0), _summary([_brick(1, 2)], mission_time_s=50.0)]
    rows = [
        {"seed": 0, "status": "ok", "peak_rss_mib": 300.0},
        {"seed": 1, "status": "ok", "peak_rss_mib": 310.0},
        {"seed": 2, "status": "failed"},
        {"seed": 3, "status": "timeout"},
    ]
    agg = aggregate(rows, summaries)
    assert agg["episodes"] == {"ran": 4, "ok": 2, "incomplete": 0, "failed": 1, "timeout": 1}
    assert agg["success"]["successes"] == 1 and agg["success"]["n"] == 4
    assert agg["success"]["wilson95"] == pytest.approx(list(wilson_interval(1, 4)))
    assert agg["kpi"]["KPI-1-1_mission_time_s"]["mean"] == 40.0
    assert agg["kpi"]["KPI-1-1_mission_time_s"]["p95"] == pytest.approx(49.0)
    assert agg["localization_error_m"]["n"] == 2
    assert agg["classification"]["accuracy"]["rate"] == 0.5
    assert agg["route"] is None
    assert agg["timing"]["pooled_real_time_factor"] == pytest.approx(40.0)
    assert agg["timing"]["peak_rss_mib_max"] == 310.0
    assert "timing" not in deterministic_part(agg)


def test_column_stats_counts_booleans_and_kpis():
    rows = [
        {"success": True, "mission_time_s": 10.0, "kpi": {"KPI-1-1_mission_time_s": 10.0}},
        {"success": False, "mission_time_s": 20.0, "kpi": {"KPI-1-1_mission_time_s": 20.0}},
        {"success": False, "error": "boom"},
    ]
    stats = column_stats(rows, ["success", "mission_time_s", "KPI-1-1_mission_time_s", "error"])
    assert stats["success"]["mean"] == pytest.approx(1 / 3)
    assert stats["mission_time_s"]["median"] == 15.0
    assert stats["KPI-1-1_mission_time_s"]["n"] == 2
    assert "error" not in stats


def test_the_route_ratio_keeps_its_decimals_in_the_table():
    summaries = [
        _summary([_brick(0, 0)], route_length_m=10.0, oracle_route_length_m=10.0),
        _summary([_brick(0, 0)], route_length_m=10.04, oracle_route_length_m=10.0),
    ]
    agg = aggregate([{"seed": s, "status": "ok", "peak_rss_mib": 1.0} for s in (0, 1)], summaries)
    row = next(r for r in aggregate_rows({"aggregate": agg}) if r[0] == "route length / oracle")
    assert row[2:6] == ["1.002", "1.002", "1.004", "1.004"]
