"""Property test of the CLI: random flags and garbage for run, world, sweep and replay end in exit 0, 1 or 2.

Never a traceback, and exit 2 comes with exactly one line ``legocli: error: ...`` on stderr.
Nothing is simulated: world generation, the episode and the sweep loop are stubs (the flags, files
and folders are checked for real), and the traces given to replay are all broken ones. Everything
is written under a temporary folder, which is also the working directory (where default outputs go).
The one exception, :func:`test_real_runs_on_random_worlds_end_in_time`, runs the real ``legocli
run`` on random world files, each in its own process with a tight time budget.
"""

import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import legocli.mission.runner as runner
import legocli.mission.worldgen as worldgen
import legocli.sweep.core as sweep_core
from legocli.catalog import brick
from legocli.cli import cli
from legocli.formats.world import WorldSpec, save_world
from legocli.sweep.core import SweepResult
from legocli.sweep.fakes import fake_summary
from legocli.sweep.job import SeedJob

FUZZ = settings(
    max_examples=1000,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
BAD_MAPS = sorted((Path(__file__).parent / "data" / "bad_maps").glob("*.txt"))

# What a shell can pass: any text but NUL (argv cannot hold it) and lone surrogates.
GARBAGE = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=12)
SAFE_NAME = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00/"), max_size=10)
INTS = st.one_of(
    st.integers(-(2**40), 2**40).map(str),
    st.sampled_from(["0", "1", "2", "3", "4", "-1", "4294967295", "4294967296", "1e3", "0x10", "", " 7"]),
    GARBAGE,
)
FLOATS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(str),
    st.sampled_from(["nan", "inf", "-inf", "0", "1e-300", "1e309", "0.5", "600", "1e7"]),
    INTS,
)
SIZES = st.one_of(st.sampled_from(["640x480", "16x16", "15x16", "0x0", "x", "1200X900", "-16x16", "1e3x2"]), GARBAGE)


def _world(assignment: int) -> WorldSpec:
    text = runner.default_map(assignment).read_text(encoding="utf-8")
    return WorldSpec(assignment, 0, str(runner.default_map(assignment)), text, 0.15, True, ())


