"""Behaviour kept: runs recorded before the mission layer's redesign are reproduced byte for byte (slow).

tests/data/golden/<case>/ holds OUTPUT.txt, world.json and summary.json of ``legocli run`` with the
case's flags, recorded from the code before issue 14 (see tests/golden_compare.py for what
"the same" means). A later change that alters behaviour on purpose regenerates these folders and
says why in its commit.
"""

import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from golden_compare import compare_run

from legocli.cli import cli

GOLDEN = Path(__file__).parent / "data" / "golden"
CASES = {
    "a1-s1000-fd": ["--assignment", "1", "--seed", "1000", "--faults", "default"],
    "a2-s1000": ["--assignment", "2", "--seed", "1000"],
    "a3-s5-greedy": ["--assignment", "3", "--seed", "5", "--strategy", "greedy"],
    "a3-s3-fd": ["--assignment", "3", "--seed", "3", "--faults", "default"],
}
"""Case folder -> the flags of ``legocli run`` it was recorded with (each on its assignment's
shipped map; the map's path is the one thing allowed to differ)."""


def test_every_case_has_its_golden_folder():
    assert sorted(p.name for p in GOLDEN.iterdir() if p.is_dir()) == sorted(CASES)


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_run_reproduces_the_golden_outputs(case, tmp_path):
    out = tmp_path / case
    result = CliRunner().invoke(cli, ["run", *CASES[case], "--out", str(out), "--quiet"])
    golden_success = json.loads((GOLDEN / case / "summary.json").read_text())["success"]
    assert result.exit_code == (0 if golden_success else 1), result.output  # the exit code follows success
    assert compare_run(GOLDEN / case, out) == []


def test_the_comparison_sees_a_changed_value_a_missing_key_and_a_changed_line(tmp_path):
    import shutil

    golden = GOLDEN / "a1-s1000-fd"
    copy = tmp_path / "copy"
    shutil.copytree(golden, copy)
    assert compare_run(golden, copy) == []
    summary = json.loads((copy / "summary.json").read_text())
    summary["wall_time_s"] = -1.0  # wall clock: ignored
    summary["new_key"] = 1  # added: allowed
    summary["config"]["mission"]["new_field_m"] = 0.5
    (copy / "summary.json").write_text(json.dumps(summary))
    assert compare_run(golden, copy) == []
    summary["mission_steps"] += 1
    del summary["kpi"]["KPI-1-1_mission_time_s"]
    (copy / "summary.json").write_text(json.dumps(summary))
    (copy / "OUTPUT.txt").write_text((golden / "OUTPUT.txt").read_text().replace("x:", "x: ", 1))
    diffs = compare_run(golden, copy)
    assert "OUTPUT.txt differs" in diffs
    assert any(d.startswith("summary.mission_steps") for d in diffs)
    assert "summary.kpi.KPI-1-1_mission_time_s: missing" in diffs
