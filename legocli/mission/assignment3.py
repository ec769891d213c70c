"""Assignment 3: route on the map graph, explore areas on the way, pick and deliver every brick.

The strategy (``greedy``: the report's Algorithm 1; ``plan``: exact order search) decides where to
go next from what the robot knows; the route between nodes follows the report's stop circles,
tangent points and safe intermediate positions (:mod:`legocli.planning.route`); every area passed
unexplored on the way is explored (a stop on its circle, a look). Routes are re-planned from the
estimated pose at every decision.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from legocli.errors import PlanningError
from legocli.mission.drive import MotionInterrupted
from legocli.mission.look import in_area
from legocli.planning.route import Hazard, RouteParams, hazards_for_areas, plan_route
from legocli.planning.strategy import NodeRoles, StrategyState, decide

if TYPE_CHECKING:
    from legocli.mission.episode import Episode


class Assignment3:
    """Runs the strategy loop of assignment 3 on an episode (its loop, driver, eyes, arm)."""

    def __init__(self, episode: Episode, strategy: str) -> None:
        self.ep = episode
        self.strategy = strategy
        self.roles = NodeRoles.report_layout(len(episode.map.areas_xy), len(episode.map.baskets_xy))
        self.graph = episode.map.graph()
        self.state = StrategyState(node=self.roles.start_node)
        self.route_cost = 0
        base = episode.cfg.base
        self.params = RouteParams(stop_distance_m=base.stop_distance_m)
        self.pending: dict[int, list[int]] = {}  # area -> report indexes not yet handled

    # --- knowledge --------------------------------------------------------------------------
    def _hazards(self, exclude_node: int | None) -> list[Hazard]:
        """Areas that may still hold bricks, and the baskets (never to be driven over)."""
        ep = self.ep
        nodes = ep.map.nodes_xy
        counts = {self.roles.area_node(a): self.state.count(a) for a in self.roles.areas}
        hazards = list(hazards_for_areas(self.roles.area_nodes, nodes, ep.world.area_radius_m, counts))
        basket_r = ep.cfg.baskets.outer_radius_m
        hazards += [Hazard(n, tuple(nodes[n]), basket_r) for n in self.roles.basket_nodes]
        return [h for h in hazards if h.node != exclude_node]

    def _explore(self, area: int, target: tuple[float, float, float]) -> None:
        """Look at an area from its stop pose and record every brick seen inside it."""
        ep = self.ep
        look = ep._look_at(area, target)
        centre = ep.map.areas_xy[area - 1]
        margin = ep.cfg.mission.area_margin_m
        inside = [s for s in look.seen if in_area(s.xy_world_m, centre, ep.world.area_radius_m, margin)]
        indexes = [ep.add_report(area, s) for s in inside]
        self.pending[area] = indexes
        self.state = self.state.explored(area, [ep.result.reports[i].estimated_class for i in indexes])

    # --- moving -------------------------------------------------------------------------------
    def _follow(self, path: tuple[int, ...], explore: tuple[int, ...]) -> None:
        """Drive the path's waypoints; stop and explore the unvisited areas on the way."""
        ep = self.ep
        if len(path) <= 1 and self.state.node == path[0] and not explore:
            return
        p = ep.loop.pose
        stop_nodes = {self.roles.area_node(a) for a in explore}
        radii = {n: ep.cfg.arm.basket_stop_distance_m for n in self.roles.basket_nodes}
        plan = plan_route(
            (p.x_m, p.y_m, p.yaw_rad),
            path,
            ep.map.nodes_xy,
            self._hazards(None),
            self.params,
            stop_nodes=stop_nodes,
            stop_distances_m=radii,
        )
        if ep.recorder is not None:
            ep.recorder.on_plan(ep.loop.mission_time_s, [(p.x_m, p.y_m), *(w.xy for w in plan.waypoints)])
        if not plan.clear:
            ep.event("route", f"no fully clear route along {list(path)}; driving the nearest one")
        for wp in plan.waypoints:
            ep.driver.move_to(wp.x_m, wp.y_m, wp.yaw_rad)
            if wp.stop and wp.node is not None:
                area = self.roles.area_of_node(wp.node)
                if area is not None and area not in self.state.visited:
                    self._explore(area, (wp.x_m, wp.y_m, wp.yaw_rad))
                elif wp.node in self.roles.basket_nodes or area is not None:
                    ep.driver.arrive(wp.x_m, wp.y_m, wp.yaw_rad)
        self.state = self.state.moved_to(path[-1])

    # --- the loop -----------------------------------------------------------------------------
    def run(self) -> None:
        """Decide, go, act, until the strategy says done.

        Raises:
            MissionTimeout: when the mission's time budget is used up (checked by the control loop
                at every step, and here before every decision).
        """
        ep = self.ep
        while True:
            ep.loop.check_budget()
            try:
                d = decide(self.strategy, self.graph, self.state, self.roles)
            except PlanningError as err:
                ep.result.failures.append(f"planning: {err}")
                ep.event("failed", f"planning: {err}")
                return
            if d.action == "done":
                return
            self.route_cost += d.path_cost
            try:
                self._follow(d.path, d.explore)
                if d.action == "pick":
                    self._pick(d.area, d.brick_class)
                elif d.action == "deliver":
                    self._deliver()
            except MotionInterrupted:
                # The carried brick slipped out on the way: find it and pick it up again, or give
                # it up; either way decide afresh from where the robot is.
                if not ep.recover_slip(self.carried):
                    self.state = self.state.delivered()

    def _pick(self, area: int, brick_class: int) -> None:
        ep = self.ep
        candidates = [i for i in self.pending.get(area, []) if ep.result.reports[i].estimated_class == brick_class]
        if not candidates:
            self.state = self.state.gave_up(area, brick_class)
            return
        p = ep.loop.pose
        index = min(candidates, key=lambda i: math.dist(ep.result.reports[i].estimated_xy_m, (p.x_m, p.y_m)))
        self.pending[area].remove(index)
        if ep._pick_report(index):
            self.state = self.state.picked(area, brick_class)
            self.carried = index
        else:
            self.state = self.state.gave_up(area, brick_class)

    def _deliver(self) -> None:
        ep = self.ep
        ep._store_report(self.carried, approach=False)
        self.state = self.state.delivered()