@pytest.fixture
def sandbox(tmp_path, monkeypatch):
    """A temporary working directory (where default outputs go) with files to point flags at; no simulation."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(worldgen, "generate_world", lambda assignment, *args: _world(assignment))

    def run_episode(cfg, inputs, out_dir, command, overrides=None, cell=None, started_s=None):
        summary = fake_summary(SeedJob(inputs.seed, cfg.mission.assignment, {}, None, inputs.map_path, None, command))
        summary.update(config=cfg.to_dict(), map=inputs.map_path, assignment=cfg.mission.assignment)
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        (Path(out_dir) / "summary.json").write_text(json.dumps(summary))
        return summary

    monkeypatch.setattr(runner, "run_episode", run_episode)

    def run_sweep(spec, pool, fn, progress=None):
        spec.out_dir.mkdir(parents=True, exist_ok=True)  # as the real loop does
        return SweepResult()

    monkeypatch.setattr(sweep_core, "run_sweep", run_sweep)
    (tmp_path / "a_dir").mkdir()
    (tmp_path / "a_file").write_text("not what you think\n")
    (tmp_path / "empty").write_bytes(b"")
    (tmp_path / "binary").write_bytes(bytes(range(256)))
    (tmp_path / "trace.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 40)
    save_world(tmp_path / "world1.json", _world(1))
    save_world(tmp_path / "world3.json", _world(3))
    return tmp_path


def _mostly(valid, bad):
    """Valid values three times out of four: random command lines then get past the flag parser."""
    return st.one_of(valid, valid, valid, bad)


def _in_paths():
    """Files and folders to read from: missing, wrong kind, malformed, or fine."""
    fixed = ["nope.txt", "a_dir", "a_file", "empty", "binary", "a_file/inside", "world1.json", "world3.json"]
    fixed += [str(p) for p in BAD_MAPS[:5]] + [str(runner.default_map(a)) for a in (1, 2, 3)] * 3
    return st.one_of(st.sampled_from(fixed), st.sampled_from(fixed), SAFE_NAME)


def _out_paths(kind: str):
    """Folders (or files, for ``kind`` "file") to write to, all inside the sandbox."""
    fixed = ["a_dir", "a_file", "a_file/sub", "empty", "world1.json", ""]
    fixed += ["w.json", "new/w.json"] * 3 if kind == "file" else ["out", "out2", "new/deep/er"] * 3
    prefix = "f" if kind == "file" else "o"
    return st.one_of(st.sampled_from(fixed), SAFE_NAME.map(lambda s: f"{prefix}/{s or 'x'}".replace("..", "dd")))


def _choice(*names):
    return _mostly(st.sampled_from(names), GARBAGE)


ASSIGNMENT = _mostly(st.sampled_from(["1", "2", "3"]), INTS)
SEED = _mostly(st.integers(0, 5).map(str), INTS)


def _command(draw, name: str, flags: dict, switches: tuple, positional=None, required=()) -> list[str]:
    args = [name] + ([draw(positional)] if positional is not None else [])
    chosen = draw(st.lists(st.sampled_from(sorted(flags)), max_size=4, unique=True))
    chosen += [f for f in required if f not in chosen and draw(st.integers(0, 9)) > 0]
    for flag in draw(st.permutations(chosen)):
        args += [flag, draw(flags[flag])]
    args += draw(st.lists(st.sampled_from(switches), max_size=2, unique=True)) if switches else []
    tail = draw(st.sampled_from([""] * 12 + ["extra", "--bogus", "-Z", "--seed", "--", "garbage"]))
    return args + ([tail] if tail else [])


@st.composite
def command_line(draw):
    ins, outs, files = _in_paths(), _out_paths("folder"), _out_paths("file")
    common = {"--assignment": ASSIGNMENT, "-a": ASSIGNMENT, "--seed": SEED, "-s": SEED, "--map": ins}
    which = draw(st.sampled_from(["run", "world", "sweep", "replay"]))
    if which == "run":
        flags = {**common, "--world": ins, "--out": outs, "--strategy": _choice("greedy", "plan")}
        flags["--faults"] = _choice("none", "default", "harsh")
        # Without --out the folder is outputs/<a>-<seed> under the sandbox, the working directory.
        return _command(draw, "run", flags, ("--force", "--quiet", "-q"), required=("--out",))
    if which == "world":
        return _command(draw, "world", {**common, "--output": files, "-o": files}, (), required=("--output",))
    if which == "sweep":
        flags = {
            "--assignment": ASSIGNMENT,
            "--seeds": _mostly(st.integers(1, 4).map(str), INTS),
            "--start-seed": _mostly(st.sampled_from(["0", "1", "4294967294", "4294967295"]), INTS),
            "--map": ins,
            "--strategy": _choice("greedy", "plan"),
            "--faults": _choice("none", "default"),
            "--jobs": _mostly(st.integers(1, 3).map(str), INTS),
            "--executor": _choice("local", "dask", "ray"),
            "--address": GARBAGE,
            "--episode-timeout": _mostly(st.sampled_from(["1", "0.5", "600", "nan", "inf", "1e7"]), FLOATS),
            "--out": outs,
        }
        return _command(draw, "sweep", flags, ("--resume", "--force", "--json", "-q"), required=("--out",))
    sizes = _mostly(st.sampled_from(["640x480", "16x16", "32x18"]), SIZES)
    flags = {
        "--plot": files,
        "--plot-size": sizes,
        "--video": files,
        "--video-size": sizes,
        "--fps": _mostly(st.sampled_from(["1", "15", "120", "nan"]), FLOATS),
        "--speed": _mostly(st.sampled_from(["0.01", "4", "1000", "inf"]), FLOATS),
    }
    traces = st.sampled_from(["trace.mcap", "nope.mcap", "a_dir", "a_file", "empty", "binary", "world1.json"])
    return _command(draw, "replay", flags, ("--verify", "-q"), positional=traces)


def _check(result, args) -> None:
    assert result.exception is None or isinstance(result.exception, SystemExit), (args, result.exception)
    assert result.exit_code in (0, 1, 2), (args, result.exit_code, result.output)
    assert "Traceback" not in result.output, args
    if result.exit_code == 2:
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith("legocli: error: "), (args, result.stderr)


def test_random_command_lines(sandbox):
    cli_runner = CliRunner()

    @FUZZ
    @given(command_line())
    def check(args):
        _check(cli_runner.invoke(cli, args), args)

    check()


@pytest.mark.parametrize("command", ["run", "world", "sweep", "replay"])
def test_every_command_has_typed_failures_for_nothing_but_garbage(sandbox, command):
    cli_runner = CliRunner()

    @settings(FUZZ, max_examples=100)
    @given(st.lists(GARBAGE, max_size=4))
    def check(args):
        _check(cli_runner.invoke(cli, [command, *args]), [command, *args])

    check()


# --- real runs on random worlds, on a clock ------------------------------------------------


@pytest.mark.slow
def test_real_runs_on_random_worlds_end_in_time(tmp_path):
    """Random world files (valid, overlapping, duplicated, extreme, crowded) through the real loader
    and a real run of at most 2 s of wall-clock mission: exit 0, 1 or 2 within the process's time
    limit, one line on stderr for 2, all four outputs otherwise, never a traceback."""
    import subprocess
    import sys

    from test_fuzz_world import AREAS, crowded_world, unit_quaternion

    @st.composite
    def plausible_world(draw):
        """A few bricks near their areas' centres, in any pose, now and then two on the same spot."""
        data = draw(crowded_world())
        bricks = []
        for _ in range(draw(st.integers(1, 5))):
            cls, area = draw(st.integers(0, 10)), draw(st.integers(1, 4))
            cx, cy = AREAS[area - 1]
            x, y = cx + draw(st.floats(-0.12, 0.12)), cy + draw(st.floats(-0.12, 0.12))
            q = draw(unit_quaternion())
            pose = "standing" if q[:2] == [0.0, 0.0] else "lying"
            bricks.append(
                {"class": cls, "name": brick(cls).name, "area": area, "position": [x, y, 0.03], "pose": pose}
                | {"orientation_xyzw": q, "colour_rgba": [0.9, 0.8, 0.1, 1.0]}
            )
        if draw(st.integers(0, 2)) == 0:
            bricks.insert(draw(st.integers(0, len(bricks))), bricks[0])  # a duplicate
        return {**data, "area_radius_m": 0.15, "bricks": bricks}

    outputs = {"OUTPUT.txt", "world.json", "summary.json", "trace.mcap"}
    counter = iter(range(1000))

    @settings(FUZZ, max_examples=5, suppress_health_check=list(HealthCheck))
    @given(st.one_of(plausible_world(), plausible_world(), crowded_world()), st.sampled_from([1, 3]))
    def check(data, assignment):
        data = {**data, "assignment": assignment, "bricks": data["bricks"][:2000]}
        case = tmp_path / f"case{next(counter)}"
        case.mkdir()
        (case / "w.json").write_text(json.dumps(data))
        args = ["run", "--assignment", str(assignment), "--world", "w.json", "--out", "out", "--quiet"]
        args += ["--set", "mission.max_wall_time_s=2", "--set", "mission.max_mission_time_s=30"]
        done = subprocess.run(
            [sys.executable, "-m", "legocli", *args], cwd=case, capture_output=True, text=True, timeout=120
        )
        assert done.returncode in (0, 1, 2), (done.returncode, done.stderr)
        assert "Traceback" not in done.stderr + done.stdout, done.stderr
        if done.returncode == 2:
            lines = [line for line in done.stderr.splitlines() if line.strip()]
            assert len(lines) == 1 and lines[0].startswith("legocli: error: w.json: "), done.stderr
            assert not (case / "out").exists()
        else:
            assert {p.name for p in (case / "out").iterdir()} == outputs
            summary = json.loads((case / "out" / "summary.json").read_text())
            assert summary["success"] == (done.returncode == 0)

    check()
