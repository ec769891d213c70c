"""``legocli layout``: the Foxglove layout names only topics, fields and joints the traces have."""

from __future__ import annotations

import json
import re

from click.testing import CliRunner

from legocli.cli import cli
from legocli.config import ROBOT_URDF
from legocli.kinematics.names import ARM_JOINT_NAMES
from legocli.trace.channels import channel_specs
from legocli.trace.layout import layout, panel_ids
from legocli.trace.schemas import SCHEMAS
from legocli.trace.state import joint_frames

TOPICS = {s.topic: s.schema_name for s in channel_specs()}


def _fields(schema: dict, path: list[str]) -> bool:
    """Whether a message path (``joints[:]{...}``, ``position``) names fields of ``schema``."""
    node = schema
    for part in path:
        name = part.split("[")[0]
        if node.get("type") == "array":
            node = node["items"]
        if name not in node.get("properties", {}):
            return False
        node = node["properties"][name]
        if "[" in part:
            node = node["items"]
    return True


def test_every_panel_of_the_split_tree_is_configured_and_vice_versa():
    data = layout()
    ids = panel_ids(data["layout"])
    assert sorted(ids) == sorted(data["configById"])
    kinds = {i.split("!")[0] for i in ids}
    assert kinds == {"3D", "Image", "RosOut", "Plot"}
    assert sum(i.startswith("Image!") for i in ids) == 2 and sum(i.startswith("Plot!") for i in ids) == 2


def test_panels_name_only_the_traces_topics_and_fields():
    cfg = layout()["configById"]
    three_d = cfg["3D!robot"]
    assert three_d["followTf"] == "base_link"
    assert set(three_d["topics"]) <= set(TOPICS) and "/scene" in three_d["topics"]
    urdf = three_d["layers"]["robot"]
    assert urdf["layerId"] == "foxglove.Urdf" and urdf["filePath"] == str(ROBOT_URDF.resolve())
    for name in ("upper", "lower"):
        mode = cfg[f"Image!{name}"]["imageMode"]
        assert TOPICS[mode["imageTopic"]] == "foxglove.CompressedImage"
        assert TOPICS[mode["calibrationTopic"]] == "foxglove.CameraCalibration"
    assert TOPICS[cfg["RosOut!events"]["topicToRender"]] == "foxglove.Log"
    movable = {j.name for j in joint_frames(ROBOT_URDF) if j.kind != "fixed"}
    plotted = []
    for panel in ("Plot!pose_error", "Plot!joints"):
        for series in cfg[panel]["paths"]:
            topic, _, rest = series["value"].partition(".")
            assert topic in TOPICS, series
            path = [re.sub(r"\{.*\}", "", p) for p in re.split(r"\.(?![^{]*\})", rest)]
            assert _fields(SCHEMAS[TOPICS[topic]], path), series
            plotted += re.findall(r'name=="([^"]+)"', series["value"])
    assert plotted == list(ARM_JOINT_NAMES) and set(plotted) <= movable
    pose_error = [s["value"] for s in cfg["Plot!pose_error"]["paths"]]
    assert pose_error == ["/base/pose_error.position_m", "/base/pose_error.yaw_rad"]


def test_layout_command_writes_the_layout(tmp_path):
    out = tmp_path / "sub" / "legocli-layout.json"
    result = CliRunner().invoke(cli, ["layout", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert json.loads(out.read_text()) == json.loads(json.dumps(layout()))


def test_layout_command_refuses_a_folder(tmp_path):
    result = CliRunner().invoke(cli, ["layout", "-o", str(tmp_path)])
    assert result.exit_code == 2 and "Traceback" not in result.output
