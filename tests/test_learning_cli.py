"""``legocli train-classifier`` and ``legocli evaluate-classifier`` from the command line."""

import json

from click.testing import CliRunner

from legocli.cli import cli
from legocli.perception.classification.cnn import CnnClassifier


def _run(*args):
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


def test_both_commands_are_listed():
    out = _run("--help").output
    assert "train-classifier" in out and "evaluate-classifier" in out


def test_missing_weights_are_one_line_and_exit_2(tmp_path):
    result = _run("evaluate-classifier", "--seeds", "1", "--weights", str(tmp_path / "none.pt"))
    assert result.exit_code == 2
    assert "classifier weights not found" in result.output
    assert "Traceback" not in result.output


def test_a_tiny_training_run_writes_weights_record_and_confusion(tmp_path):
    out = tmp_path / "run"
    args = ("train-classifier", "--train-scenes", "3", "--val-scenes", "2", "--epochs", "1", "--workers", "1")
    result = _run(*args, "--threads", "1", "--out", str(out))
    assert result.exit_code == 0, result.output
    assert "validation accuracy per class" in result.output and "X2_Y2_Z2_FILLET" in result.output
    for name in ("brick_cnn.pt", "training.json", "confusion.png", "dataset/meta.json", "dataset/train.npz"):
        assert (out / name).is_file(), name
    record = json.loads((out / "training.json").read_text())
    assert record["dataset"]["split_seeds"] == {"train": 0, "val": 1}
    assert len(record["history"]) == 1
    assert CnnClassifier.load(out / "brick_cnn.pt").info["settings"]["epochs"] == 1
    again = _run(*args, "--threads", "1", "--out", str(out))
    assert "dataset reused" in again.output


def test_evaluation_of_one_world_reports_three_methods(tmp_path):
    result = _run("evaluate-classifier", "--seeds", "1", "--start-seed", "2", "--workers", "1", "--out", str(tmp_path))
    assert result.exit_code == 0, result.output
    for method in ("geometry", "cnn", "fused"):
        assert method in result.output
        assert (tmp_path / f"confusion_{method}.png").is_file()
    report = json.loads((tmp_path / "evaluation.json").read_text())
    assert report["seeds"] == [2] and report["bricks"] == len(report["outcomes"])
