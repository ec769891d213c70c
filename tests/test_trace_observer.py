"""The trace is a pure observer: a traced run re-simulated without its trace gives the same run (slow).

``replay --verify`` re-runs the recorded configuration with the trace off for real, so a render
or a random draw made only for the trace (the lower camera with ``--classifier geometry`` and
camera faults, issue 16) shows up as a mismatch.
"""

import pytest
from click.testing import CliRunner

from legocli.cli import cli

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("faults", ["none", "default"])
@pytest.mark.parametrize("classifier", ["geometry", "cnn", "fused"])
def test_a_traced_run_and_its_untraced_rerun_match(classifier, faults, tmp_path):
    out = tmp_path / "run"
    args = [
        "run",
        "-q",
        "--assignment",
        "1",
        "--seed",
        "7",
        "--classifier",
        classifier,
        "--faults",
        faults,
        "--out",
        str(out),
    ]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code in (0, 1), result.output
    assert (out / "trace.mcap").is_file()
    verify = CliRunner().invoke(cli, ["replay", "--verify", str(out / "trace.mcap")])
    assert verify.exit_code == 0 and "verify: match" in verify.output, verify.output
