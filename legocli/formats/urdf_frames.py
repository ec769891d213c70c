"""Read fixed frames and joint limits from a URDF file, with the standard library's XML parser.

This is how the camera models get their extrinsics from the robot description (one source of truth):
``fixed_transform(ROBOT_URDF, "base_link", "upper_camera_link")``. A joint's ``<origin xyz rpy>`` is
the transform from the parent link frame to the child link frame at joint position zero, with
``R = Rz(yaw) Ry(pitch) Rx(roll)`` (URDF specification).
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from legocli.errors import InputFileError
from legocli.geometry.transforms import invert, rpy_to_matrix, se3


@dataclass(frozen=True)
class JointLimits:
    """Limits of one URDF joint, in SI units of the joint's kind.

    Attributes:
        joint_type: URDF type (``revolute``, ``continuous``, ``prismatic``, ``fixed``, ...).
        lower: lowest position, rad or m (``-inf`` for a continuous or unlimited joint).
        upper: highest position, rad or m (``+inf`` for a continuous or unlimited joint).
        velocity: largest speed, rad/s or m/s (``inf`` when not given).
        effort: largest torque or force, N·m or N (``inf`` when not given).
    """

    joint_type: str
    lower: float
    upper: float
    velocity: float
    effort: float


@dataclass(frozen=True)
class _Joint:
    name: str
    joint_type: str
    parent: str
    child: str
    T_parent_child: tuple[tuple[float, ...], ...]
    limit: dict[str, str]


@dataclass(frozen=True)
class _Tree:
    links: frozenset[str]
    joints: dict[str, _Joint]
    joint_of_child: dict[str, _Joint]


def _floats(text: str | None, default: tuple[float, float, float], path: Path, what: str) -> np.ndarray:
    if text is None:
        return np.array(default, dtype=float)
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise InputFileError(path, None, f"{what}: not three numbers: {text!r}") from None
    if len(values) != 3:
        raise InputFileError(path, None, f"{what}: expected three numbers, got {text!r}")
    return np.array(values, dtype=float)


@functools.lru_cache(maxsize=8)
def _load(path_str: str, mtime_ns: int) -> _Tree:
    """Parse once per file version; the mtime in the key refreshes the cache when the file changes."""
    del mtime_ns
    path = Path(path_str)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise InputFileError(path, None, f"cannot read URDF: {exc}") from None
    links = frozenset(link.get("name", "") for link in root.findall("link"))
    joints: dict[str, _Joint] = {}
    for elem in root.findall("joint"):
        name = elem.get("name", "")
        parent, child, origin = elem.find("parent"), elem.find("child"), elem.find("origin")
        if parent is None or child is None:
            raise InputFileError(path, None, f"joint {name!r} lacks a parent or a child")
        xyz = _floats(None if origin is None else origin.get("xyz"), (0, 0, 0), path, f"joint {name} xyz")
        rpy = _floats(None if origin is None else origin.get("rpy"), (0, 0, 0), path, f"joint {name} rpy")
        T = se3(rpy_to_matrix(*rpy), xyz)
        limit = elem.find("limit")
        joints[name] = _Joint(
            name=name,
            joint_type=elem.get("type", ""),
            parent=parent.get("link", ""),
            child=child.get("link", ""),
            T_parent_child=tuple(tuple(row) for row in T.tolist()),
            limit=dict(limit.attrib) if limit is not None else {},
        )
    joint_of_child = {j.child: j for j in joints.values()}
    return _Tree(links=links, joints=joints, joint_of_child=joint_of_child)


def _tree(urdf_path: str | Path) -> tuple[Path, _Tree]:
    path = Path(urdf_path).resolve()
    try:
        mtime_ns = path.stat().st_mtime_ns
    except OSError as exc:
        raise InputFileError(path, None, f"cannot read URDF: {exc}") from None
    return path, _load(str(path), mtime_ns)


def _joint(urdf_path: str | Path, joint_name: str) -> _Joint:
    path, tree = _tree(urdf_path)
    if joint_name not in tree.joints:
        raise InputFileError(path, None, f"no joint named {joint_name!r}")
    return tree.joints[joint_name]


def joint_transform(urdf_path: str | Path, joint_name: str) -> np.ndarray:
    """Transform ``T_parent_child`` of a joint's origin (the joint at position zero).

    Args:
        urdf_path: the URDF file.
        joint_name: a joint of that file.

    Returns:
        4x4 homogeneous transform from the child link frame to the parent link frame.

    Raises:
        InputFileError: the file cannot be read or has no such joint.
    """
    return np.array(_joint(urdf_path, joint_name).T_parent_child)


def _chain_to_ancestor(path: Path, tree: _Tree, link: str) -> list[_Joint]:
    """Joints from ``link`` up to the root, nearest first."""
    chain: list[_Joint] = []
    seen = {link}
    while link in tree.joint_of_child:
        joint = tree.joint_of_child[link]
        chain.append(joint)
        link = joint.parent
        if link in seen:
            raise InputFileError(path, None, f"kinematic loop through link {link!r}")
        seen.add(link)
    return chain


def fixed_transform(urdf_path: str | Path, from_link: str, to_link: str) -> np.ndarray:
    """Transform ``T_from_to`` between two links joined only by fixed joints.

    Example: ``fixed_transform(ROBOT_URDF, "base_link", "upper_camera_link")`` is the upper camera's
    optical frame in the base frame.

    Args:
        urdf_path: the URDF file.
        from_link: the frame the result maps into.
        to_link: the frame the result maps from.

    Returns:
        4x4 homogeneous transform, ``p_from = T @ p_to``.

    Raises:
        InputFileError: unknown link, links in different trees, or a movable joint on the path.
    """
    path, tree = _tree(urdf_path)
    for link in (from_link, to_link):
        if link not in tree.links:
            raise InputFileError(path, None, f"no link named {link!r}")
    up_from = _chain_to_ancestor(path, tree, from_link)
    up_to = _chain_to_ancestor(path, tree, to_link)
    ancestors_of_from = [from_link] + [j.parent for j in up_from]
    ancestors_of_to = [to_link] + [j.parent for j in up_to]
    common = next((link for link in ancestors_of_to if link in set(ancestors_of_from)), None)
    if common is None:
        raise InputFileError(path, None, f"links {from_link!r} and {to_link!r} are not connected")
    T_common_to = _compose(up_to[: ancestors_of_to.index(common)], path)
    T_common_from = _compose(up_from[: ancestors_of_from.index(common)], path)
    return invert(T_common_from) @ T_common_to


def _compose(chain: list[_Joint], path: Path) -> np.ndarray:
    """Product of the fixed joints of ``chain`` (nearest the link first): ``T_top_link``."""
    T = np.eye(4)
    for joint in chain:
        if joint.joint_type != "fixed":
            raise InputFileError(path, None, f"joint {joint.name!r} between the frames is not fixed")
        T = np.array(joint.T_parent_child) @ T
    return T


def _limit_value(joint: _Joint, key: str, default: float, path: Path) -> float:
    text = joint.limit.get(key)
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        raise InputFileError(path, None, f"joint {joint.name!r}: limit {key}={text!r}") from None


def joint_limits(urdf_path: str | Path, joint_name: str) -> JointLimits:
    """Position, velocity and effort limits of a joint.

    A continuous joint has no position limits (``lower = -inf``, ``upper = +inf``); missing velocity or
    effort attributes read as ``inf``.

    Args:
        urdf_path: the URDF file.
        joint_name: a joint of that file.

    Raises:
        InputFileError: the file cannot be read, has no such joint, or a limit is not a number.
    """
    path, _ = _tree(urdf_path)
    joint = _joint(urdf_path, joint_name)
    unlimited = joint.joint_type in ("continuous", "floating", "planar") or not joint.limit
    lower = -math.inf if unlimited else _limit_value(joint, "lower", 0.0, path)
    upper = math.inf if unlimited else _limit_value(joint, "upper", 0.0, path)
    return JointLimits(
        joint_type=joint.joint_type,
        lower=lower,
        upper=upper,
        velocity=_limit_value(joint, "velocity", math.inf, path),
        effort=_limit_value(joint, "effort", math.inf, path),
    )


def rigid_ancestor(urdf_path: str | Path, link: str) -> str:
    """The nearest ancestor of ``link`` (or the link itself) not attached to its parent by a fixed joint.

    This is the body a physics engine merges ``link`` into when it merges fixed links.
    """
    path, tree = _tree(urdf_path)
    if link not in tree.links:
        raise InputFileError(path, None, f"no link named {link!r}")
    while link in tree.joint_of_child and tree.joint_of_child[link].joint_type == "fixed":
        link = tree.joint_of_child[link].parent
    return link
