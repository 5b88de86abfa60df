"""The controllers the learned one is compared with in the room (Sec. V-B): an oracle
that tries each action in the simulator before committing, classic obstacle avoidance
that treats every object as an obstacle, and random actions.

Each has the learned ``Controller``'s interface (``decide``, ``step``), so ``wander``
drives them all alike; the first two use the same priorities and random-turn fallback.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from traversa.config import RobotParams, ScannerParams
from traversa.control.controller import (
    Decision,
    InPlaceTurns,
    default_priorities,
    or_random_turn,
)
from traversa.perception import scanner
from traversa.world.robot import Action

__all__ = [
    "ObstacleAvoidanceController",
    "OracleController",
    "RandomController",
    "corridor_mask",
    "robot_frame_points",
]

#: Poses sampled along an action's arc to sweep the robot's footprint.
_CORRIDOR_POSES = 25


def _turns(actions: Sequence[Action]) -> list[str]:
    turns = [a.name for a in actions if a.heading_deg != 0]
    if not turns:
        raise ValueError("actions: need a turning action for the random turn")
    return turns


class OracleController:
    """Knows the true outcome: tries the actions in priority order in the simulator from
    the current state and commits to the first one the physics lets through.

    The look-ahead is Bullet's saveState/restoreState. A successful try is not undone:
    its outcome *is* the executed action, so every afforded decision is confirmed by
    construction (no second run that could drift from the first). A failed try is undone;
    if none succeeds, a random turn from ``rng`` is run from the restored state. Its
    ``values`` are each try's progress over the success threshold, minus 1. (An observer
    of ``wander`` sees the state after a successful try in ``before_action``.)
    """

    def __init__(
        self,
        actions: Sequence[Action],
        success_fraction: float,
        record_every: int = 0,
        priorities: Sequence[str] | None = None,
        rng: np.random.Generator | int | None = None,
        in_place: InPlaceTurns | None = None,
    ):
        self.actions = {a.name: a for a in actions}
        self.priorities = list(priorities) if priorities else default_priorities(actions)
        self.success_fraction = success_fraction
        self.record_every = record_every
        self.turns = _turns(actions)
        self.rng = np.random.default_rng(rng)
        self.in_place = in_place
        """The random turn's kind, as the learned controller's (``Controller``)."""
        self._pending = None

    def decide(self, world) -> Decision:
        requested, values, afforded = [], [], []
        executed = None
        start = time.perf_counter()
        state, clock = world.save_state(), world.time_s
        try:
            for name in self.priorities:
                action = self.actions[name]
                outcome = world.run_action(action, self.success_fraction, self.record_every)
                requested.append(name)
                values.append(outcome.progress_m / (self.success_fraction * action.expected_m) - 1)
                afforded.append(outcome.success)
                if outcome.success:
                    executed, self._pending = name, outcome
                    break
                world.restore_state(state, clock)
        finally:
            world.remove_state(state)
        elapsed = time.perf_counter() - start
        executed, random_turn, turn = or_random_turn(executed, self.turns, self.rng, self.in_place)
        return Decision(
            turn=turn,
            requested=requested,
            values=values,
            afforded=afforded,
            executed=executed,
            random_turn=random_turn,
            rays=0,
            grids=0,
            time_s=elapsed,
        )

    def step(self, world, action: Action, success_fraction: float, record_every: int = 0):
        pending, self._pending = self._pending, None
        if pending is not None:
            return pending
        return world.run_action(action, success_fraction, record_every)


def robot_frame_points(
    range_image: np.ndarray, scanner_params: ScannerParams, robot: RobotParams
) -> np.ndarray:
    """(N, 3) hit points of a range image in the robot's floor frame (x forward, y left,
    z up from the floor), from the scanner's mounting on the robot."""
    points = scanner.scan_points(range_image, scanner_params)
    points[:, 0] += robot.scanner_forward_m
    points[:, 2] += robot.scanner_height_m
    return points


