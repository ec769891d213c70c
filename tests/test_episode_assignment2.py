"""End to end: assignment 2 picks every brick and drops it into its basket, touching nothing else (slow)."""

import pybullet as pb
import pytest

from legocli.mission.episode import Episode
from legocli.mission.outputs import build_summary
from legocli.mission.runner import load_inputs, make_config

pytestmark = pytest.mark.slow

ARM_LINKS = (
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
    "left_finger_link",
    "right_finger_link",
)


BODY_BOX_HALF_M = (0.45, 0.29, 0.161)
BODY_BOX_CENTRE_Z_M = 0.191
"""The base body's collision box in urdf/robot.urdf (without the arm's pedestal, which the
shoulder sits on by design)."""


LIFTED_M = 0.005
"""A held brick whose lowest point is this high above the ground has been lifted."""


class ContactWatch:
    """Checks PyBullet contacts at every control step of the mission (attached to the rig when it is ready)."""

    def __call__(self, rig):
        self.rig, self.scene, self.grasp = rig, rig.scene, rig.grip
        c = self.scene.client
        # A probe of the base's body box that collides with nothing: distance queries only.
        shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=BODY_BOX_HALF_M, physicsClientId=c)
        self.probe = pb.createMultiBody(0, shape, physicsClientId=c)
        pb.setCollisionFilterGroupMask(self.probe, -1, 0, 0, physicsClientId=c)
        self.violations: list[str] = []
        self.touched_by_arm: set[int] = set()
        self.held: set[int] = set()
        self.held_lifted: set[int] = set()
        rig.loop.on_step.append(self._check)

    def _check(self, loop):
        scene, robot, c = self.scene, loop.robot, loop.scene.client
        held = self.grasp.held
        if held is not None:
            self.held.add(held)
        t = f"t={loop.mission_time_s:.2f}"
        arm = [robot.link_index[n] for n in ARM_LINKS]
        for cp in pb.getContactPoints(robot.body, scene.ground, physicsClientId=c):
            if cp[3] in arm:
                self.violations.append(f"{t}: arm link {cp[3]} touches the ground")
        T = robot.T_world_base()
        centre = T[:3, 3] + T[:3, 2] * BODY_BOX_CENTRE_Z_M
        pb.resetBasePositionAndOrientation(self.probe, centre.tolist(), _quat(T), physicsClientId=c)
        for link in arm:
            if pb.getClosestPoints(robot.body, self.probe, 0.0, linkIndexA=link, physicsClientId=c):
                self.violations.append(f"{t}: arm link {link} touches the base")
        for body in scene.brick_bodies:
            for cp in pb.getContactPoints(robot.body, body, physicsClientId=c):
                if cp[3] in arm:
                    self.touched_by_arm.add(body)
                else:
                    self.violations.append(f"{t}: base link {cp[3]} touches brick {body}")
        if held is not None:
            # Just attached, the brick still rests on the ground (the squeezing pads may lift it off
            # its contacts for a step); once clearly lifted it must touch nothing.
            lowest_z = pb.getAABB(held, -1, physicsClientId=c)[0][2]
            lifted = held in self.held_lifted or lowest_z > LIFTED_M
            if lifted:
                self.held_lifted.add(held)
                for other in [scene.ground, *scene.brick_bodies, *scene.baskets]:
                    if other != held and pb.getContactPoints(held, other, physicsClientId=c):
                        self.violations.append(f"{t}: carried brick {held} touches body {other}")
            if pb.getClosestPoints(held, self.probe, 0.0, physicsClientId=c):
                self.violations.append(f"{t}: carried brick touches the base")
            gripper = {robot.link_index["wrist_3_link"], *robot.fingers}
            for cp in pb.getContactPoints(held, robot.body, physicsClientId=c):
                if cp[4] not in gripper:
                    self.violations.append(f"{t}: carried brick touches robot link {cp[4]}")


def _quat(T):
    from legocli.geometry.transforms import matrix_to_quat

    return matrix_to_quat(T[:3, :3]).tolist()


@pytest.mark.parametrize("seed", [0, 4])
def test_every_brick_ends_in_its_basket_and_nothing_else_is_touched(seed):
    cfg = make_config(2)
    inputs = load_inputs(cfg, seed)
    watch = ContactWatch()
    result = Episode(cfg, inputs.map_spec, inputs.world, seed, on_ready=watch).run()
    summary = build_summary(result, inputs.world, cfg, inputs.map_path, "test")
    assert result.completed, result.failures
    for b in summary["bricks"]:
        assert b["delivered_basket"] == b["true_class"], b
        assert 0 < b["arm_time_s"] <= 10.0
    assert summary["kpi"]["KPI-2-1_arm_time_median_s"] <= 8.0
    assert watch.violations == []
    # The arm touched only bricks it then held.
    assert watch.touched_by_arm <= watch.held
    assert len(watch.held) == 4
    assert watch.rig.arm.max_tracking_error_rad < 0.1
