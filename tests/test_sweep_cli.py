"""`legocli sweep` end to end with the fake episode (hidden --episode option): files, JSON, resume, errors."""

import ast
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from click.testing import CliRunner

from legocli.cli import cli

FAKE = "legocli.sweep.fakes:fake_episode"


def _sweep(*args):
    return CliRunner().invoke(
        cli, ["sweep", "--quiet", "--assignment", "1", "--jobs", "2", *args], catch_exceptions=False
    )


def test_sweep_writes_every_file_and_table(tmp_path):
    out = tmp_path / "sw"
    result = CliRunner().invoke(
        cli,
        ["sweep", "--seeds", "3", "--jobs", "2", "--out", str(out), "--episode", FAKE],
        catch_exceptions=False,
    )
    assert result.exit_code == 0, result.output
    for name in ("sweep.json", "sweep.csv", "sweep_stats.csv", "sweep.md"):
        assert (out / name).exists()
    assert not (out / "sweep.png").exists()  # a plot against the grid: there is none
    for seed in range(3):
        assert (out / f"seed-{seed}" / "summary.json").exists()
    doc = json.loads((out / "sweep.json").read_text())
    assert [r["seed"] for r in doc["rows"]] == [0, 1, 2]
    assert doc["sweep"]["executor"]["name"] == "local"
    assert doc["sweep"]["command"].startswith("legocli sweep")
    lines = (out / "sweep.csv").read_text().splitlines()
    assert lines[0].startswith("seed,status,success") and len(lines) == 1 + 3  # episodes only
    assert [line.split(",")[0] for line in lines[1:]] == ["0", "1", "2"]
    stats = (out / "sweep_stats.csv").read_text().splitlines()
    assert stats[0].startswith("statistic,success,") and [line.split(",")[0] for line in stats[1:]] == [
        "n",
        "mean",
        "ci95_low",
        "ci95_high",
        "median",
        "p95",
        "min",
        "max",
    ]
    md = (out / "sweep.md").read_text()
    assert "## Aggregates" in md and "success rate" in md and "confusion matrix" in md
    for text in ("success rate", "KPI-1-1 mission time", "localization error", "route length / oracle"):
        assert text in result.output


def test_json_prints_the_aggregate(tmp_path):
    result = _sweep("--seeds", "2", "--out", str(tmp_path), "--episode", FAKE, "--json")
    assert result.exit_code == 0
    agg = json.loads(result.output)
    assert agg["episodes"]["ran"] == 2 and "wilson95" in agg["success"]


def test_resume_runs_nothing_again(tmp_path):
    assert _sweep("--seeds", "3", "--out", str(tmp_path), "--episode", FAKE).exit_code == 0
    again = _sweep(
        "--seeds", "3", "--out", str(tmp_path), "--resume", "--episode", "legocli.sweep.fakes:failing_episode"
    )
    assert again.exit_code == 0
    doc = json.loads((tmp_path / "sweep.json").read_text())
    assert doc["sweep"]["resumed"] == 3 and all(r["resumed"] for r in doc["rows"])


def test_a_failed_seed_gives_exit_code_1(tmp_path):
    result = _sweep("--seeds", "2", "--out", str(tmp_path), "--episode", "legocli.sweep.fakes:failing_episode")
    assert result.exit_code == 1
    doc = json.loads((tmp_path / "sweep.json").read_text())
    assert all(r["status"] == "failed" for r in doc["rows"])
    assert doc["rows"][0]["command"].startswith("legocli run --assignment 1 --seed 0")


def test_bad_input_gives_exit_code_2(tmp_path):
    bad_map = tmp_path / "map.txt"
    bad_map.write_text("not a map\n")
    assert _sweep("--out", str(tmp_path), "--map", str(bad_map), "--episode", FAKE).exit_code == 2
    assert _sweep("--out", str(tmp_path), "--address", "tcp://127.0.0.1:1", "--episode", FAKE).exit_code == 2
    assert _sweep("--out", str(tmp_path), "--episode", "legocli.sweep.fakes:nothing_here").exit_code == 2


def test_default_out_dir_name():
    from legocli.sweep.command import default_out_dir

    assert default_out_dir(3, 10, 50).name == "sweep-a3-s10-k50"


def test_ctrl_c_exits_130_and_keeps_what_finished(tmp_path):
    # A terminal's Ctrl-C signals the whole process group: the workers must leave it to the parent.
    cmd = [sys.executable, "-m", "legocli", "sweep", "--seeds", "4", "--jobs", "2", "--quiet"]
    cmd += ["--out", str(tmp_path), "--episode", "legocli.sweep.fakes:slow_episode"]
    proc = subprocess.Popen(
        cmd,
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        # A shell runs background jobs with SIGINT ignored, and Python keeps an ignored SIGINT: give the
        # sweep the terminal's default, whatever this test process inherited.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 30.0
    while not (tmp_path / "seed-0" / "summary.json").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err.decode()
    doc = json.loads((tmp_path / "sweep.json").read_text())
    # Seed 0 had finished; on a loaded machine a second one may finish before the signal lands.
    done = [r["seed"] for r in doc["rows"]]
    assert doc["sweep"]["interrupted"] and 0 in done and len(done) < 4
    assert sorted(done + doc["sweep"]["not_run"]) == [0, 1, 2, 3]


def test_sweep_is_listed_and_its_module_imports_only_click():
    assert "sweep" in CliRunner().invoke(cli, ["--help"]).output
    source = Path(__file__).resolve().parent.parent / "legocli" / "sweep" / "command.py"
    for node in ast.parse(source.read_text()).body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            module = node.module if isinstance(node, ast.ImportFrom) else node.names[0].name
            if module == "legocli.cli_support":  # the commands' shared exit codes and error line: click only
                continue
            assert module.split(".")[0] in {
                "__future__",
                "click",
                "dataclasses",
                "legocli",  # legocli.cli_config: click options only (checked below)
                "importlib",
                "sys",
                "pathlib",
            }
            assert module.split(".")[0] != "legocli" or module == "legocli.cli_config", module
    options = Path(__file__).resolve().parent.parent / "legocli" / "cli_config.py"
    imported = {
        (n.module if isinstance(n, ast.ImportFrom) else n.names[0].name).split(".")[0]
        for n in ast.walk(ast.parse(options.read_text()))
        if isinstance(n, (ast.Import, ast.ImportFrom))
    }
    assert imported == {"__future__", "pathlib", "click"}
