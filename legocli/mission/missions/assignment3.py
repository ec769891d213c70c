"""Assignment 3 (report §2.0.3): route on the map graph, explore areas on the way, pick and deliver every brick.

The world: 0-3 bricks per area, any class, standing, lying or upside down. The strategy
(``mission.strategy``: ``greedy``, the report's Algorithm 1; ``plan``, the least expected route;
or a user's, see :mod:`legocli.mission.strategies`) decides where to go next from what the robot
knows; the route between nodes follows the report's stop circles, tangent points and safe
intermediate positions (:mod:`legocli.planning.route`); every area passed unexplored on the way is
explored (a stop on its circle, a look). Routes are re-planned from the estimated pose at every
decision. Scored as assignment 2, with the route's graph length against the oracle's.
OUTPUT.txt: the original's lines with the area.
"""

from __future__ import annotations

import math

import numpy as np

from legocli.config import Config
from legocli.errors import PlanningError
from legocli.formats.mapfile import MapSpec
from legocli.formats.world import BrickPlacement, WorldSpec
from legocli.mission.handler import BrickHandler, BrickTask
from legocli.mission.log import MissionLog
from legocli.mission.missions.base import Mission
from legocli.mission.results import EpisodeResult
from legocli.mission.rig import Rig, RigNeeds
from legocli.mission.sampling import sample_assignment3
from legocli.mission.scoring import oracle_route_length
from legocli.mission.strategies import Strategy, load_strategy
from legocli.planning.decisions import Decision, NodeRoles, StrategyState, check_decision
from legocli.planning.route import Hazard, RouteParams, hazards_for_areas, plan_route

MAX_IDLE_DECISIONS = 3
"""Decisions in a row that change nothing (same knowledge, same node, no simulated time) before the
strategy is stopped: a strategy that keeps deciding that would loop for ever."""


class Assignment3(Mission):
    """Route on the graph with a strategy; pick and deliver every brick found."""

    number = 3
    needs = RigNeeds(arm=True, baskets=True)
    output_format = "area"

    def check(self, cfg: Config) -> None:
        """Load the strategy once before anything is built (a bad spec fails at once)."""
        load_strategy(cfg.mission.strategy)

    def sample_bricks(self, map_spec: MapSpec, cfg: Config, rng: np.random.Generator) -> list[BrickPlacement]:
        """0-3 bricks per area in any pose (:func:`legocli.mission.sampling.sample_assignment3`)."""
        return sample_assignment3(map_spec, cfg.world.area_radius_m, rng)

    def run(self, rig: Rig, handler: BrickHandler, log: MissionLog) -> None:
        """Decide, go, act, until the strategy says done.

        Raises:
            MissionTimeout: when the mission's time budget is used up (the route driven until then
                is recorded all the same).
        """
        route = _RouteRun(rig, handler, log, load_strategy(rig.cfg.mission.strategy))
        try:
            route.run()
        finally:
            log.result.route_length_m = route.route_cost / 100.0

    def score(self, result: EpisodeResult, world: WorldSpec, cfg: Config) -> dict:
        """Assignment 2's scores, and the mission time as KPI-3-1."""
        scored = super().score(result, world, cfg)
        scored["kpi"]["KPI-3-1_mission_time_s"] = result.mission_time_s
        return scored

    def summary_fields(self, result: EpisodeResult, world: WorldSpec, cfg: Config) -> dict:
        """The strategy's spec, and the oracle's route length (graph metres, from ground truth)."""
        return {"strategy": cfg.mission.strategy, "oracle_route_length_m": oracle_route_length(world)}


