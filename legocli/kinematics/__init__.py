"""Arm kinematics with Pinocchio: the UR5 + gripper model built from ``urdf/robot.urdf``, FK and IK.

Quaternions are not used here: poses are 4x4 homogeneous matrices ``T_base_frame``. The package's
names are loaded lazily, so :mod:`legocli.kinematics.names` (plain data: joint and frame names,
the carry pose) can be imported by the simulator without loading Pinocchio.
"""

from importlib import import_module

_EXPORTS = {
    "ArmModel": "model",
    "Clearance": "model",
    "IKOptions": "ik",
    "IKResult": "ik",
    "solve_ik": "ik",
    "top_down_rotation": "ik",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(import_module(f"legocli.kinematics.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'legocli.kinematics' has no attribute {name!r}")
