"""Brick models: committed files equal the generator's output, meshes are sound, URDFs behave in PyBullet."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pybullet as p
import pytest

from legocli.assets.bricks import generate_all, main, write_all
from legocli.assets.mesh import (
    TriangleMesh,
    face_normals,
    is_closed_and_consistent,
    mass_properties,
    parse_obj,
    signed_volume_m3,
)
from legocli.catalog import BRICK_MASS_KG, BRICKS, LIP_HEIGHT_M, STUD_RADIUS_M, BrickClass
from legocli.config import BRICK_URDF_DIR

NAMES = [b.name for b in BRICKS]
SETTLE_STEPS = 480  # 2 s at PyBullet's default 240 Hz


@pytest.fixture(scope="module")
def generated() -> dict[str, str]:
    return generate_all()


def _committed(name: str) -> str:
    return (BRICK_URDF_DIR / name).read_text(encoding="utf-8")


def _visual(b: BrickClass) -> TriangleMesh:
    return parse_obj(_committed(f"{b.name}.obj"))


def _collision(b: BrickClass) -> TriangleMesh:
    return parse_obj(_committed(f"{b.name}_collision.obj"))


def test_committed_files_equal_generator_output(generated):
    assert len(generated) == 3 * len(BRICKS)
    on_disk = {f.name for f in BRICK_URDF_DIR.iterdir() if f.suffix in (".obj", ".urdf")}
    assert on_disk == set(generated)
    for name, content in generated.items():
        assert _committed(name) == content, f"{name} is stale: run python -m legocli.assets.bricks"


def test_generator_is_deterministic(generated):
    assert generate_all() == generated


def test_write_all_writes_then_skips_unchanged(tmp_path):
    assert len(write_all(tmp_path)) == 3 * len(BRICKS)
    assert write_all(tmp_path) == []
    assert main(["--out", str(tmp_path)]) == 0
    assert not list(tmp_path.glob("*.tmp"))


@pytest.mark.parametrize("b", BRICKS, ids=NAMES)
@pytest.mark.parametrize("kind", ["visual", "collision"])
def test_mesh_is_closed_with_outward_normals(b, kind):
    mesh = _visual(b) if kind == "visual" else _collision(b)
    assert is_closed_and_consistent(mesh.triangles)
    assert signed_volume_m3(mesh) > 0


@pytest.mark.parametrize("b", BRICKS, ids=NAMES)
def test_visual_bounding_box_is_the_catalogue_size(b):
    v = _visual(b).vertices_m
    np.testing.assert_allclose(v.max(axis=0) - v.min(axis=0), b.size_m, atol=1e-6)
    np.testing.assert_allclose(v.min(axis=0), [-b.size_x_m / 2, -b.size_y_m / 2, 0.0], atol=1e-6)


@pytest.mark.parametrize("b", BRICKS, ids=NAMES)
def test_studs_only_above_the_flat_top(b):
    v = _visual(b).vertices_m
    above = v[v[:, 2] > b.body_height_m + 1e-9]
    centres = np.array(b.stud_centres_m())
    distance = np.linalg.norm(above[:, None, :2] - centres[None], axis=2).min(axis=1)
    assert np.all(distance <= STUD_RADIUS_M + 1e-6)
    tops = v[np.isclose(v[:, 2], b.height_m)]
    assert len(tops) == len(centres) * 17  # a 16-gon and its centre per stud


@pytest.mark.parametrize("b", [b for b in BRICKS if b.slope != "none"], ids=lambda b: b.name)
def test_slopes_fall_to_the_lip_the_right_way(b):
    v = _visual(b).vertices_m
    half_y = b.size_y_m / 2
    y_start, y_end = b.flat_top_y_range_m()
    far_end = v[np.isclose(v[:, 1], half_y)]
    assert far_end[:, 2].max() == pytest.approx(LIP_HEIGHT_M, abs=1e-6)
    near_end = v[np.isclose(v[:, 1], -half_y)]
    expected_near = LIP_HEIGHT_M if b.slope == "twinfillet" else b.body_height_m
    assert near_end[:, 2].max() == pytest.approx(expected_near, abs=1e-6)
    # Sample the top surface halfway down the +y slope: below the chord for a cove, on it for a chamfer.
    slope = v[(v[:, 1] > y_end + 1e-6) & (v[:, 1] < half_y - 1e-6)]
    chord_z = b.body_height_m + (slope[:, 1] - y_end) / (half_y - y_end) * (LIP_HEIGHT_M - b.body_height_m)
    if b.slope == "chamfer":
        assert len(slope) == 0  # one plane from the flat top to the lip
    else:
        top = slope[:, 2] > 1e-9
        assert np.all(slope[top, 2] <= chord_z[top] + 1e-6)  # concave: never above the chord
        assert np.any(slope[top, 2] < chord_z[top] - 2e-3)


@pytest.mark.parametrize("b", BRICKS, ids=NAMES)
def test_collision_mesh_is_convex_and_small(b):
    mesh = _collision(b)
    normals = face_normals(mesh.vertices_m, mesh.triangles)
    offsets = np.einsum("ij,ij->i", normals, mesh.vertices_m[mesh.triangles[:, 0]])
    distance = normals @ mesh.vertices_m.T - offsets[:, None]
    assert distance.max() <= 1e-9
    assert len(mesh.vertices_m) <= 40


@pytest.mark.parametrize("b", BRICKS, ids=NAMES)
def test_urdf_fields(b):
    root = ET.fromstring(_committed(f"{b.name}.urdf"))
    link = root.find("link")
    assert float(link.find("inertial/mass").get("value")) == BRICK_MASS_KG
    assert float(link.find("contact/lateral_friction").get("value")) == pytest.approx(0.8)
    assert float(link.find("contact/spinning_friction").get("value")) < 0.01
    assert float(link.find("contact/rolling_friction").get("value")) < 0.01
    assert link.find("visual/geometry/mesh").get("filename") == f"{b.name}.obj"
    assert link.find("collision/geometry/mesh").get("filename") == f"{b.name}_collision.obj"
    com_m, inertia = mass_properties(_visual(b), BRICK_MASS_KG)
    xyz = [float(c) for c in link.find("inertial/origin").get("xyz").split()]
    np.testing.assert_allclose(xyz, com_m, atol=1e-6)
    tensor = link.find("inertial/inertia")
    np.testing.assert_allclose([float(tensor.get(k)) for k in ("ixx", "iyy", "izz")], np.diag(inertia), rtol=1e-5)


@pytest.fixture(scope="module")
def client():
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(cid)


def _drop_and_settle(client: int, b: BrickClass, lying: bool) -> tuple[np.ndarray, list, list]:
    """Drop a brick 1 cm onto a plane; returns the posed visual vertices and the last two poses."""
    p.resetSimulation(physicsClientId=client)
    p.setGravity(0, 0, -9.81, physicsClientId=client)
    p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client), physicsClientId=client)
    # Lying: a quarter turn about the long axis y puts the brick's +x side down.
    orn = p.getQuaternionFromEuler([0.0, math.pi / 2, 0.0]) if lying else [0.0, 0.0, 0.0, 1.0]
    z_m = (b.size_x_m / 2 if lying else 0.0) + 0.01
    body = p.loadURDF(
        str(BRICK_URDF_DIR / f"{b.name}.urdf"),
        [0.0, 0.0, z_m],
        orn,
        flags=p.URDF_USE_INERTIA_FROM_FILE,
        physicsClientId=client,
    )
    info = p.getDynamicsInfo(body, -1, physicsClientId=client)
    assert info[0] == pytest.approx(BRICK_MASS_KG)
    assert info[1] == pytest.approx(0.8)
    T_com_link = p.invertTransform(info[3], info[4])
    poses = []
    for step in range(SETTLE_STEPS):
        p.stepSimulation(physicsClientId=client)
        if step in (SETTLE_STEPS - 121, SETTLE_STEPS - 1):
            com_pos, com_orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
            poses.append(p.multiplyTransforms(com_pos, com_orn, *T_com_link))
    pos, orn = poses[-1]
    R = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
    posed = _visual(b).vertices_m @ R.T + np.array(pos)
    return posed, poses[0], poses[-1]


def _assert_at_rest(before, after):
    assert np.linalg.norm(np.subtract(after[0], before[0])) < 5e-4  # moved < 0.5 mm in the last 0.5 s
    assert abs(np.dot(before[1], after[1])) > math.cos(0.01 / 2)  # turned < 0.01 rad


@pytest.mark.parametrize("b", BRICKS, ids=NAMES)
def test_brick_dropped_standing_rests_on_its_bottom(client, b):
    posed, before, after = _drop_and_settle(client, b, lying=False)
    _assert_at_rest(before, after)
    assert posed[:, 2].min() == pytest.approx(0.0, abs=1e-3)
    np.testing.assert_allclose(posed.max(axis=0) - posed.min(axis=0), b.size_m, atol=2e-3)


@pytest.mark.parametrize("b", BRICKS, ids=NAMES)
def test_brick_dropped_on_its_side_rests_on_its_side(client, b):
    posed, before, after = _drop_and_settle(client, b, lying=True)
    _assert_at_rest(before, after)
    assert posed[:, 2].min() == pytest.approx(0.0, abs=1e-3)
    extent = posed.max(axis=0) - posed.min(axis=0)
    np.testing.assert_allclose(sorted(extent), sorted(b.size_m), atol=2e-3)
    assert extent[2] == pytest.approx(b.size_x_m, abs=2e-3)
