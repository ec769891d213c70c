"""The ``legocli train-classifier`` and ``legocli evaluate-classifier`` commands.

Only click is imported at module level; torch, the simulator and rich are imported when a command
runs, so ``legocli --help`` stays fast. Progress goes to stderr, tables to stdout. Exit codes: 0
done, 2 bad input (a :class:`~legocli.errors.LegoError`, e.g. missing weights), 130 interrupted.
"""

from __future__ import annotations

from pathlib import Path

import click

from legocli.cli_config import config_options


def _default_out(name: str) -> Path:
    """``outputs/<name>/`` under the current working directory."""
    return Path("outputs") / name


def _run_reporting_errors(fn, **options) -> None:
    """Run a command body with the CLI's one-line errors (see :func:`legocli.cli_support.run_reporting_errors`)."""
    from legocli.cli_support import run_reporting_errors

    run_reporting_errors(fn, "the outputs", **options)


def _progress(console):
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(
        TextColumn("[bold]{task.description}[/]"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[note]}"),
        TimeElapsedColumn(),
        console=console,
    )


def _fmt(value, digits: int = 3) -> str:
    """An accuracy for a table: ``-`` when there was nothing to count (None or NaN)."""
    return "-" if value is None or value != value else f"{value:.{digits}f}"


def _accuracy_table(title: str, columns: dict, samples) -> object:
    """A rich table: one row per class, the count and one accuracy column per method."""
    from rich.table import Table

    from legocli.catalog import BRICKS

    table = Table(title=title)
    table.add_column("class")
    table.add_column("n", justify="right")
    for name in columns:
        table.add_column(name, justify="right")
    for k, b in enumerate(BRICKS):
        cells = [_fmt(v[k]) for v in columns.values()]
        table.add_row(b.name, str(int(samples[k])), *cells)
    return table


def _confusion_table(title: str, confusion) -> object:
    from rich.table import Table

    from legocli.catalog import BRICKS

    table = Table(title=title)
    table.add_column("true \\ predicted")
    for k in range(len(BRICKS)):
        table.add_column(str(k), justify="right")
    for k, b in enumerate(BRICKS):
        row = [str(int(v)) if v else "." for v in confusion[k]]
        table.add_row(f"{k} {b.name}", *row)
    return table


@click.command("train-classifier")
@click.option(
    "--seed", type=click.IntRange(0, 2**31 - 1), default=0, show_default=True, help="Seed of data and training."
)
@click.option("--train-scenes", type=click.IntRange(1), default=1000, show_default=True, help="Training scenes.")
@click.option("--val-scenes", type=click.IntRange(1), default=200, show_default=True, help="Validation scenes.")
@click.option("--epochs", type=click.IntRange(1), default=10, show_default=True, help="Passes over the training crops.")
@click.option("--batch-size", type=click.IntRange(1), default=128, show_default=True, help="Crops per step.")
@click.option("--workers", type=click.IntRange(1, 64), default=2, show_default=True, help="Rendering processes.")
@click.option(
    "--threads",
    type=click.IntRange(1, 64),
    default=1,
    show_default=True,
    help="Torch threads (1 is fastest when other work shares the cores).",
)
@click.option(
    "--out",
    "out_dir",
    type=click.Path(path_type=Path, file_okay=False),
    default=None,
    help="Output folder (dataset/, brick_cnn.pt, training.json, confusion.png). Default: outputs/classifier/.",
)
@click.option("--install", is_flag=True, help="Also copy the weights over the shipped ones (package data).")
@config_options
def train_classifier_command(**options) -> None:
    """Render a crop dataset in the simulator, train the brick CNN on it, report validation accuracy.

    Scenes are assignment 3 areas (every class and pose) with random colours, light, stop pose and
    camera noise; each brick gives a top crop (upper camera) and a side crop (lower camera). The
    dataset is kept in OUT/dataset/ and reused when the seed, scene counts and randomisation are
    the same. Validation uses held-out scenes (their own seed). Prints a per-class accuracy table
    and the confusion matrix, and writes them to training.json and confusion.png. --config and
    --set change how the scenes are rendered (cameras, world, physics, vision threshold).
    """
    _run_reporting_errors(_train, **options)


