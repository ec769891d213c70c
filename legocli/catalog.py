"""The 11 LEGO brick classes of the course: the one place their names and geometry are defined.

Brick frame: origin at the centre of the bottom face, z up, x along the short side (X studs),
y along the long side (Y studs). Dimensions follow the course meshes: the footprint side is
``0.032 * n - 0.001`` m for ``n`` studs, the total height (studs included) is 0.038 m for Z1 and
0.057 m for Z2, and studs are 0.019 m tall (the course exaggerates them).

Sloped classes (the slope profile runs along the brick's long axis y):

* ``chamfer``: flat top with studs on the first pitch (``y < 0``), then a planar slope down to a
  low lip at ``y = +Y/2``.
* ``fillet``: flat top with studs on the first pitch row, then a concave (rounded) slope down to the
  lip over the rest of the length.
* ``twinfillet``: a flat top in the middle pitch with one stud, concave slopes down to the lip at
  both ends.
"""

from __future__ import annotations

from dataclasses import dataclass

STUD_PITCH_M = 0.032
"""Distance between neighbouring studs, metres."""
STUD_HEIGHT_M = 0.019
"""Height of a stud above the body, metres (the course meshes' value)."""
STUD_RADIUS_M = 0.0096
"""Stud radius, metres (real LEGO stud 4.8 mm diameter on an 8 mm pitch, scaled to a 32 mm pitch)."""
LIP_HEIGHT_M = 0.008
"""Height of the low edge of a slope above the ground, metres."""
BRICK_MASS_KG = 0.1
"""Every brick weighs the same in the course."""


def side_m(studs: int) -> float:
    """Footprint side of a brick with ``studs`` studs along that side, metres."""
    return STUD_PITCH_M * studs - 0.001


@dataclass(frozen=True)
class BrickClass:
    """One brick class.

    Attributes:
        index: class index 0-10, as in OUTPUT.txt; the basket of class c is the (c+1)-th basket.
        name: the course's name, e.g. ``X1_Y2_Z2_CHAMFER``.
        studs_x: studs along the short side.
        studs_y: studs along the long side.
        tall: True for Z2 (0.057 m), False for Z1 (0.038 m).
        slope: ``none``, ``chamfer``, ``fillet`` or ``twinfillet``.
    """

    index: int
    name: str
    studs_x: int
    studs_y: int
    tall: bool
    slope: str = "none"

    @property
    def size_x_m(self) -> float:
        """Footprint along the brick's x axis (the short side), metres."""
        return side_m(self.studs_x)

    @property
    def size_y_m(self) -> float:
        """Footprint along the brick's y axis (the long side), metres."""
        return side_m(self.studs_y)

    @property
    def height_m(self) -> float:
        """Total height, studs included, metres."""
        return 0.057 if self.tall else 0.038

    @property
    def body_height_m(self) -> float:
        """Height of the body without studs, metres."""
        return self.height_m - STUD_HEIGHT_M

    @property
    def size_m(self) -> tuple[float, float, float]:
        """Bounding box (x, y, z), metres."""
        return (self.size_x_m, self.size_y_m, self.height_m)

    def stud_centres_m(self) -> list[tuple[float, float]]:
        """Centres (x, y) of the studs in the brick frame, metres; studs sit only on the flat top."""
        xs = [(i - (self.studs_x - 1) / 2) * STUD_PITCH_M for i in range(self.studs_x)]
        ys = [(j - (self.studs_y - 1) / 2) * STUD_PITCH_M for j in range(self.studs_y)]
        if self.slope in ("chamfer", "fillet"):
            ys = ys[:1]  # one row at the -y end, the slope takes the rest
        elif self.slope == "twinfillet":
            ys = [0.0]
        return [(x, y) for x in xs for y in ys]

    def flat_top_y_range_m(self) -> tuple[float, float]:
        """The y interval of the flat top (at body height), metres, in the brick frame."""
        half = self.size_y_m / 2
        if self.slope in ("chamfer", "fillet"):
            return (-half, -half + STUD_PITCH_M)
        if self.slope == "twinfillet":
            return (-STUD_PITCH_M / 2, STUD_PITCH_M / 2)
        return (-half, half)


BRICKS: tuple[BrickClass, ...] = (
    BrickClass(0, "X1_Y1_Z2", 1, 1, True),
    BrickClass(1, "X1_Y2_Z1", 1, 2, False),
    BrickClass(2, "X1_Y2_Z2", 1, 2, True),
    BrickClass(3, "X1_Y2_Z2_CHAMFER", 1, 2, True, "chamfer"),
    BrickClass(4, "X1_Y2_Z2_TWINFILLET", 1, 2, True, "twinfillet"),
    BrickClass(5, "X1_Y3_Z2", 1, 3, True),
    BrickClass(6, "X1_Y3_Z2_FILLET", 1, 3, True, "fillet"),
    BrickClass(7, "X1_Y4_Z1", 1, 4, False),
    BrickClass(8, "X1_Y4_Z2", 1, 4, True),
    BrickClass(9, "X2_Y2_Z2", 2, 2, True),
    BrickClass(10, "X2_Y2_Z2_FILLET", 2, 2, True, "fillet"),
)
"""All classes, indexed by class index."""

NUM_CLASSES = len(BRICKS)


def brick(index: int) -> BrickClass:
    """The class with this index.

    Raises:
        KeyError: for an index outside 0-10.
    """
    if not 0 <= index < NUM_CLASSES:
        raise KeyError(f"brick class index must be 0-{NUM_CLASSES - 1}, got {index}")
    return BRICKS[index]


def by_name(name: str) -> BrickClass:
    """The class with this name (case-sensitive, as in OUTPUT.txt)."""
    for b in BRICKS:
        if b.name == name:
            return b
    raise KeyError(f"unknown brick class name {name!r}")


BRIGHT_COLOURS = (
    (0.90, 0.10, 0.10, 1.0),
    (0.95, 0.75, 0.05, 1.0),
    (0.10, 0.45, 0.90, 1.0),
    (0.15, 0.75, 0.25, 1.0),
    (0.95, 0.95, 0.95, 1.0),
    (0.95, 0.45, 0.05, 1.0),
)
"""Brick colours; all far above the localization threshold on the black floor."""