def corridor_mask(
    points_xy: np.ndarray, action: Action, robot: RobotParams, margin_m: float
) -> np.ndarray:
    """True for the (N, 2) floor points, robot frame, that the robot's footprint grown by
    ``margin_m`` sweeps while it drives the action's free-space arc."""
    half_l, half_w = robot.length_m / 2 + margin_m, robot.width_m / 2 + margin_m
    inside = np.zeros(len(points_xy), dtype=bool)
    # Only points within the arc's reach can be swept: test those alone.
    reach = action.speed_mps * action.duration_s + math.hypot(half_l, half_w)
    near = np.flatnonzero(np.hypot(points_xy[:, 0], points_xy[:, 1]) <= reach)
    points_xy = points_xy[near]
    swept = np.zeros(len(near), dtype=bool)
    for t in np.linspace(0.0, action.duration_s, _CORRIDOR_POSES):
        x, y, yaw = action.reference(float(t))
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = points_xy[:, 0] - x, points_xy[:, 1] - y
        swept |= (np.abs(c * dx + s * dy) <= half_l) & (np.abs(-s * dx + c * dy) <= half_w)
    inside[near] = swept
    return inside


class ObstacleAvoidanceController:
    """Classic obstacle avoidance: every object is an obstacle.

    One full scan per decision; an action is afforded iff no scan point higher than
    ``floor_m`` above the floor (and lower than the robot plus the margin) lies in its
    swept corridor: the robot's footprint grown by ``margin_m``, swept along the
    action's free-space arc. Its decision value is minus the number of such points.
    The scanner cannot see beside and behind its own body, so a turn can still clip an
    object there (the rear swings out); the corridor is otherwise exactly the path.
    """

    def __init__(
        self,
        actions: Sequence[Action],
        scanner_params: ScannerParams,
        robot: RobotParams,
        margin_m: float,
        floor_m: float,
        priorities: Sequence[str] | None = None,
        rng: np.random.Generator | int | None = None,
        in_place: InPlaceTurns | None = None,
    ):
        self.actions = {a.name: a for a in actions}
        self.priorities = list(priorities) if priorities else default_priorities(actions)
        self.scanner_params, self.robot = scanner_params, robot
        self.margin_m, self.floor_m = margin_m, floor_m
        self.turns = _turns(actions)
        self.rng = np.random.default_rng(rng)
        self.in_place = in_place
        self.full_rays = scanner_params.rows * scanner_params.cols * scanner_params.supersample**2

    def obstacle_points(self, world) -> np.ndarray:
        """(N, 2) robot-frame floor positions of the scan points that are obstacles."""
        image = scanner.scan(world, self.scanner_params)
        points = robot_frame_points(image, self.scanner_params, self.robot)
        top = self.robot.height_m + self.margin_m
        keep = (points[:, 2] > self.floor_m) & (points[:, 2] < top)
        return points[keep, :2]

    def decide(self, world) -> Decision:
        start = time.perf_counter()
        obstacles = self.obstacle_points(world)
        requested, values, afforded = [], [], []
        executed = None
        for name in self.priorities:
            blocked = int(
                corridor_mask(obstacles, self.actions[name], self.robot, self.margin_m).sum()
            )
            requested.append(name)
            values.append(float(-blocked))
            afforded.append(blocked == 0)
            if blocked == 0:
                executed = name
                break
        elapsed = time.perf_counter() - start
        executed, random_turn, turn = or_random_turn(executed, self.turns, self.rng, self.in_place)
        return Decision(
            turn=turn,
            requested=requested,
            values=values,
            afforded=afforded,
            executed=executed,
            random_turn=random_turn,
            rays=self.full_rays,
            grids=0,
            time_s=elapsed,
        )

    def step(self, world, action: Action, success_fraction: float, record_every: int = 0):
        return world.run_action(action, success_fraction, record_every)


class RandomController:
    """Uniform random actions, all seven, blind to the scene: the floor of the comparison.
    Its decisions are never random *turns* (nothing was refused); ``confirmed`` is then
    the share of its actions the physics let through."""

    def __init__(self, actions: Sequence[Action], rng: np.random.Generator | int | None = None):
        self.names = [a.name for a in actions]
        self.rng = np.random.default_rng(rng)

    def decide(self, world) -> Decision:
        name = self.names[int(self.rng.integers(len(self.names)))]
        return Decision(
            requested=[name],
            values=[math.nan],
            afforded=[True],
            executed=name,
            random_turn=False,
            rays=0,
            grids=0,
            time_s=0.0,
        )

    def step(self, world, action: Action, success_fraction: float, record_every: int = 0):
        return world.run_action(action, success_fraction, record_every)