def _train(
    *,
    seed: int,
    train_scenes: int,
    val_scenes: int,
    epochs: int,
    batch_size: int,
    workers: int,
    threads: int,
    out_dir: Path | None,
    install: bool,
    config_files: tuple[Path, ...],
    sets: tuple[str, ...],
) -> None:
    import shutil
    import time

    from rich.console import Console

    from legocli.config import Config
    from legocli.config.overrides import load_config
    from legocli.learning.metrics import per_class_accuracy
    from legocli.learning.train import TrainSettings, train
    from legocli.learning.workflow import DataPlan, prepare_dataset, write_training_outputs
    from legocli.perception.classification.cnn import DEFAULT_WEIGHTS

    cfg, _ = load_config(Config(), config_files, sets)
    out_dir = out_dir or _default_out("classifier")
    err, out = Console(stderr=True), Console()
    plan = DataPlan(seed, train_scenes, val_scenes, config=None if cfg == Config() else cfg.to_dict())
    settings = TrainSettings(seed=seed, epochs=epochs, batch_size=batch_size, threads=threads)
    start = time.perf_counter()
    with _progress(err) as bar:
        task = {}

        def on_start(name: str, scenes: int) -> None:
            task["id"] = bar.add_task(f"rendering {name}", total=scenes, note="scenes")

        splits, reused, data_s = prepare_dataset(
            out_dir / "dataset", plan, workers, on_start, lambda n: bar.advance(task["id"], n)
        )
    sizes = ", ".join(f"{name} {len(s)} crops" for name, s in splits.items())
    err.print(f"dataset {'reused' if reused else 'rendered'} in {out_dir / 'dataset'}: {sizes}")
    with _progress(err) as bar:
        epochs_task = {}

        def on_batch(epoch: int, done: int, total: int) -> None:
            if epoch not in epochs_task:
                epochs_task[epoch] = bar.add_task(f"epoch {epoch}/{epochs}", total=total, note="")
            bar.update(epochs_task[epoch], completed=done)

        def on_epoch(stats) -> None:
            note = f"loss {stats.train_loss:.3f} · train {stats.train_accuracy:.3f} · val {stats.val_accuracy:.4f}"
            bar.update(epochs_task[stats.epoch], note=note)

        result = train(splits["train"], splits["val"], settings, on_batch, on_epoch)
    timings = {"dataset": data_s, "training": result.duration_s, "total": time.perf_counter() - start}
    record = write_training_outputs(out_dir, result, settings, plan, timings, splits)
    confusion = result.val_confusion
    out.print(
        _accuracy_table("validation accuracy per class", {"cnn": per_class_accuracy(confusion)}, confusion.sum(1))
    )
    out.print(_confusion_table("validation confusion (rows: true class)", confusion))
    out.print(
        f"validation accuracy {_fmt(record['validation']['accuracy'], 4)} · {record['parameters']} parameters, "
        f"{record['weights_bytes'] / 1e6:.2f} MB · dataset {data_s:.0f} s · training {result.duration_s:.0f} s · "
        f"total {timings['total']:.0f} s"
    )
    out.print(f"wrote {out_dir / 'brick_cnn.pt'}, training.json, confusion.png")
    if install:
        DEFAULT_WEIGHTS.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(out_dir / "brick_cnn.pt", DEFAULT_WEIGHTS)
        out.print(f"installed as {DEFAULT_WEIGHTS}")


