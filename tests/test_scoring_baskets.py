"""Ground truth of a delivery: which basket a brick rests in at the end (legocli.mission.scoring)."""

from legocli.config import BasketConfig
from legocli.mission.scoring import delivered_basket

BASKETS_XY = [(0.0, 0.0), (2.0, 0.0)]
CFG = BasketConfig()
LEVEL = (0.0, 0.0, 0.0, 1.0)


def _at(x, y, z):
    return {"position": [x, y, z], "orientation_xyzw": LEVEL}


def test_a_brick_on_the_floor_of_a_basket_is_in_it():
    assert delivered_basket(_at(2.05, -0.1, 0.01), 9, BASKETS_XY, CFG) == 1


def test_a_brick_piled_on_another_inside_the_walls_is_in_the_basket():
    # A 2x2x2 (3.8 cm) resting on another: its origin 6.7 cm up, its centre above the 10 cm walls.
    assert delivered_basket(_at(0.02, 0.01, 0.09), 9, BASKETS_XY, CFG) == 0


def test_a_brick_outside_the_inner_square_or_far_above_is_not():
    assert delivered_basket(_at(0.16, 0.0, 0.0), 9, BASKETS_XY, CFG) is None  # on the wall's line
    assert delivered_basket(_at(0.4, 0.0, 0.0), 9, BASKETS_XY, CFG) is None  # beside the basket
    assert delivered_basket(_at(0.0, 0.0, 0.5), 9, BASKETS_XY, CFG) is None  # stuck high above it
