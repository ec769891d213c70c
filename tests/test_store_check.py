"""The store lets go of a brick only with the gripper over the basket, by the pose estimate (mission/pick.py).

An arm swung out near its reach can turn the braked base under it; the store then re-localizes and
refuses a release that would miss the basket. The arm and the control loop are stand-ins here: the
store's decision is what is tested, from the estimate it is given.
"""

import math
from types import SimpleNamespace

import numpy as np

from legocli.config import ArmConfig, BasketConfig
from legocli.control.estimator import PoseEstimate
from legocli.kinematics.ik import IKResult
from legocli.mission.arm import GRIPPER_MAX_OPENING_M
from legocli.mission.pick import store

BASKET_XY = (2.0, 0.0)
START = (1.0, 0.0, 0.0)  # 1 m before the basket, facing it


class _Loop:
    """A control loop whose estimate moves to ``after`` during the swing; re-localizing gives ``truth``."""

    def __init__(self, after: tuple[float, float, float], truth: tuple[float, float, float]):
        self.pose = PoseEstimate(*after)
        self.truth = PoseEstimate(*truth)
        self.mission_time_s = 0.0
        self.relocalized = 0
        self.cfg = SimpleNamespace(base=SimpleNamespace(arrival_check_time_s=1.0))

    def relocalize(self, duration_s: float) -> PoseEstimate:
        self.relocalized += 1
        self.mission_time_s += duration_s
        self.pose = self.truth
        return self.pose


class _Arm:
    """Reaches any pose; records what the gripper was told."""

    def __init__(self, loop: _Loop):
        self.loop = loop
        self.cfg = ArmConfig()
        self.openings: list[float] = []
        self.carried = 0

    def move_tcp(self, position_base_m, yaw_base_rad, free=False) -> IKResult:
        return IKResult(np.zeros(6), 0.0, 0.0, 0, True)

    def set_gripper(self, opening_m: float) -> float:
        self.openings.append(opening_m)
        return 0.0

    def carry(self, free: bool = False) -> float:
        self.carried += 1
        return 0.0


def _store(after, truth):
    arm = _Arm(_Loop(after, truth))
    return store(arm, START, BASKET_XY, BasketConfig()), arm


def test_a_base_that_stayed_put_lets_go_over_the_basket_without_re_localizing():
    outcome, arm = _store(after=(1.001, 0.0, 0.01), truth=(1.001, 0.0, 0.01))
    assert outcome.success
    assert arm.openings == [GRIPPER_MAX_OPENING_M]
    assert arm.loop.relocalized == 0


def test_a_base_turned_under_the_arm_is_re_localized_and_the_release_refused():
    # The estimate has seen part of a 0.18 rad turn; re-localized, the gripper is 18 cm off the centre.
    outcome, arm = _store(after=(1.0, 0.0, 0.06), truth=(1.0, 0.0, 0.18))
    assert not outcome.success and "turned" in outcome.reason
    assert arm.loop.relocalized == 1
    assert arm.openings == [] and arm.carried == 1  # the brick stays in the gripper, folded back


def test_a_small_turn_found_on_re_localizing_still_lets_go():
    outcome, arm = _store(after=(1.0, 0.0, 0.04), truth=(1.0, 0.0, 0.05))  # 5 cm off: inside the walls
    assert outcome.success and arm.loop.relocalized == 1
    assert arm.openings == [GRIPPER_MAX_OPENING_M]


def test_the_limit_is_the_basket_walls_less_the_clearance():
    inner_half = BasketConfig().inner_size_m / 2.0
    yaw_at_edge = math.atan2(inner_half, 1.0)  # the gripper over the wall
    outcome, _ = _store(after=(1.0, 0.0, yaw_at_edge), truth=(1.0, 0.0, yaw_at_edge))
    assert not outcome.success
