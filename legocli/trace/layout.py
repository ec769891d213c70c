"""``legocli layout``: a Foxglove layout for legocli's traces and live runs.

The file is a layout as Foxglove exports it (``configById``, ``layout`` as a split tree of panel
ids, ``globalVariables``, ``userNodes``, ``playbackConfig``), imported in the app with Layouts ->
Import from file. It holds:

- a 3D panel following ``base_link`` with ``/scene`` (map, bricks, estimates, plans), ``/tf`` and
  ``/base/pose`` (the estimate, an arrow), and the robot drawn from its URDF (a file path: the
  desktop app reads it; the web app shows the frames without the model);
- the images of both cameras (``/camera/<name>/image`` with their calibration);
- the event log (``/events``);
- plots of the base's pose error (``/base/pose_error``) and of the joint states (``/joint_states``).

Every topic and field it names comes from :mod:`legocli.trace.channels` and
:mod:`legocli.trace.schemas`, the joints from the robot's URDF (a test checks them against the
trace's schemas and the kinematics' names of the arm's joints).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from legocli.config import ROBOT_URDF
from legocli.trace.channels import CAMERAS, camera_topic
from legocli.trace.state import joint_frames

ARM_TIP_LINK = "tool0"
"""The arm's flange: the joint plot shows the movable joints between ``base_link`` and it."""


def arm_joints(urdf_path: str | Path = ROBOT_URDF, tip: str = ARM_TIP_LINK) -> list[str]:
    """The movable joints on the URDF's chain from its root to ``tip``, root first (the UR5's six)."""
    by_child = {j.child: j for j in joint_frames(urdf_path)}
    chain = []
    link = tip
    while link in by_child:
        joint = by_child[link]
        if joint.kind != "fixed":
            chain.append(joint.name)
        link = joint.parent
    return chain[::-1]


def _series(path: str, label: str) -> dict[str, Any]:
    return {"value": path, "label": label, "enabled": True, "timestampMethod": "receiveTime"}


def _plot(title: str, series: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "foxglovePanelTitle": title,
        "paths": series,
        "showLegend": True,
        "legendDisplay": "floating",
        "showXAxisLabels": True,
        "showYAxisLabels": True,
        "xAxisVal": "timestamp",
        "isSynced": True,
    }


def _three_d(urdf_path: Path) -> dict[str, Any]:
    return {
        "foxglovePanelTitle": "robot and map (follows base_link)",
        "followTf": "base_link",
        "followMode": "follow-position",
        "cameraState": {
            "perspective": True,
            "distance": 6.0,
            "phi": 55.0,
            "thetaOffset": 45.0,
            "targetOffset": [0.0, 0.0, 0.0],
            "target": [0.0, 0.0, 0.0],
            "targetOrientation": [0.0, 0.0, 0.0, 1.0],
            "fovy": 45.0,
            "near": 0.01,
            "far": 500.0,
        },
        "scene": {"backgroundColor": "#1b1d22", "transforms": {"showLabel": False, "axisScale": 0.25}},
        "transforms": {},
        "topics": {
            "/scene": {"visible": True},
            "/base/pose": {"visible": True, "type": "arrow", "color": "#ff8c00ff"},
        },
        "layers": {
            "grid": {
                "layerId": "foxglove.Grid",
                "instanceId": "grid",
                "label": "floor grid (1 m)",
                "visible": True,
                "frameId": "world",
                "size": 14,
                "divisions": 14,
                "lineWidth": 1,
                "color": "#3a3f4b",
                "position": [0, 0, 0],
                "rotation": [0, 0, 0],
            },
            "robot": {
                "layerId": "foxglove.Urdf",
                "instanceId": "robot",
                "label": "legocli robot (URDF)",
                "visible": True,
                "sourceType": "filePath",
                "filePath": str(urdf_path),
                "framePrefix": "",
            },
        },
        "publish": {"type": "point"},
        "imageMode": {},
    }


def layout(urdf_path: str | Path = ROBOT_URDF) -> dict[str, Any]:
    """The layout as a JSON-ready dict (``urdf_path``: the robot model the 3D panel draws)."""
    urdf_path = Path(urdf_path).resolve()
    images = {
        f"Image!{name}": {
            "foxglovePanelTitle": f"{name} camera",
            "imageMode": {
                "imageTopic": camera_topic(name, "image"),
                "calibrationTopic": camera_topic(name, "calibration"),
            },
        }
        for name in CAMERAS
    }
    joints = [_series(f'/joint_states.joints[:]{{name=="{n}"}}.position', f"{n} (rad)") for n in arm_joints(urdf_path)]
    config = {
        "3D!robot": _three_d(urdf_path),
        **images,
        "RosOut!events": {
            "foxglovePanelTitle": "mission events",
            "searchTerms": [],
            "minLogLevel": 1,
            "topicToRender": "/events",
        },
        "Plot!pose_error": _plot(
            "base pose error (estimate - truth)",
            [
                _series("/base/pose_error.position_m", "position error (m)"),
                _series("/base/pose_error.yaw_rad", "heading error (rad)"),
            ],
        ),
        "Plot!joints": _plot("arm joint positions", joints),
    }
    first_image, second_image = images
    right = {
        "direction": "column",
        "first": {"direction": "row", "first": first_image, "second": second_image, "splitPercentage": 50},
        "second": {
            "direction": "column",
            "first": "RosOut!events",
            "second": {"direction": "row", "first": "Plot!pose_error", "second": "Plot!joints"},
            "splitPercentage": 40,
        },
        "splitPercentage": 38,
    }
    return {
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1.0},
        "layout": {"direction": "row", "first": "3D!robot", "second": right, "splitPercentage": 55},
    }


def panel_ids(node) -> list[str]:
    """The panel ids of a layout's split tree, left to right."""
    if isinstance(node, str):
        return [node]
    return panel_ids(node["first"]) + panel_ids(node["second"])