class _RouteRun:
    """One run of the strategy loop on a rig: what the robot knows, where it is, what it carries."""

    def __init__(self, rig: Rig, handler: BrickHandler, log: MissionLog, strategy: Strategy) -> None:
        self.rig, self.handler, self.log = rig, handler, log
        self.strategy = strategy
        self.spec = rig.cfg.mission.strategy
        self.roles = NodeRoles.report_layout(len(rig.map.areas_xy), len(rig.map.baskets_xy))
        self.graph = rig.map.graph()
        self.state = StrategyState(node=self.roles.start_node)
        self.route_cost = 0
        self.params = RouteParams(stop_distance_m=rig.cfg.base.stop_distance_m)
        self.pending: dict[int, list[BrickTask]] = {}  # area -> tasks not yet handled
        self.carried: BrickTask | None = None

    def run(self) -> None:
        """The strategy loop; the control loop raises ``MissionTimeout`` when the budget is used up
        (checked at every step, and here before every decision)."""
        rig, log = self.rig, self.log
        idle = 0
        while True:
            rig.loop.check_budget()
            try:
                d = self._decide()
            except PlanningError as err:
                log.fail(f"planning: {err}")
                return
            if d.action == "done":
                return
            before = (self.state, rig.loop.mission_time_s)
            self.route_cost += d.path_cost
            self._act(d)
            idle = idle + 1 if (self.state, rig.loop.mission_time_s) == before else 0
            if idle >= MAX_IDLE_DECISIONS:
                log.fail(f"planning: strategy {self.spec}: {idle} decisions in a row changed nothing")
                return

    def _decide(self) -> Decision:
        """The strategy's decision, checked; PlanningError for one the mission cannot follow."""
        try:
            d = self.strategy(self.graph, self.state, self.roles)
        except PlanningError:
            raise
        except Exception as err:  # noqa: BLE001 - a user's strategy failing is this run's failure, told once
            raise PlanningError(f"strategy {self.spec} raised {type(err).__name__}: {err}") from err
        check_decision(self.graph, self.roles, self.state, d)
        return d

    def _act(self, d: Decision) -> None:
        """Go along the decision's path, exploring on the way, and do its action at the target.

        With a brick in the gripper, it may slip out on the way: it is recovered then, and the
        strategy decides afresh from where the robot is.
        """
        if self.carried is None:
            self._go_and_do(d)
        elif not self.handler.carrying(self.carried, lambda: self._go_and_do(d)):
            self._recover()

    def _go_and_do(self, d: Decision) -> None:
        self._follow(d.path, d.explore)
        if d.action == "pick":
            self._pick(d.area, d.brick_class)
        elif d.action == "deliver":
            self.handler.store(self.carried, approach=False)
            if self.carried.slipped:
                self._recover()
            else:
                self.state = self.state.delivered()

    def _recover(self) -> None:
        """The carried brick slipped out: find it and pick it up again, or give it up; either way
        the strategy decides afresh from where the robot is."""
        self.handler.recover(self.carried)
        if not self.carried.holding:
            self.state = self.state.delivered()

    # --- knowledge --------------------------------------------------------------------------
    def _hazards(self) -> list[Hazard]:
        """Areas that may still hold bricks, and the baskets (never to be driven over)."""
        rig = self.rig
        nodes = rig.map.nodes_xy
        counts = {self.roles.area_node(a): self.state.count(a) for a in self.roles.areas}
        hazards = list(hazards_for_areas(self.roles.area_nodes, nodes, rig.world.area_radius_m, counts))
        hazards += [Hazard(n, tuple(nodes[n]), rig.cfg.baskets.outer_radius_m) for n in self.roles.basket_nodes]
        return hazards

    def _explore(self, area: int, target: tuple[float, float, float]) -> None:
        """Look at an area from its stop pose and report every brick seen inside it."""
        handler = self.handler
        look = handler.look_at(area, target)
        tasks = [handler.report(area, s) for s in handler.bricks_in_area(area, look)]
        self.pending[area] = tasks
        self.state = self.state.explored(area, [t.report.estimated_class for t in tasks])

    # --- moving -------------------------------------------------------------------------------
    def _follow(self, path: tuple[int, ...], explore: tuple[int, ...]) -> None:
        """Drive the path's waypoints; stop and explore the unvisited areas on the way."""
        rig = self.rig
        if len(path) <= 1 and self.state.node == path[0] and not explore:
            return
        p = rig.loop.pose
        stop_nodes = {self.roles.area_node(a) for a in explore}
        radii = {n: rig.cfg.arm.basket_stop_distance_m for n in self.roles.basket_nodes}
        plan = plan_route(
            (p.x_m, p.y_m, p.yaw_rad),
            path,
            rig.map.nodes_xy,
            self._hazards(),
            self.params,
            stop_nodes=stop_nodes,
            stop_distances_m=radii,
        )
        rig.trace.on_plan(rig.loop.mission_time_s, [(p.x_m, p.y_m), *(w.xy for w in plan.waypoints)])
        if not plan.clear:
            self.log.event("route", f"no fully clear route along {list(path)}; driving the nearest one")
        for wp in plan.waypoints:
            rig.driver.move_to(wp.x_m, wp.y_m, wp.yaw_rad)
            if wp.stop and wp.node is not None:
                area = self.roles.area_of_node(wp.node)
                if area is not None and area not in self.state.visited:
                    self._explore(area, (wp.x_m, wp.y_m, wp.yaw_rad))
                elif wp.node in self.roles.basket_nodes or area is not None:
                    rig.driver.arrive(wp.x_m, wp.y_m, wp.yaw_rad)
        self.state = self.state.moved_to(path[-1])

    # --- acting -------------------------------------------------------------------------------
    def _pick(self, area: int, brick_class: int) -> None:
        candidates = [t for t in self.pending.get(area, []) if t.report.estimated_class == brick_class]
        if not candidates:
            self.state = self.state.gave_up(area, brick_class)
            return
        p = self.rig.loop.pose
        task = min(candidates, key=lambda t: math.dist(t.report.estimated_xy_m, (p.x_m, p.y_m)))
        self.pending[area].remove(task)
        self.handler.pick(task)
        if task.holding:
            self.state = self.state.picked(area, brick_class)
            self.carried = task
        else:
            self.state = self.state.gave_up(area, brick_class)


MISSION = Assignment3()
