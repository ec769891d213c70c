"""Training of the brick CNN: seeded, deterministic, on the CPU.

Adam with decoupled weight decay (AdamW) under a one-cycle learning-rate schedule (Smith and
Topin, "Super-convergence", 2017), cross-entropy with label smoothing, mini-batches shuffled by a
seeded generator. Each batch is augmented: every class is mirror-symmetric about its x = 0 plane,
so a mirror image is a view of the same class; top crops are mirrored along rows, columns, both
(the half turn a detection's yaw leaves open) or neither, side crops left-right or not. A share
:attr:`TrainSettings.side_dropout` of the side crops is blanked (zeros, as when there is none), so
the network also classifies from the top crop alone.

The same seed, data, settings and thread count give the same weights bit for bit:
``torch.use_deterministic_algorithms`` is on while training, every random draw comes from a
generator seeded by the settings, and the global torch random state is restored afterwards.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from legocli.catalog import NUM_CLASSES
from legocli.learning.dataset import Split
from legocli.learning.metrics import confusion_matrix
from legocli.perception.classification.network import BrickCnn


@dataclass(frozen=True)
class TrainSettings:
    """Hyper-parameters of one training run (recorded with the weights).

    Attributes:
        seed: seeds the initial weights, the shuffling, the augmentation and dropout.
        epochs: passes over the training split.
        batch_size: crops per step.
        max_learning_rate: peak of the one-cycle schedule.
        weight_decay: AdamW's decoupled weight decay.
        label_smoothing: cross-entropy label smoothing.
        threads: torch intra-op threads.
        side_dropout: share of training side crops replaced by zeros.
    """

    seed: int = 0
    epochs: int = 10
    batch_size: int = 128
    max_learning_rate: float = 4e-3
    weight_decay: float = 1e-4
    label_smoothing: float = 0.05
    threads: int = 1
    side_dropout: float = 0.25


@dataclass(frozen=True)
class EpochStats:
    """What one epoch achieved.

    Attributes:
        epoch: 1-based epoch number.
        train_loss: mean training loss over the epoch's batches.
        train_accuracy: share of training crops classified right while training (augmented).
        val_accuracy: share of validation crops classified right after the epoch (NaN without any).
        duration_s: wall-clock time of the epoch, seconds.
    """

    epoch: int
    train_loss: float
    train_accuracy: float
    val_accuracy: float
    duration_s: float


@dataclass
class TrainResult:
    """A trained network and its record.

    Attributes:
        model: the network, in eval mode.
        history: one :class:`EpochStats` per epoch.
        val_confusion: (11, 11) counts of (true class, predicted class) on the validation split.
        duration_s: wall-clock training time, seconds.
    """

    model: BrickCnn
    history: list[EpochStats] = field(default_factory=list)
    val_confusion: np.ndarray = field(default_factory=lambda: np.zeros((NUM_CLASSES, NUM_CLASSES), np.int64))
    duration_s: float = 0.0


def augment(
    top: torch.Tensor, side: torch.Tensor, generator: torch.Generator, side_dropout: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """Random mirror images of a batch of top (N, C, H, W) and side crops, some side crops blanked."""
    draws = torch.rand((top.shape[0], 4), generator=generator)
    top, side = top.clone(), side.clone()
    rows, cols, side_flip = draws[:, 0] < 0.5, draws[:, 1] < 0.5, draws[:, 2] < 0.5
    blank = draws[:, 3] < side_dropout
    top[rows] = top[rows].flip(2)
    top[cols] = top[cols].flip(3)
    side[side_flip] = side[side_flip].flip(3)
    side[blank] = 0.0
    return top, side


@torch.no_grad()
def predict_logits(model: nn.Module, top: np.ndarray, side: np.ndarray, batch_size: int = 512) -> np.ndarray:
    """Logits (N, 11) of stored top and side crops (uint8), in eval mode."""
    model.eval()
    out = []
    for i in range(0, len(top), batch_size):
        batch = (torch.from_numpy(a[i : i + batch_size]).float() for a in (top, side))
        out.append(model(*batch).numpy())
    return np.concatenate(out) if out else np.zeros((0, NUM_CLASSES), np.float32)


def train(
    train_split: Split,
    val_split: Split,
    settings: TrainSettings,
    on_batch: Callable[[int, int, int], None] | None = None,
    on_epoch: Callable[[EpochStats], None] | None = None,
) -> TrainResult:
    """Train a fresh :class:`BrickCnn`.

    Args:
        train_split: crops to train on.
        val_split: held-out crops, evaluated after every epoch (may be empty).
        settings: hyper-parameters and seed.
        on_batch: called after each step with ``(epoch, batches done, batches per epoch)``.
        on_epoch: called after each epoch with its :class:`EpochStats`.

    Returns:
        The trained network (eval mode), per-epoch history and the validation confusion matrix.
    """
    if len(train_split) == 0:
        raise ValueError("the training split holds no crops")
    start = time.perf_counter()
    threads, deterministic = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
    torch.set_num_threads(settings.threads)
    torch.use_deterministic_algorithms(True)
    try:
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(settings.seed)
            result = _train(train_split, val_split, settings, on_batch, on_epoch)
    finally:
        torch.set_num_threads(threads)
        torch.use_deterministic_algorithms(deterministic)
    result.duration_s = time.perf_counter() - start
    return result


def _train(train_split, val_split, settings, on_batch, on_epoch) -> TrainResult:
    generator = torch.Generator().manual_seed(settings.seed)
    model = BrickCnn()
    tops = torch.from_numpy(train_split.crops)
    sides = torch.from_numpy(train_split.side)
    labels = torch.from_numpy(train_split.labels)
    n = len(train_split)
    batches = math.ceil(n / settings.batch_size)
    optimiser = torch.optim.AdamW(model.parameters(), lr=settings.max_learning_rate, weight_decay=settings.weight_decay)
    schedule = torch.optim.lr_scheduler.OneCycleLR(
        optimiser, max_lr=settings.max_learning_rate, total_steps=settings.epochs * batches
    )
    loss_fn = nn.CrossEntropyLoss(label_smoothing=settings.label_smoothing)
    result = TrainResult(model)
    for epoch in range(1, settings.epochs + 1):
        t0 = time.perf_counter()
        model.train()
        order = torch.randperm(n, generator=generator)
        loss_sum, correct = 0.0, 0
        for b in range(batches):
            idx = order[b * settings.batch_size : (b + 1) * settings.batch_size]
            top, side = augment(tops[idx].float(), sides[idx].float(), generator, settings.side_dropout)
            y = labels[idx]
            optimiser.zero_grad(set_to_none=True)
            logits = model(top, side)
            loss = loss_fn(logits, y)
            loss.backward()
            optimiser.step()
            schedule.step()
            loss_sum += float(loss.detach()) * len(idx)
            correct += int((logits.argmax(dim=1) == y).sum())
            if on_batch:
                on_batch(epoch, b + 1, batches)
        val_accuracy = math.nan
        if len(val_split):
            predicted = predict_logits(model, val_split.crops, val_split.side).argmax(axis=1)
            result.val_confusion = confusion_matrix(val_split.labels, predicted)
            val_accuracy = float(np.mean(predicted == val_split.labels))
        stats = EpochStats(epoch, loss_sum / n, correct / n, val_accuracy, time.perf_counter() - t0)
        result.history.append(stats)
        if on_epoch:
            on_epoch(stats)
    model.eval()
    return result
