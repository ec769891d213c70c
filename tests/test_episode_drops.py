"""End to end: drops that miss their basket are seen by the drop check and picked up again (slow)."""

import dataclasses
import re

import pytest

from legocli.config import FaultConfig
from legocli.mission.episode import Episode
from legocli.mission.handler import MAX_CARRY_SLIPS
from legocli.mission.outputs import build_summary
from legocli.mission.runner import load_inputs, make_config

pytestmark = pytest.mark.slow


def _run(release_per_s: float, seed: int = 0, push_mps: float = 0.3):
    cfg = make_config(2)
    faults = FaultConfig(
        profile="test", early_release_per_s=release_per_s, early_release_zone_m=0.5, early_release_push_mps=push_mps
    )
    cfg = cfg.replace(faults=faults, trace=dataclasses.replace(cfg.trace, enabled=False))
    inputs = load_inputs(cfg, seed)
    result = Episode(cfg, inputs.map_spec, inputs.world, seed).run()
    return build_summary(result, inputs.world, cfg, inputs.map_path, "test")


@pytest.fixture(scope="module")
def early_releases():
    """Three seeds whose gripper often lets go near the baskets."""
    return [_run(0.4, seed) for seed in (0, 1, 2)]


def test_early_releases_are_sensed_recovered_and_the_robot_never_claims_a_brick_it_lost(early_releases):
    # Where a released brick lands is chaotic, so no seed is singled out: over the three, bricks
    # are let go early, and some of those are found again and delivered.
    released, recovered = 0, 0
    for summary in early_releases:
        let_go = [f for f in summary["faults"]["injected"] if f["kind"] == "early_release"]
        released += len(let_go)
        classes = {int(re.search(r"class (\d+)", f["detail"]).group(1)) for f in let_go}
        recovered += sum(b["true_class"] in classes and b["in_right_basket"] for b in summary["bricks"])
        _claims_only_what_it_did(summary)
    assert released >= 3 and recovered >= 1, (released, recovered)


def _claims_only_what_it_did(summary) -> None:
    """ "Stored" only for bricks really in their basket (ground truth), and a failure for every other
    one (a brick let go over its basket may land in it while the robot gives it up: more failures
    than undelivered bricks is no lie)."""
    undelivered = [b for b in summary["bricks"] if not b["in_right_basket"]]
    assert len(summary["failures"]) >= len(undelivered), summary["failures"]
    for b in summary["bricks"]:
        assert b["outcome"] != "stored" or b["in_right_basket"], b
        assert b["in_right_basket"] or b["outcome"] not in ("stored", "picked", "reported"), b


def test_a_gripper_always_letting_go_near_baskets_ends_in_bounded_failures_with_their_reasons():
    summary = _run(1000.0, push_mps=1.5)
    bricks, events = summary["bricks"], summary["events"]
    arm = make_config(2).arm
    # Bounded: per brick, at most max_pick_attempts per pick, one pick per slip and per missed drop.
    per_brick = arm.max_pick_attempts * (MAX_CARRY_SLIPS + make_config(2).mission.max_drop_attempts + 1)
    assert len([e for e in events if e["kind"] in ("picked", "retry")]) <= per_brick * len(bricks)
    assert sum(not b["in_right_basket"] for b in bricks) >= len(bricks) // 2
    _claims_only_what_it_did(summary)
