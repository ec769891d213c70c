"""Every message a trace holds validates against the JSON Schema of its schema name (Foxglove's definitions)."""

from __future__ import annotations

import copy
import io
import json

import jsonschema
import pytest
from mcap.reader import make_reader
from trace_synth import write_synthetic_trace

from legocli.trace.channels import CAMERA_TOPICS, TOPIC_SCHEMAS
from legocli.trace.schemas import SCHEMAS


def _strict(schema):
    """The schema with ``additionalProperties: false`` on every object that lists its properties.

    Foxglove's schemas allow extra keys; the strict form also catches a misspelt field name, which
    Foxglove would silently ignore.
    """
    schema = copy.deepcopy(schema)

    def walk(node):
        if isinstance(node, dict):
            if node.get("type") == "object" and "properties" in node and "additionalProperties" not in node:
                node["additionalProperties"] = False
            for value in node.values():
                walk(value)
        elif isinstance(node, list):
            for value in node:
                walk(value)

    walk(schema)
    return schema


@pytest.fixture(scope="module")
def trace_bytes(tmp_path_factory):
    path = tmp_path_factory.mktemp("trace") / "trace.mcap"
    write_synthetic_trace(path, duration_s=2.0)
    return path.read_bytes()


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_schemas_are_valid_json_schemas_named_by_their_title(name):
    jsonschema.Draft202012Validator.check_schema(SCHEMAS[name])
    assert SCHEMAS[name]["title"] == name


def test_every_message_validates_against_its_schema(trace_bytes):
    reader = make_reader(io.BytesIO(trace_bytes))
    summary = reader.get_summary()
    validators = {}
    seen_schemas = set()
    count = 0
    for schema, channel, message in reader.iter_messages():
        assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
        if schema.name not in validators:
            # The schema shipped inside the file is the one of this package.
            assert json.loads(schema.data) == SCHEMAS[schema.name]
            validators[schema.name] = jsonschema.Draft202012Validator(_strict(SCHEMAS[schema.name]))
        errors = list(validators[schema.name].iter_errors(json.loads(message.data)))
        assert not errors, f"{channel.topic}: {errors[0].message} at {list(errors[0].absolute_path)}"
        seen_schemas.add(schema.name)
        count += 1
    assert count > 100
    assert seen_schemas == set(SCHEMAS), "the synthetic trace exercises every schema"
    topics = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    for topic, name in TOPIC_SCHEMAS.items():
        assert topics[topic] == name
    for camera in ("upper", "lower"):
        for kind, name in CAMERA_TOPICS.items():
            assert topics[f"/camera/{camera}/{kind}"] == name


def test_schema_known_answers_from_foxglove_definitions():
    # Spot checks against Foxglove's published definitions: required lists, enums, times.
    entity = SCHEMAS["foxglove.SceneUpdate"]["properties"]["entities"]["items"]
    assert entity["required"] == [
        "timestamp",
        "frame_id",
        "id",
        "lifetime",
        "frame_locked",
        "metadata",
        "arrows",
        "cubes",
        "spheres",
        "cylinders",
        "lines",
        "triangles",
        "texts",
        "models",
    ]
    line = entity["properties"]["lines"]["items"]
    assert [v["const"] for v in line["properties"]["type"]["oneOf"]] == [0, 1, 2]
    assert line["required"] == ["type", "pose", "thickness", "scale_invariant", "points", "color", "colors", "indices"]
    log = SCHEMAS["foxglove.Log"]
    assert [v["title"] for v in log["properties"]["level"]["oneOf"]] == [
        "UNKNOWN",
        "DEBUG",
        "INFO",
        "WARNING",
        "ERROR",
        "FATAL",
    ]
    stamp = SCHEMAS["foxglove.FrameTransforms"]["properties"]["transforms"]["items"]["properties"]["timestamp"]
    assert stamp["properties"]["nsec"] == {"type": "integer", "minimum": 0, "maximum": 999_999_999}
    cal = SCHEMAS["foxglove.CameraCalibration"]["properties"]
    assert (cal["K"]["minItems"], cal["R"]["minItems"], cal["P"]["minItems"]) == (9, 9, 12)
    joint = SCHEMAS["foxglove.JointStates"]["properties"]["joints"]["items"]
    assert joint["required"] == ["name"]


def test_a_misspelt_field_fails_validation():
    bad = {
        "timestamp": {"sec": 0, "nsec": 0},
        "frame_id": "world",
        "pose": {"position": {"x": 0, "y": 0, "z": 0}, "orientation": {"x": 0, "y": 0, "z": 0, "W": 1}},
    }
    validator = jsonschema.Draft202012Validator(_strict(SCHEMAS["foxglove.PoseInFrame"]))
    assert list(validator.iter_errors(bad))
    bad["pose"]["orientation"] = {"x": 0, "y": 0, "z": 0, "w": 1}
    bad["timestamp"]["nsec"] = 1_000_000_000
    assert list(validator.iter_errors(bad))
