"""The ``/scene`` entities of a trace: the map, the true bricks, the robot's estimates, planned paths.

Built from plain values (map, world, a look's estimates), as ``foxglove.SceneEntity`` dicts (see
:func:`legocli.trace.messages.entity`). Areas are labelled with their number and baskets with the
class they take, as in the report's figures.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from legocli.catalog import brick
from legocli.config import BasketConfig
from legocli.formats.mapfile import MapSpec
from legocli.formats.world import WorldSpec
from legocli.geometry.transforms import quat_from_yaw
from legocli.trace import messages as msg

AREA_RGBA = (0.2, 0.45, 1.0, 0.35)
BASKET_RGBA = (0.2, 0.8, 0.3, 0.35)
EDGE_RGBA = (0.6, 0.6, 0.6, 1.0)
LABEL_RGBA = (1.0, 1.0, 1.0, 1.0)
ESTIMATE_RGBA = (1.0, 0.55, 0.0, 0.6)
PLAN_RGBA = (1.0, 0.9, 0.1, 1.0)


def brick_frame(index: int) -> str:
    """``/tf`` frame name of brick ``index`` (its URDF frame: centre of the bottom face)."""
    return f"brick_{index}"


def map_entities(map_spec: MapSpec, world: WorldSpec, baskets: BasketConfig) -> list[dict[str, Any]]:
    """Areas, baskets, the route graph and the world's bricks (drawn in their ``brick_<i>`` frames)."""
    r = world.area_radius_m
    areas = [msg.cylinder((x, y, 0.001), (2 * r, 2 * r, 0.002), AREA_RGBA) for x, y in map_spec.areas_xy]
    area_labels = [
        msg.text((x, y, 0.3), f"area {k}", LABEL_RGBA) for k, (x, y) in enumerate(map_spec.areas_xy, start=1)
    ]
    size = (2 * baskets.outer_half_size_m,) * 2 + (baskets.wall_height_m,)
    cubes = [msg.cube((x, y, size[2] / 2), (0, 0, 0, 1), size, BASKET_RGBA) for x, y in map_spec.baskets_xy]
    basket_labels = [
        msg.text((x, y, 0.35), f"basket {c}: {brick(c).name}", LABEL_RGBA, 0.08)
        for c, (x, y) in enumerate(map_spec.baskets_xy)
    ]
    nodes = map_spec.nodes_xy
    edge_points = [(*nodes[n], 0.005) for edge in map_spec.edges for n in edge]
    entities = [
        msg.entity(0, "map/areas", cylinders=areas, texts=area_labels, metadata={"kind": "map"}),
        msg.entity(0, "map/baskets", cubes=cubes, texts=basket_labels, metadata={"kind": "map"}),
        msg.entity(
            0,
            "map/graph",
            lines=[msg.line(edge_points, EDGE_RGBA, 0.015, msg.LINE_LIST)],
            spheres=[msg.sphere((*map_spec.start_xy, 0.05), 0.1, LABEL_RGBA)],
            metadata={"kind": "map"},
        ),
    ]
    for i, b in enumerate(world.bricks):
        spec = brick(b.brick_class)
        box = msg.cube((0.0, 0.0, spec.height_m / 2), (0, 0, 0, 1), spec.size_m, b.colour_rgba)
        entities.append(
            msg.entity(
                0,
                f"brick/{i}",
                brick_frame(i),
                frame_locked=True,
                cubes=[box],
                metadata={"kind": "brick", "class": str(b.brick_class), "name": spec.name},
            )
        )
    return entities


def estimate_entity(time_ns: int, area: int, seen: Sequence) -> dict[str, Any]:
    """The brick estimates of one look at ``area``: a box and a label per detection.

    ``seen`` items have ``xy_world_m``, ``yaw_rad``, ``class_index`` and ``confidence``.
    """
    cubes, texts = [], []
    for s in seen:
        b = brick(s.class_index)
        x, y = s.xy_world_m
        cubes.append(msg.cube((x, y, b.height_m / 2), quat_from_yaw(s.yaw_rad), b.size_m, ESTIMATE_RGBA))
        texts.append(msg.text((x, y, b.height_m + 0.08), f"{b.name} ({s.confidence:.2f})", ESTIMATE_RGBA, 0.05))
    return msg.entity(
        time_ns, f"estimate/area{area}", cubes=cubes, texts=texts, metadata={"area": str(area), "kind": "estimate"}
    )


def plan_entity(time_ns: int, number: int, waypoints_xy: Sequence[Sequence[float]]) -> dict[str, Any]:
    """Planned base path number ``number`` (world x, y waypoints, m) as a line (id ``plan/<n>``)."""
    points = [(float(p[0]), float(p[1]), 0.02) for p in waypoints_xy]
    return msg.entity(
        time_ns, f"plan/{number}", lines=[msg.line(points, PLAN_RGBA, 0.03, msg.LINE_STRIP)], metadata={"kind": "plan"}
    )
