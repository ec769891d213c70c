"""Output folders (mission/outdir.py): unwritable paths and folders of another run get one line and exit 2."""

import json
import os
from pathlib import Path
from types import SimpleNamespace

import pytest
from click.testing import CliRunner

import legocli.mission.outdir as outdir
import legocli.mission.runner as runner
from legocli.cli import cli
from legocli.errors import OutputError
from legocli.mission.outdir import (
    RunIdentity,
    check_previous_run,
    check_previous_sweep,
    check_writable_folder,
    prepare_run_folder,
    stale_temporary_files,
)
from legocli.mission.runner import make_config

MAP = "maps/assignment3.txt"
IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def _identity(seed=0, assignment=3, faults=None):
    return RunIdentity(assignment, seed, MAP, make_config(assignment, faults=faults).to_dict())


def _write_run(folder: Path, identity: RunIdentity) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    summary = {"assignment": identity.assignment, "seed": identity.seed, "map": identity.map}
    summary["config"] = json.loads(json.dumps(identity.config))
    (folder / "summary.json").write_text(json.dumps(summary))
    for name in ("OUTPUT.txt", "world.json", "trace.mcap"):
        (folder / name).write_text("old\n")


def _snapshot(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


# --- pure checks ---------------------------------------------------------------------------------
def test_new_folder_in_a_writable_place_is_fine(tmp_path):
    check_writable_folder(tmp_path / "a" / "b" / "c")
    check_writable_folder(tmp_path)


def test_a_file_or_a_folder_inside_a_file_is_refused(tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("x")
    with pytest.raises(OutputError, match="is a file"):
        check_writable_folder(f)
    with pytest.raises(OutputError, match="not a folder"):
        check_writable_folder(f / "sub" / "deeper")


def test_a_broken_link_is_refused(tmp_path):
    (tmp_path / "link").symlink_to(tmp_path / "nowhere")
    with pytest.raises(OutputError, match="symbolic link"):
        check_writable_folder(tmp_path / "link")


@pytest.mark.skipif(IS_ROOT, reason="root may write into read-only folders")
def test_a_read_only_folder_is_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        with pytest.raises(OutputError, match="not writable"):
            check_writable_folder(ro)
        with pytest.raises(OutputError, match="not writable"):
            check_writable_folder(ro / "new")
    finally:
        ro.chmod(0o755)


def test_an_unwritable_folder_is_refused_whoever_runs_the_test(tmp_path, monkeypatch):
    # As root chmod does not stop writes; the check asks os.access, so ask it to say no.
    monkeypatch.setattr(outdir.os, "access", lambda path, mode: Path(path) != tmp_path)
    with pytest.raises(OutputError, match="not writable"):
        check_writable_folder(tmp_path)
    with pytest.raises(OutputError, match="cannot create the folder"):
        check_writable_folder(tmp_path / "new" / "deeper")


def test_same_run_is_recognised_and_other_runs_are_named(tmp_path):
    _write_run(tmp_path, _identity(seed=4))
    assert check_previous_run(tmp_path, _identity(seed=4), force=False)
    assert not check_previous_run(tmp_path / "empty", _identity(seed=4), force=False)
    with pytest.raises(OutputError, match=r"different run \(seed 4, not 5\).*--force"):
        check_previous_run(tmp_path, _identity(seed=5), force=False)
    with pytest.raises(OutputError, match="assignment 3, not 2"):
        check_previous_run(tmp_path, _identity(seed=4, assignment=2), force=False)
    from legocli.config import FAULT_PROFILES

    with pytest.raises(OutputError, match=r"config\.faults"):
        check_previous_run(tmp_path, _identity(seed=4, faults=FAULT_PROFILES["default"]), force=False)
    assert check_previous_run(tmp_path, _identity(seed=5), force=True)


def test_a_summary_that_is_not_json_counts_as_another_run(tmp_path):
    (tmp_path / "summary.json").write_text("{half")
    with pytest.raises(OutputError, match="not JSON"):
        check_previous_run(tmp_path, _identity(), force=False)
    (tmp_path / "summary.json").write_text("[1, 2]")
    with pytest.raises(OutputError, match="not a legocli result"):
        check_previous_run(tmp_path, _identity(), force=False)


def test_prepare_clears_a_killed_runs_leftovers_and_the_old_outputs(tmp_path):
    _write_run(tmp_path, _identity())
    (tmp_path / ".trace.mcap.partial").write_text("half a trace")
    dead = tmp_path / ".summary.json.999999999.abcd1234.tmp"  # no process has this pid
    alive = tmp_path / f".summary.json.{os.getpid()}.abcd1234.tmp"
    mine = tmp_path / "notes.txt"
    for p in (dead, alive, mine):
        p.write_text("x")
    assert stale_temporary_files(tmp_path) == sorted([tmp_path / ".trace.mcap.partial", dead])
    prepare_run_folder(tmp_path, _identity())
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([alive.name, mine.name])


def test_prepare_changes_nothing_when_it_refuses(tmp_path):
    _write_run(tmp_path, _identity(seed=1))
    (tmp_path / ".trace.mcap.partial").write_text("half a trace")
    before = _snapshot(tmp_path)
    with pytest.raises(OutputError):
        prepare_run_folder(tmp_path, _identity(seed=2))
    assert _snapshot(tmp_path) == before


def test_sweep_folder_of_another_sweep(tmp_path):
    ident = RunIdentity(1, None, MAP, make_config(1).to_dict())
    check_previous_sweep(tmp_path, ident, force=False)  # no sweep.json yet
    doc = {"sweep": {"assignment": 1, "map": MAP, "config": json.loads(json.dumps(ident.config)), "seeds": [0]}}
    (tmp_path / "sweep.json").write_text(json.dumps(doc))
    check_previous_sweep(tmp_path, ident, force=False)  # same sweep, other seeds: fine
    other = RunIdentity(2, None, MAP, make_config(2).to_dict())
    with pytest.raises(OutputError, match="different sweep"):
        check_previous_sweep(tmp_path, other, force=False)
    check_previous_sweep(tmp_path, other, force=True)


# --- through the CLI -----------------------------------------------------------------------------
@pytest.fixture
def stub_run(monkeypatch):
    """`legocli run` without a simulator: the stub writes a summary like the real run."""
    calls = []

    def load_inputs(cfg, seed, map_path=None, world_path=None):
        return SimpleNamespace(seed=seed, map_path=MAP)

    def run_episode(cfg, inputs, out_dir, command, overrides=None, cell=None, started_s=None):
        calls.append(out_dir)
        _write_run(Path(out_dir), RunIdentity(cfg.mission.assignment, inputs.seed, MAP, cfg.to_dict()))
        return {"completed": True, "success": True}

    monkeypatch.setattr(runner, "load_inputs", load_inputs)
    monkeypatch.setattr(runner, "run_episode", run_episode)
    return calls


def _run(*args):
    return CliRunner().invoke(cli, ["run", "-q", *args])


def _one_error_line(result) -> str:
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("legocli: error: "), result.output
    return lines[0]


def test_cli_refuses_a_folder_of_another_run_and_writes_nothing(stub_run, tmp_path):
    out = tmp_path / "o"
    assert _run("--seed", "1", "--out", str(out)).exit_code == 0
    before = _snapshot(out)
    result = _run("--seed", "2", "--out", str(out))
    assert result.exit_code == 2
    assert "different run (seed 1, not 2)" in _one_error_line(result)
    assert _snapshot(out) == before and len(stub_run) == 1
    assert _run("--seed", "2", "--out", str(out), "--force").exit_code == 0
    assert json.loads((out / "summary.json").read_text())["seed"] == 2


def test_cli_overwrites_the_same_run(stub_run, tmp_path):
    out = tmp_path / "o"
    assert _run("--seed", "3", "--out", str(out)).exit_code == 0
    assert _run("--seed", "3", "--out", str(out)).exit_code == 0
    assert len(stub_run) == 2


def test_cli_refuses_an_out_folder_inside_a_file(stub_run, tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    result = _run("--out", str(f / "o"))
    assert result.exit_code == 2 and "not a folder" in _one_error_line(result)
    result = _run("--out", str(f))
    assert result.exit_code == 2 and "is a file" in _one_error_line(result)
    assert not stub_run and f.read_text() == "x"


def test_cli_turns_a_write_failure_into_one_line(monkeypatch, tmp_path):
    monkeypatch.setattr(runner, "load_inputs", lambda *a: SimpleNamespace(seed=0, map_path=MAP))

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(runner, "run_episode", full_disk)
    result = _run("--out", str(tmp_path / "o"))
    assert result.exit_code == 2 and "No space left on device" in _one_error_line(result)


def test_world_output_in_an_impossible_place(tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    result = CliRunner().invoke(cli, ["world", "-o", str(f / "w.json")])
    assert result.exit_code == 2 and "is a file, expected a folder" in _one_error_line(result)
    result = CliRunner().invoke(cli, ["world", "-o", str(tmp_path)])
    assert result.exit_code == 2 and "directory" in _one_error_line(result)


def test_sweep_refuses_a_folder_of_another_sweep(tmp_path):
    fake = ["--episode", "legocli.sweep.fakes:fake_episode"]
    out = tmp_path / "sw"
    first = CliRunner().invoke(cli, ["sweep", "-q", "-a", "1", "-k", "2", "-j", "1", "--out", str(out), *fake])
    assert first.exit_code == 0, first.output
    before = (out / "sweep.json").read_bytes()
    result = CliRunner().invoke(cli, ["sweep", "-q", "-a", "2", "-k", "2", "-j", "1", "--out", str(out), *fake])
    assert result.exit_code == 2 and "different sweep" in _one_error_line(result)
    assert (out / "sweep.json").read_bytes() == before
    forced = ["sweep", "-q", "-a", "2", "-k", "2", "-j", "1", "--force", "--out", str(out), *fake]
    assert CliRunner().invoke(cli, forced).exit_code == 0