@click.command("evaluate-classifier")
@click.option("--seeds", "-k", "count", type=click.IntRange(1), default=30, show_default=True, help="World seeds.")
@click.option(
    "--start-seed", type=click.IntRange(0), default=0, show_default=True, help="First world seed (assignment 3 worlds)."
)
@click.option(
    "--weights", type=click.Path(path_type=Path, dir_okay=False), default=None, help="CNN weights. Default: shipped."
)
@click.option(
    "--map", "map_path", type=click.Path(path_type=Path, dir_okay=False), default=None, help="Default: assignment3."
)
@click.option("--workers", type=click.IntRange(1, 64), default=2, show_default=True, help="Processes.")
@click.option(
    "--out",
    "out_dir",
    type=click.Path(path_type=Path, file_okay=False),
    default=None,
    help="Output folder (evaluation.json, confusion_<method>.png). Default: outputs/classifier-eval/.",
)
@config_options
def evaluate_classifier_command(**options) -> None:
    """Accuracy per class of the geometric, CNN and fused classifiers on assignment 3 worlds.

    Each seed's world is generated as `legocli run -a 3` would, every area is looked at from a
    stop pose with a stop error and a noisy pose estimate, bricks are detected in the upper camera
    and each is classified by geometry, by the CNN (top and side crops) and by both fused. The
    worlds are never part of the training data (other seeds, another sampler stream). --weights
    sets vision.cnn_weights; --config and --set change the worlds, cameras and vision settings.
    """
    _run_reporting_errors(_evaluate, **options)


def _evaluate(
    *,
    count: int,
    start_seed: int,
    weights: Path | None,
    map_path: Path | None,
    workers: int,
    out_dir: Path | None,
    config_files: tuple[Path, ...],
    sets: tuple[str, ...],
) -> None:
    import dataclasses
    import json

    from rich.console import Console

    from legocli.config import Config
    from legocli.config.overrides import load_config
    from legocli.learning.evaluate import METHODS, evaluate
    from legocli.learning.metrics import per_class_accuracy, write_confusion_png
    from legocli.perception.classification.cnn import CnnClassifier

    base = Config()
    base = base.replace(vision=dataclasses.replace(base.vision, cnn_weights=str(weights) if weights else None))
    cfg, overrides = load_config(base, config_files, sets)
    weights = cfg.vision.cnn_weights
    out_dir = out_dir or _default_out("classifier-eval")
    CnnClassifier.load(weights)  # a missing or damaged file is reported before any work
    if map_path is not None and not map_path.is_file():
        from legocli.errors import LegoError

        raise LegoError(f"map not found: {map_path}")
    err, out = Console(stderr=True), Console()
    seeds = list(range(start_seed, start_seed + count))
    with _progress(err) as bar:
        task = bar.add_task("evaluating", total=count, note="seeds")
        evaluation = evaluate(
            seeds,
            weights,
            None if map_path is None else str(map_path),
            workers,
            lambda _seed: bar.advance(task),
            cfg,
        )
    confusions = {m: evaluation.confusion(m) for m in METHODS}
    samples = confusions["fused"].sum(axis=1)
    table = _accuracy_table(
        f"accuracy per class, {count} assignment 3 worlds (seeds {seeds[0]}-{seeds[-1]})",
        {m: per_class_accuracy(c) for m, c in confusions.items()},
        samples,
    )
    out.print(table)
    report = {**evaluation.to_dict(), "config": cfg.to_dict(), "overrides": overrides}
    for pose, _ in sorted(report["methods"]["fused"]["by_pose"].items()):
        parts = [f"{m} {_fmt(report['methods'][m]['by_pose'][pose]['accuracy'])}" for m in METHODS]
        out.print(f"{pose}: " + " · ".join(parts))
    overall = " · ".join(f"{m} {_fmt(report['methods'][m]['all']['accuracy'], 4)}" for m in METHODS)
    out.print(f"all {int(samples.sum())} detected bricks: {overall} · missed (not detected) {evaluation.missed}")
    out.print(_confusion_table("fused confusion (rows: true class)", confusions["fused"]))
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "evaluation.json").write_text(json.dumps(report, indent=2) + "\n")
    for m, c in confusions.items():
        write_confusion_png(out_dir / f"confusion_{m}.png", c, f"{m}, {count} assignment 3 worlds")
    out.print(f"wrote {out_dir / 'evaluation.json'} and confusion_<method>.png")
