"""The mission decides from the robot's sensors only: no module of mission/ or planning/ reads ground truth.

Read from the source with ``ast`` (nothing is imported). Three rules, each for a way truth could
leak into a decision:

1. No PyBullet call: no name of the pybullet module's API (``getContactPoints``,
   ``getClosestPoints``, ``getBasePositionAndOrientation``, ``getLinkState``, ``getAABB``,
   ``rayTest``, ``getJointState`` ...: every public callable of ``pybullet``) appears as a name or
   an attribute. (test_layers.py already keeps ``import pybullet`` inside sim/; this also catches
   a call through a module handed over from sim.)
2. No truth accessor of the simulator's objects: the bricks' and the robot's true poses
   (``T_world_brick``, ``brick_states``, ``brick_bodies``, ``true_base_pose``, ``base_com_pose``,
   ``T_world_base``, ``T_world_link``), the raw finger joints (``finger_joint_states``, ``finger_opening_m``: the
   gripper's reading is the sensor), the body handles (``client``, ``body``) and the simulator's
   grip (``held``, ``grip``, ``grasp``, and the old oracles ``touching_both_fingers``, ``slipped``
   of a grasp). Each exception is listed in :data:`ALLOWED` with why it is no decision.
3. No state of the fault injector: only its sensor-facing hooks (``wrap_pose_sensor``,
   ``perturb_image``, ``on_control_step``) and its record (``summary``) may be used.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pybullet as pb
import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "legocli"
DECIDING = ("mission", "planning")
PYBULLET_API = frozenset(n for n in dir(pb) if not n.startswith("_") and callable(getattr(pb, n)))
TRUTH = frozenset(
    {"T_world_brick", "brick_states", "brick_bodies", "true_base_pose", "base_com_pose", "T_world_base"}
    | {"T_world_link"}
    | {"finger_joint_states", "finger_opening_m", "client", "body", "held", "grip", "grasp"}
    | {"touching_both_fingers", "nearest_brick", "nudge_brick", "nudge_brick_near", "release_point"}
)
"""Attributes of the simulator's objects that are ground truth (rule 2)."""
GRIP_NAMES = frozenset({"grip", "grasp"})
"""Receivers that are the simulator's grip: nothing of them may be read (rule 2)."""
INJECTOR_API = frozenset({"wrap_pose_sensor", "perturb_image", "on_control_step", "summary"})
"""What the mission may use of the fault injector (rule 3); its config (``cfg.faults``) is another thing."""

ALLOWED: dict[tuple[str, str], str] = {
    ("mission/rig.py", "brick_bodies"): "builds the simulator's grip over the bricks (the world's side)",
    ("mission/rig.py", "grasp"): "wires the simulator's grip into the loop and the faults",
    ("mission/handler.py", "true_base_pose"): "AreaVisit.true_pose: recorded for scoring, never read back",
    ("mission/handler.py", "brick_states"): "BrickTask.truth_when_seen: recorded for scoring, never read back",
    ("mission/episode.py", "brick_states"): "the bricks' final poses, for the score after the mission",
    ("mission/worldgen.py", "brick_states"): "settling a generated world before any mission runs",
    ("mission/watch.py", "client"): "the GUI's view of the scene",
    ("mission/watch.py", "body"): "the GUI's view of the scene",
}
"""(module, name) -> why it is not a decision path."""


def _receiver(node: ast.AST) -> str | None:
    """The last name of an attribute's receiver: ``rig.faults.x`` -> ``faults``, ``faults.x`` -> ``faults``."""
    if isinstance(node, ast.Attribute):
        return node.attr
    if isinstance(node, ast.Name):
        return node.id
    return None


def _is_config(node: ast.AST) -> bool:
    """Whether ``node`` is ``cfg.faults``-like (the config section, not the injector)."""
    return isinstance(node, ast.Attribute) and _receiver(node.value) in {"cfg", "config"}


def violations(source: str, module: str) -> list[str]:
    """Every read of ground truth or injector state in ``source`` (``module`` relative to legocli/)."""
    out = []
    for node in ast.walk(ast.parse(source)):
        line = getattr(node, "lineno", 0)
        if isinstance(node, ast.Name) and node.id in PYBULLET_API:
            out.append(f"{module}:{line}: PyBullet's {node.id}")
        if not isinstance(node, ast.Attribute):
            continue
        name, receiver = node.attr, _receiver(node.value)
        if name in PYBULLET_API:
            out.append(f"{module}:{line}: PyBullet's {name}")
        elif (name in TRUTH or receiver in GRIP_NAMES) and (module, name) not in ALLOWED:
            if (module, receiver) not in ALLOWED or name not in TRUTH | {"update", "squeezing"}:
                out.append(f"{module}:{line}: ground truth {receiver}.{name}")
        elif receiver == "faults" and not _is_config(node.value) and name not in INJECTOR_API:
            if (module, name) not in ALLOWED:
                out.append(f"{module}:{line}: the fault injector's {name}")
    return out


def _modules() -> list[Path]:
    return sorted(p for d in DECIDING for p in (PACKAGE / d).rglob("*.py"))


def test_no_module_of_mission_or_planning_reads_ground_truth_or_the_injector():
    found = []
    for path in _modules():
        found += violations(path.read_text(), path.relative_to(PACKAGE).as_posix())
    assert found == []


def test_every_exception_is_still_needed():
    used = set()
    for path in _modules():
        module = path.relative_to(PACKAGE).as_posix()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Attribute) and (module, node.attr) in ALLOWED:
                used.add((module, node.attr))
    assert set(ALLOWED) - used == set()


@pytest.mark.parametrize(
    ("planted", "what"),
    [
        ("pb.getContactPoints(robot.body, b)", "PyBullet's getContactPoints"),
        ("sim.getBasePositionAndOrientation(b)", "PyBullet's getBasePositionAndOrientation"),
        ("from pybullet import getLinkState\ngetLinkState(1, 2)", "PyBullet's getLinkState"),
        ("x = rig.scene.T_world_brick(0)", "ground truth scene.T_world_brick"),
        ("pose = rig.robot.true_base_pose()", "ground truth robot.true_base_pose"),
        ("if rig.grasp.slipped(): pass", "ground truth grasp.slipped"),
        ("body = rig.grip.held", "ground truth grip.held"),
        ("w = rig.robot.finger_opening_m()", "ground truth robot.finger_opening_m"),
        ("n = len(rig.faults.records)", "the fault injector's records"),
        ("ok = rig.faults.camera_available()", "the fault injector's camera_available"),
        ("rig.faults.nudge_brick_near(xy)", "ground truth faults.nudge_brick_near"),
    ],
)
def test_the_checker_finds_a_planted_violation(planted, what):
    found = violations(
        f"def decide(rig, pb, sim, robot, b):\n    {planted.replace(chr(10), chr(10) + '    ')}\n", "mission/x.py"
    )
    assert any(what in f for f in found), found


def test_the_checker_lets_sensor_reads_and_config_through():
    clean = (
        "def decide(rig, cfg):\n"
        "    r = rig.gripper.reading()\n"
        "    img = rig.faults.perturb_image(1, 2)\n"
        "    on = cfg.faults.enabled and rig.cfg.faults.profile\n"
        "    return r.lost, rig.estimated_pose(), rig.loop.pose, img, on\n"
    )
    assert violations(clean, "mission/x.py") == []
    # An exception holds only for its module.
    assert violations("def f(rig):\n    return rig.robot.true_base_pose()\n", "mission/handler.py") == []
    assert violations("def f(rig):\n    return rig.robot.true_base_pose()\n", "mission/pick.py") != []
