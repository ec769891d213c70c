"""``legocli replay``: timeline and KPIs, bad files (exit 2, one line), --plot, --verify's comparison."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from click.testing import CliRunner
from mcap.writer import Writer
from trace_synth import rewrite_with_attachment, write_synthetic_trace

from legocli.cli import cli
from legocli.config import Config
from legocli.trace.reader import read_trace
from legocli.trace.verify import compare, rerun_config


@pytest.fixture(scope="module")
def trace_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("trace") / "trace.mcap"
    write_synthetic_trace(path, duration_s=3.0)
    return path


def _replay(*args):
    return CliRunner().invoke(cli, ["replay", *map(str, args)])


def test_replay_prints_timeline_and_kpis(trace_path):
    res = _replay(trace_path)
    assert res.exit_code == 0, res.output
    for text in ("timeline", "arrived", "area 2: no brick detected", "1.500 s", "KPI-1-2", "4.00 mm", "done"):
        assert text in res.stdout


def _bad_files(tmp_path, good):
    data = good.read_bytes()
    mid = len(data) // 2
    files = {
        "truncated": data[: len(data) // 2],
        "garbage": np.random.default_rng(0).integers(0, 256, 5000, dtype=np.uint8).tobytes(),
        "empty": b"",
        "text": b"0.0 0.0\n-3.0 2.9\n",
        "corrupt": data[:3000] + bytes(b ^ 0x5A for b in data[3000:3400]) + data[3400:],
        "corrupt_chunk": data[:mid] + bytes(b ^ 0x5A for b in data[mid : mid + 400]) + data[mid + 400 :],
    }
    paths = {}
    for name, body in files.items():
        paths[name] = tmp_path / f"{name}.mcap"
        paths[name].write_bytes(body)
    with open(tmp_path / "other.mcap", "wb") as f:
        w = Writer(f)
        w.start()
        w.finish()
    paths["other"] = tmp_path / "other.mcap"
    paths["missing"] = tmp_path / "missing.mcap"
    return paths


EXPECTED = {
    "truncated": "truncated MCAP file",
    "garbage": "not an MCAP file",
    "empty": "not an MCAP file",
    "text": "not an MCAP file",
    "corrupt": "corrupt",
    "corrupt_chunk": "corrupt",
    "other": "not a legocli trace",
    "missing": "file not found",
}


@pytest.mark.parametrize("kind", sorted(EXPECTED))
def test_bad_files_exit_2_with_one_clear_line(tmp_path, trace_path, kind):
    path = _bad_files(tmp_path, trace_path)[kind]
    res = _replay(path, "--plot", tmp_path / "p.png")
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"legocli: error: {path}: ")
    assert EXPECTED[kind] in lines[0]
    assert res.stdout == "" and not (tmp_path / "p.png").exists()


def test_trace_without_expected_topics_is_refused(tmp_path):
    path = tmp_path / "no_topics.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        meta = {k: "1" for k in ("legocli_version", "assignment", "seed", "command", "map_path", "config")}
        w.add_metadata("legocli", {**meta, "format": "legocli-trace", "format_version": "1"})
        w.add_attachment(0, 0, "map.txt", "text/plain", b"")
        w.add_attachment(0, 0, "world.json", "application/json", b"{}")
        w.finish()
    res = _replay(path)
    assert res.exit_code == 2 and "lacks the /tf topic" in res.stderr


def test_plot_is_a_drawn_png_of_the_requested_size(tmp_path, trace_path):
    out = tmp_path / "map.png"
    res = _replay(trace_path, "-q", "--plot", out, "--plot-size", "900x600")
    assert res.exit_code == 0, res.output
    img = cv2.imread(str(out))
    assert img.shape == (600, 900, 3)
    not_white = np.any(img < 250, axis=2).mean()
    assert 0.02 < not_white < 0.6, not_white
    colours = {tuple(c) for c in img.reshape(-1, 3)[::7]}
    assert len(colours) > 30
    # The true base path colour (BGR 180, 90, 20) is drawn.
    assert np.any(np.all(np.abs(img.astype(int) - (180, 90, 20)) < 20, axis=2))


def test_plot_numbers_areas_and_baskets(trace_path, monkeypatch):
    """Areas 1-4 and the 11 baskets (by class) are numbered, plus the start: one label each."""
    from legocli.trace import plot

    trace = read_trace(trace_path)
    with_numbers = plot.draw_map(trace)
    monkeypatch.setattr(plot, "_numbers", lambda img, view, layers: None)
    without = plot.draw_map(trace)
    changed = np.any(with_numbers != without, axis=2).astype(np.uint8)
    # Each label is a cluster of changed pixels; join a label's glyphs, keep labels apart.
    joined = cv2.dilate(changed, np.ones((9, 9), np.uint8))
    count, _ = cv2.connectedComponents(joined)
    assert count - 1 == 4 + 11 + 1
    area_blue = np.all(np.abs(with_numbers.astype(int) - plot.AREA) < 30, axis=2) & (changed > 0)
    basket_green = np.all(np.abs(with_numbers.astype(int) - plot.BASKET) < 30, axis=2) & (changed > 0)
    assert area_blue.sum() > 50 and basket_green.sum() > 100


def test_plot_size_is_checked(trace_path, tmp_path):
    res = _replay(trace_path, "--plot", tmp_path / "p.png", "--plot-size", "big")
    assert res.exit_code == 2 and "WIDTHxHEIGHT" in res.output


def test_compare_matches_the_recorded_summary(trace_path):
    trace = read_trace(trace_path)
    summary = dict(trace.kpi["summary"], wall_time_s=99.0, command="other")
    report = compare(trace, summary)
    assert report.matched and report.events_recorded == 4 and report.summary_compared


def test_compare_lists_differences(trace_path):
    trace = read_trace(trace_path)
    summary = json.loads(json.dumps(trace.kpi["summary"]))
    summary["events"][1]["message"] = "area 1 at (-2.990, 2.000)"
    summary["events"][3]["time_s"] += 0.01
    summary["kpi"]["KPI-1-2_localization_error_mean_m"] = 0.005
    report = compare(trace, summary)
    assert not report.matched
    text = "\n".join(report.differences)
    assert "event 2:" in text and "event 4:" in text and "KPI-1-2_localization_error_mean_m" in text
    del summary["events"][-1]
    assert any("4 events, the re-run 3" in d for d in compare(trace, summary).differences)


def test_rerun_config_is_the_recorded_one_without_tracing(trace_path):
    cfg = rerun_config(read_trace(trace_path))
    assert cfg.trace.enabled is False and cfg.sim == Config().sim


def test_verify_cli_runs_the_recorded_inputs(monkeypatch, trace_path, tmp_path):
    import legocli.mission.runner as runner

    seen = {}

    def fake_run_episode(cfg, inputs, out_dir, command, overrides=None, cell=None):
        seen.update(seed=inputs.seed, bricks=len(inputs.world.bricks), command=command, enabled=cfg.trace.enabled)
        seen.update(overrides=overrides, cell=cell)
        return dict(read_trace(trace_path).kpi["summary"])

    monkeypatch.setattr(runner, "run_episode", fake_run_episode)
    res = _replay(trace_path, "-q", "--verify")
    assert res.exit_code == 0, res.output
    assert "verify: match" in res.stdout
    assert seen == {
        "seed": 0,
        "bricks": 4,
        "command": "legocli run --seed 0",
        "enabled": False,
        "overrides": {},  # the trace recorded none (and older traces lack the key)
        "cell": None,
    }

    world = json.loads(read_trace(trace_path).world_text)
    world["bricks"][0]["position"][0] += 0.02
    edited = tmp_path / "edited.mcap"
    rewrite_with_attachment(trace_path, edited, "world.json", json.dumps(world).encode())

    def diverging(cfg, inputs, out_dir, command, overrides=None, cell=None):
        summary = json.loads(json.dumps(read_trace(trace_path).kpi["summary"]))
        summary["events"][1]["message"] = f"area 1 at ({inputs.world.bricks[0].position_m[0]:.3f}, 2.000)"
        return summary

    monkeypatch.setattr(runner, "run_episode", diverging)
    res = _replay(edited, "-q", "--verify")
    assert res.exit_code == 1 and "MISMATCH" in res.stdout and "event 2" in res.stdout


def test_command_module_imports_nothing_heavy():
    import subprocess
    import sys

    code = (
        "import sys, legocli.cli, legocli.trace.command; "
        "print(sorted(m for m in ('mcap', 'cv2', 'pybullet', 'numpy', 'rich', 'torch') if m in sys.modules))"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == "[]"
