"""End to end: drops that miss their basket are seen by the drop check and picked up again (slow)."""

import dataclasses
import re

import pytest

from legocli.config import FaultConfig
from legocli.mission.episode import Episode
from legocli.mission.outputs import build_summary
from legocli.mission.runner import load_inputs, make_config

pytestmark = pytest.mark.slow


def _run(probability: float, seed: int = 0):
    cfg = make_config(2)
    faults = FaultConfig(profile="test", early_release_probability=probability, early_release_distance_m=0.25)
    cfg = cfg.replace(faults=faults, trace=dataclasses.replace(cfg.trace, enabled=False))
    inputs = load_inputs(cfg, seed)
    result = Episode(cfg, inputs.map_spec, inputs.world, seed).run()
    return build_summary(result, inputs.world, cfg, inputs.map_path, "test")


def test_missed_drops_are_seen_recovered_and_the_robot_never_claims_a_brick_it_lost():
    # Where a released brick lands is chaotic. On seed 0 (since the basket floor stopped bricks
    # falling through it) one brick misses three times and another's re-pick fails, so nothing is
    # recovered there; seed 1 has three misses and two recoveries.
    summary = _run(0.5, seed=1)
    released = [f for f in summary["faults"]["injected"] if f["kind"] == "early_release"]
    missed = [e for e in summary["events"] if e["kind"] == "missed"]
    assert len(released) >= 3 and len(missed) >= 2
    missed_classes = {int(re.search(r"class (\d+)", e["message"]).group(1)) for e in missed}
    recovered = [b for b in summary["bricks"] if b["true_class"] in missed_classes and b["in_right_basket"]]
    assert recovered, "no brick that missed its basket was picked up and delivered"
    undelivered = [b for b in summary["bricks"] if not b["in_right_basket"]]
    assert undelivered and len(summary["failures"]) == len(undelivered)
    for b in summary["bricks"]:
        # The drop check said "in its basket" only for bricks that really are there (ground truth).
        assert (b["outcome"] == "stored") == b["in_right_basket"], b


def cfg_drops() -> int:
    return make_config(2).mission.max_drop_attempts


def test_every_drop_missing_ends_in_a_bounded_failure_with_its_reason():
    summary = _run(0.999)
    assert not any(b["in_right_basket"] for b in summary["bricks"])
    drops = [e for e in summary["events"] if e["kind"] in ("missed", "dropped")]
    assert len(drops) <= cfg_drops() * len(summary["bricks"])  # bounded: mission.max_drop_attempts per brick
    assert len(summary["failures"]) == len(summary["bricks"])
    # Each brick gives up for a reason: too many misses, or the re-pick beside the basket failing.
    assert any(f"landed beside its basket {cfg_drops()} time(s)" in f for f in summary["failures"]), summary["failures"]
