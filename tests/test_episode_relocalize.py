"""End to end: under the default faults' pose bias, the baskets' rims keep the reports within 10 mm (slow)."""

import dataclasses

import pytest

from legocli.config import fault_profile
from legocli.mission.episode import Episode
from legocli.mission.outputs import build_summary
from legocli.mission.runner import load_inputs, make_config

pytestmark = pytest.mark.slow


def _run(relocalize: bool, seed: int = 2100):
    cfg = make_config(2, faults=fault_profile("default"))
    base = dataclasses.replace(cfg.base, landmark_relocalization=relocalize)
    cfg = cfg.replace(base=base, trace=dataclasses.replace(cfg.trace, enabled=False))
    inputs = load_inputs(cfg, seed)
    result = Episode(cfg, inputs.map_spec, inputs.world, seed).run()
    summary = build_summary(result, inputs.world, cfg, inputs.map_path, "test")
    return summary, [b["localization_error_m"] for b in summary["bricks"]]


def test_basket_rims_take_the_pose_bias_off_every_report_the_first_area_s_included():
    summary, errors = _run(True)
    fixes = [e["message"] for e in summary["events"] if e["kind"] == "relocalized"]
    assert fixes and any(m.endswith("taken off") for m in fixes), fixes
    first_fix_s = min(e["time_s"] for e in summary["events"] if e["kind"] == "relocalized")
    first_report_s = min(e["time_s"] for e in summary["events"] if e["kind"] == "classified")
    assert first_report_s < first_fix_s  # the first area was reported before any basket was seen
    assert len(errors) == 4 and all(e is not None and e <= 0.010 for e in errors), errors
    _, uncorrected = _run(False)
    assert max(uncorrected) > 0.010 and sorted(uncorrected)[2] > 2 * sorted(errors)[2], (uncorrected, errors)
