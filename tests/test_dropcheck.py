"""The drop check on synthetic depth images: a basket seen from 3 m above, with and without a new brick."""

import math

import cv2
import numpy as np
import pytest

from legocli.config import Config
from legocli.perception.camera import CameraModel
from legocli.perception.dropcheck import check_drop, register_on_rim

CAMERA_HEIGHT_M = 3.0
BASKET_XY_M = (0.0, 0.0)
INNER_M = 0.30
WALL_M = 0.01


def _camera():
    cam = CameraModel.from_config(Config().cameras.upper)
    # Looking straight down from 3 m above the basket's centre: x right, y down in the image.
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = (BASKET_XY_M[0], BASKET_XY_M[1], CAMERA_HEIGHT_M)
    return cam, T


def _heights(cam, T, boxes):
    """Depth image of a floor with axis-aligned boxes ``(x0, x1, y0, y1, top_z)`` (world, metres)."""
    u, v = cam.pixel_grid()
    ground = cam.points_at_height(u, v, 0.0, T)
    z = np.zeros(u.shape)
    for x0, x1, y0, y1, top in boxes:
        inside = (ground[..., 0] >= x0) & (ground[..., 0] <= x1) & (ground[..., 1] >= y0) & (ground[..., 1] <= y1)
        z = np.where(inside, np.maximum(z, top), z)
    return (CAMERA_HEIGHT_M - z).astype(np.float32)


def _basket(extra=()):
    h, o = INNER_M / 2, INNER_M / 2 + WALL_M
    walls = [(-o, o, -o, -h, 0.1), (-o, o, h, o, 0.1), (-o, -h, -o, o, 0.1), (h, o, -o, o, 0.1), (-h, h, -h, h, 0.005)]
    return walls + list(extra)


def _brick(x, y, z0=0.0):
    return (x - 0.016, x + 0.016, y - 0.024, y + 0.024, z0 + 0.019)


def _check(before, after, cam, T):
    return check_drop(before, after, cam, T, BASKET_XY_M, INNER_M)


def test_a_brick_on_the_basket_floor_is_in_the_basket_even_beside_others():
    cam, T = _camera()
    before = _heights(cam, T, _basket([_brick(0.08, 0.05, 0.005)]))  # an earlier delivery
    after = _heights(cam, T, _basket([_brick(0.08, 0.05, 0.005), _brick(-0.05, -0.03, 0.005)]))
    check = _check(before, after, cam, T)
    assert check.landed == "in_basket" and check.inside_px > 100 and check.outside_px == 0


def test_a_brick_dropped_onto_another_one_is_in_the_basket():
    # Two tall bricks of one class: the second lands on the first and its top stands higher than
    # the rim test's height (7 cm), though well inside the walls.
    cam, T = _camera()
    tall = (-0.03, 0.03, -0.03, 0.03, 0.045)
    on_top = (-0.02, 0.04, -0.035, 0.025, 0.085)
    before = _heights(cam, T, _basket([tall]))
    after = _heights(cam, T, _basket([tall, on_top]))
    check = _check(before, after, cam, T)
    assert check.landed == "in_basket" and check.inside_px > 100 and check.outside_px == 0


def test_a_brick_beside_the_basket_is_outside_and_located():
    cam, T = _camera()
    before = _heights(cam, T, _basket())
    after = _heights(cam, T, _basket([_brick(0.20, -0.05)]))
    check = _check(before, after, cam, T)
    assert check.landed == "outside" and check.inside_px == 0
    assert math.dist(check.outside_xy_world_m, (0.20, -0.05)) < 0.01


def test_a_brick_leaning_on_the_outside_of_a_wall_is_outside():
    cam, T = _camera()
    before = _heights(cam, T, _basket())
    after = _heights(cam, T, _basket([_brick(INNER_M / 2 + WALL_M + 0.012, 0.0)]))  # 4 mm over the wall's edge
    check = _check(before, after, cam, T)
    assert check.landed == "outside" and check.inside_px < check.outside_px


def test_specks_are_not_a_brick_and_do_not_move_the_brick():
    cam, T = _camera()
    before = _heights(cam, T, _basket())
    specks = [(x, x + 0.008, 0.1, 0.108, 0.01) for x in (-0.22, 0.21)]  # 4x4 px blobs beside the basket
    assert _check(before, _heights(cam, T, _basket(specks)), cam, T).landed == "not_seen"
    check = _check(before, _heights(cam, T, _basket([*specks, _brick(0.03, 0.02, 0.005)])), cam, T)
    assert check.landed == "in_basket" and check.outside_px == 0


def test_nothing_new_is_not_seen():
    cam, T = _camera()
    before = _heights(cam, T, _basket())
    check = _check(before, before.copy(), cam, T)
    assert check.landed == "not_seen" and check.outside_xy_world_m is None


@pytest.mark.parametrize("turn_deg, shift_px", [(1.5, (4, -3)), (-2.5, (-7, 5))])
def test_the_base_creeping_between_the_images_is_registered_away(turn_deg, shift_px):
    cam, T = _camera()
    before = _heights(cam, T, _basket())
    after_still = _heights(cam, T, _basket([_brick(-0.04, 0.06, 0.005)]))
    h, w = before.shape
    M = cv2.getRotationMatrix2D((w / 2 + 20, h / 2 - 10), turn_deg, 1.0)
    M[:, 2] += shift_px
    after = cv2.warpAffine(after_still, M, (w, h), flags=cv2.INTER_NEAREST, borderValue=CAMERA_HEIGHT_M)
    unregistered = ((before - after) > 0.004).sum()
    check = _check(before, after, cam, T)
    assert check.landed == "in_basket" and check.outside_px < 20 < check.inside_px
    assert unregistered > 5 * check.inside_px  # without registration the walls would count as new
    aligned = register_on_rim(before, after)
    mapped = aligned > 0  # pixels with nothing mapped onto them are 0
    assert mapped.mean() > 0.9 and np.mean(np.abs(aligned - after)[mapped] > 0.05) < 0.01


def test_images_of_different_shapes_are_refused():
    cam, T = _camera()
    with pytest.raises(ValueError, match="shape"):
        check_drop(np.zeros((4, 4)), np.zeros((4, 5)), cam, T, BASKET_XY_M, INNER_M)
