"""CLI behaviour: help, bad input gives one clear line and exit code 2."""

from pathlib import Path

import pytest
from click.testing import CliRunner

from legocli.cli import cli

BAD_MAPS = Path(__file__).parent / "data" / "bad_maps"


@pytest.fixture
def runner():
    return CliRunner()


def test_help_lists_commands(runner):
    result = runner.invoke(cli, ["--help"])
    assert result.exit_code == 0
    assert "run" in result.output and "world" in result.output


@pytest.mark.parametrize("command", ["run", "world"])
def test_command_help_explains_flags(runner, command):
    result = runner.invoke(cli, [command, "--help"])
    assert result.exit_code == 0
    assert "--seed" in result.output and "--map" in result.output


def _one_error_line(result) -> str:
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1, result.output
    assert "Traceback" not in result.output
    return lines[0]


def test_malformed_map_is_one_line_with_file_and_line(runner, tmp_path):
    bad = sorted(BAD_MAPS.glob("*.txt"))[0]
    result = runner.invoke(cli, ["run", "--map", str(bad), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    line = _one_error_line(result)
    assert str(bad) in line
    assert not (tmp_path / "o").exists()


def test_missing_map_and_world_files(runner, tmp_path):
    result = runner.invoke(cli, ["run", "--map", str(tmp_path / "nope.txt")])
    assert result.exit_code == 2
    assert "nope.txt" in _one_error_line(result)
    result = runner.invoke(cli, ["run", "--world", str(tmp_path / "nope.json")])
    assert result.exit_code == 2
    assert "nope.json" in _one_error_line(result)


def test_malformed_world_file(runner, tmp_path):
    bad = tmp_path / "w.json"
    bad.write_text('{"format": "legocli-world",\n "version": 1,,}\n')
    result = runner.invoke(cli, ["run", "--world", str(bad)])
    assert result.exit_code == 2
    assert f"{bad}:2" in _one_error_line(result)


@pytest.mark.parametrize("flags", [["--seed", "-1"], ["--assignment", "9"], ["--seed", "abc"]])
def test_bad_flags_exit_2(runner, flags):
    result = runner.invoke(cli, ["run", *flags])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
