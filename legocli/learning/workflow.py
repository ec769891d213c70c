"""The steps behind ``legocli train-classifier``: make or reuse the dataset, train, write the results.

Output folder::

    dataset/            the crops (see :mod:`legocli.learning.dataset`), reused by a later run
                        with the same seed, scene counts and randomisation
    brick_cnn.pt        the weights (see :mod:`legocli.perception.classification.cnn`)
    training.json       settings, dataset, per-epoch history, timings, validation confusion
    confusion.png       the validation confusion matrix

Seeds: training seed ``s`` draws the training scenes from split seed ``2 s`` and the validation
scenes from ``2 s + 1``, so validation never shares a scene with training, in this run or another.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from legocli.config import config_from_dict
from legocli.errors import LegoError
from legocli.learning.dataset import DatasetParams, Split, generate_split, load_split, read_meta, save_dataset
from legocli.learning.metrics import confusion_report, write_confusion_png


@dataclass(frozen=True)
class DataPlan:
    """Which scenes make the dataset.

    Attributes:
        seed: the run's seed (split seeds ``2 seed`` and ``2 seed + 1``).
        train_scenes: scenes of the training split.
        val_scenes: scenes of the validation split.
        params: randomisation.
        config: ``Config.to_dict()`` the scenes are rendered with (cameras, world, physics); None
            for the defaults.
    """

    seed: int
    train_scenes: int
    val_scenes: int
    params: DatasetParams = DatasetParams()
    config: dict | None = None

    @property
    def split_seeds(self) -> dict[str, int]:
        """Split name -> split seed."""
        return {"train": 2 * self.seed, "val": 2 * self.seed + 1}

    def scenes(self, split: str) -> int:
        """Number of scenes of a split."""
        return self.train_scenes if split == "train" else self.val_scenes


def _matches(meta: dict, plan: DataPlan) -> bool:
    splits = meta.get("splits", {})
    same_config = json.loads(json.dumps(meta.get("config"))) == json.loads(json.dumps(plan.config))
    return (
        same_config
        and meta.get("params") == dataclasses.asdict(plan.params)
        and all(
            splits.get(name, {}).get("seed") == seed and splits.get(name, {}).get("scenes") == plan.scenes(name)
            for name, seed in plan.split_seeds.items()
        )
    )


def prepare_dataset(
    folder: Path,
    plan: DataPlan,
    workers: int,
    on_start: Callable[[str, int], None] | None = None,
    on_scenes: Callable[[int], None] | None = None,
) -> tuple[dict[str, Split], bool, float]:
    """Load the dataset in ``folder`` if it is the planned one, else generate and write it.

    Args:
        folder: the dataset folder.
        plan: seeds, scene counts and randomisation.
        workers: rendering processes.
        on_start: called with ``(split name, scenes)`` before a split is generated.
        on_scenes: called with the number of scenes just finished.

    Returns:
        ``(splits, reused, seconds)``: the splits by name, whether they were read from the folder,
        and the time taken to generate them (0 when reused).
    """
    if (folder / "meta.json").is_file():
        try:
            meta = read_meta(folder)
        except LegoError:
            meta = {}
        if _matches(meta, plan):
            return {name: load_split(folder / f"{name}.npz") for name in plan.split_seeds}, True, 0.0
    cfg = None if plan.config is None else config_from_dict(plan.config)
    start = time.perf_counter()
    splits = {}
    for name, seed in plan.split_seeds.items():
        if on_start:
            on_start(name, plan.scenes(name))
        splits[name] = generate_split(seed, plan.scenes(name), plan.params, workers, on_scenes, cfg)
    elapsed = time.perf_counter() - start
    chosen = {n: (plan.split_seeds[n], plan.scenes(n), s) for n, s in splits.items()}
    save_dataset(folder, chosen, plan.params, plan.config)
    return splits, False, elapsed


def write_training_outputs(out_dir: Path, result, settings, plan: DataPlan, timings: dict, splits) -> dict:
    """Write the weights, ``training.json`` and ``confusion.png``; return the training record.

    Args:
        out_dir: the output folder.
        result: the :class:`legocli.learning.train.TrainResult`.
        settings: the :class:`legocli.learning.train.TrainSettings`.
        plan: the dataset plan.
        timings: named durations, seconds.
        splits: the dataset's splits by name.
    """
    from legocli.perception.classification.cnn import save_weights
    from legocli.perception.classification.network import parameter_count

    record = {
        "settings": dataclasses.asdict(settings),
        "dataset": {
            "seed": plan.seed,
            "split_seeds": plan.split_seeds,
            "scenes": {n: plan.scenes(n) for n in plan.split_seeds},
            "crops": {n: len(s) for n, s in splits.items()},
            "params": dataclasses.asdict(plan.params),
            "config": plan.config,
        },
        "parameters": parameter_count(result.model),
        "history": [dataclasses.asdict(h) for h in result.history],
        "timings_s": timings,
        "validation": confusion_report(result.val_confusion),
    }
    out_dir.mkdir(parents=True, exist_ok=True)
    weights = out_dir / "brick_cnn.pt"
    save_weights(weights, result.model, {k: record[k] for k in ("settings", "dataset", "parameters", "validation")})
    record["weights_bytes"] = weights.stat().st_size
    (out_dir / "training.json").write_text(json.dumps(record, indent=2) + "\n")
    write_confusion_png(out_dir / "confusion.png", result.val_confusion, "brick CNN, validation crops")
    return record
