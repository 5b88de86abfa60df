"""The controller of the paper's Fig. 3: a motivation module with fixed action priorities,
perception of only each requested action's relevant features, and its learned model.
An action whose relevant grids are too little known, or whose unknown features could
tip its decision, is not afforded (``traversa.learning.known``).

``wander`` drives a world with it, step after step, and logs what the physics made of it.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from traversa.config import FeatureParams, ScannerParams
from traversa.control.priorities import default_priorities
from traversa.learning import known
from traversa.perception import scanner
from traversa.perception.features import (
    GridSubset,
    compute_features,
    feature_indices_of_grids,
    feature_layout,
    grids_of_features,
    pixels_for_grids,
)
from traversa.world.robot import Action, turn_in_place

__all__ = [
    "PUSH_SHIFT_M",
    "Controller",
    "Decision",
    "DecisionSweep",
    "InPlaceTurns",
    "RelevantPerception",
    "WanderLog",
    "default_priorities",
    "economy_table",
    "perceive_full",
    "wander",
]

#: An object whose centre moved farther than this during one action moved; it was
#: pushed (set in motion) if it had not moved so far during the action before.
PUSH_SHIFT_M = 0.05


def perceive_full(
    world, scanner_params: ScannerParams, feature_params: FeatureParams, rng=None
) -> np.ndarray:
    """The full perception: every pixel cast, all features computed (the reference)."""
    image = scanner.scan(world, scanner_params, rng=rng)
    return compute_features(image, scanner_params, feature_params)


class RelevantPerception:
    """Casts only the pixels one model's features are computed from, and computes only
    the grids they live in: the perceptual economy of learning relevant features.

    Built once per model (its feature set is fixed after learning). ``perceive`` equals
    the full perception indexed by ``feature_indices``, bit for bit: a subset scan gives
    the full scan's values, and a grid reads only its pixels and their one-pixel ring.
    """

    def __init__(
        self, feature_indices, scanner_params: ScannerParams, feature_params: FeatureParams
    ):
        self.scanner_params = scanner_params
        self.feature_params = feature_params
        self.feature_indices = np.asarray(feature_indices, dtype=np.int64).ravel()
        layout = feature_layout(scanner_params, feature_params)
        self.grids = np.unique(
            grids_of_features(self.feature_indices, scanner_params, feature_params)
        )
        if self.grids.size:
            self.pixels = pixels_for_grids(self.grids, scanner_params, feature_params)
            computed = feature_indices_of_grids(self.grids, scanner_params, feature_params)
            # The grids' features come sorted (grids sorted, features in grid order), so
            # each wanted feature's place among them is a binary search.
            self._positions = np.searchsorted(computed, self.feature_indices)
            assert np.array_equal(computed[self._positions], self.feature_indices)
            self.plan = (GridSubset(self.grids, scanner_params, feature_params), computed)
            """The grids' ``GridSubset`` and their feature indices, planned once; a
            ``DecisionSweep`` that computes exactly these grids reuses it."""
        else:
            self.pixels = np.zeros(0, dtype=np.intp)
            self._positions = np.zeros(0, dtype=np.intp)
        s2 = scanner_params.supersample**2
        self.n_features = int(self.feature_indices.size)
        self.n_pixels = int(self.pixels.size)
        self.n_rays = self.n_pixels * s2
        self.n_grids = int(self.grids.size)
        self.full_rays = scanner_params.rows * scanner_params.cols * s2
        self.full_grids = layout.n_grids
        # Only this model's pixels are ever written, so the rest stays at max range.
        self._image = np.full(
            (scanner_params.rows, scanner_params.cols), scanner_params.max_range_m, np.float32
        )

    @classmethod
    def for_model(cls, model, scanner_params: ScannerParams, feature_params: FeatureParams):
        return cls(model.feature_indices, scanner_params, feature_params)

    def scan(self, world, rng=None) -> np.ndarray:
        """A range image with only the needed pixels cast (the others never read)."""
        if self.n_pixels:
            self._image.reshape(-1)[self.pixels] = scanner.scan(  # a view, as in DecisionSweep
                world, self.scanner_params, pixels=self.pixels, rng=rng
            )
        return self._image

    def features(self, image) -> np.ndarray:
        """The model's features, in its order, from an image holding at least our pixels."""
        if not self.n_grids:
            return np.zeros(0, dtype=np.float32)
        return self.plan[0].compute(image)[self._positions]

    def perceive(self, world, rng=None) -> np.ndarray:
        """The values of ``feature_indices``, in that order; no ray for a featureless model.

        With range noise, each call draws a new scan from ``rng``, as a new sweep would.
        """
        if not self.n_grids:
            return np.zeros(0, dtype=np.float32)
        return self.features(self.scan(world, rng))

    def perceive_in(self, sweep: DecisionSweep, world, rng=None) -> tuple[np.ndarray, int, int]:
        """The same values, from the decision's ``sweep``: only the pixels no earlier
        request of the decision cast are cast now, and only the grids none computed are
        computed. Returns (values, rays cast now, grids computed now)."""
        if not self.n_grids:
            return np.zeros(0, dtype=np.float32), 0, 0
        new_pixels = sweep.cast(world, self.pixels, rng)
        new_grids = sweep.compute(self.grids)
        values = sweep.features[self.feature_indices]
        return values, new_pixels * self.scanner_params.supersample**2, new_grids

    def economy(self) -> dict:
        """Rays cast and grids computed per perception, against the full image's."""
        return {
            "features": self.n_features,
            "grids": self.n_grids,
            "rays": self.n_rays,
            "full_grids": self.full_grids,
            "full_rays": self.full_rays,
            "grid_share": self.n_grids / self.full_grids,
            "ray_share": self.n_rays / self.full_rays,
        }


class DecisionSweep:
    """The pixels cast and the grids computed so far in one decision. The world stands
    still while the robot decides, so what one request cast or computed serves every
    later request of the same decision (relevant sets of neighbouring headings overlap);
    with range noise, a decision reads one noisy sweep, as the real scanner's one sweep
    per stop would. A grid's features read only its window, so a grid computed for one
    request has the values it would have for any other (``compute_features``)."""

    def __init__(self, scanner_params: ScannerParams, feature_params: FeatureParams, plans=None):
        self.scanner_params = scanner_params
        self.feature_params = feature_params
        self._plans = {} if plans is None else plans
        """Per set of grids computed at once, its ``GridSubset`` and feature indices: a
        controller keeps them across its decisions, whose requests repeat the same sets."""
        rows, cols = scanner_params.rows, scanner_params.cols
        self.image = np.full((rows, cols), scanner_params.max_range_m, np.float32)
        self._flat = self.image.reshape(-1)
        self._cast = np.zeros(rows * cols, dtype=bool)
        layout = feature_layout(scanner_params, feature_params)
        self.features = np.zeros(layout.n_features, dtype=np.float32)
        """The full feature vector, valid at the grids computed so far."""
        self._computed = np.zeros(layout.n_grids, dtype=bool)
        self.scan_s = 0.0
        """Wall time spent casting, so far."""
        self.features_s = 0.0
        """Wall time spent computing features, so far."""

    def cast(self, world, pixels: np.ndarray, rng=None) -> int:
        """Cast those of ``pixels`` not cast yet; returns how many were."""
        start = time.perf_counter()
        new = pixels[~self._cast[pixels]]
        if new.size:
            # Through a flat view: ndarray.flat's fancy assignment is many times slower.
            self._flat[new] = scanner.scan(world, self.scanner_params, pixels=new, rng=rng)
            self._cast[new] = True
        self.scan_s += time.perf_counter() - start
        return int(new.size)

    def compute(self, grids: np.ndarray) -> int:
        """Compute the features of those of ``grids`` not computed yet (their pixels must
        have been cast); returns how many were."""
        start = time.perf_counter()
        new = grids[~self._computed[grids]]
        if new.size:
            key = new.tobytes()
            if key not in self._plans:
                sp, fp = self.scanner_params, self.feature_params
                self._plans[key] = (GridSubset(new, sp, fp), feature_indices_of_grids(new, sp, fp))
            subset, at = self._plans[key]
            self.features[at] = subset.compute(self.image)
            self._computed[new] = True
        self.features_s += time.perf_counter() - start
        return int(new.size)


def held_still(world):
    """``world.still()`` (shapes and poses read once for all of a decision's casts) for a
    world that offers it, else nothing: stand-ins of a world need only cast rays."""
    still = getattr(world, "still", None)
    return still() if still is not None else contextlib.nullcontext()


@dataclass
class Decision:
    """One pass of the motivation loop of Fig. 3."""

    requested: list[str]
    """Actions asked, in priority order, up to the first afforded one."""
    values: list[float]
    """Each requested action's decision value (> 0: afforded)."""
    afforded: list[bool]
    executed: str
    random_turn: bool
    """No requested action was afforded: ``executed`` is a random turn."""
    rays: int
    """Rays cast for this decision (each pixel once, whichever requests read it)."""
    grids: int
    """Grids whose features were computed (each grid once, whichever requests read it)."""
    time_s: float
    """Wall time of perception and prediction, all requests."""
    cpu_s: float = 0.0
    """CPU time of the same (this process only): what the decision costs on a machine
    shared with other jobs, where wall time also counts waiting for a core."""
    rays_per_request: list[int] = field(default_factory=list)
    """Rays each request cast: its pixels that no earlier request of the decision had."""
    grids_per_request: list[int] = field(default_factory=list)
    """Grids each request computed: its grids that no earlier request of the decision had."""
    scan_s: float = 0.0
    """The part of ``time_s`` spent casting."""
    features_s: float = 0.0
    """The part of ``time_s`` spent computing features."""
    turn: Action | None = None
    """The random turn when it is a turn in place (``executed`` is then its name, not one
    of the seven actions'); ``wander`` runs it instead of a named action."""


@dataclass(frozen=True)
class InPlaceTurns:
    """Random turns on the spot: an angle drawn uniformly from ``[low_deg, high_deg]``, to
    either side, turned in ``duration_s``. The seven actions all drive forward, so from a
    state pressed against a box none of them leaves; a differential drive turns in place
    (docs/wandering.md "Why a random turn is a turn in place")."""

    low_deg: float
    high_deg: float
    duration_s: float

    def draw(self, rng: np.random.Generator) -> Action:
        u = float(rng.uniform(-1.0, 1.0))
        angle = math.radians(self.low_deg + abs(u) * (self.high_deg - self.low_deg))
        return turn_in_place(math.copysign(angle, u), self.duration_s)


def or_random_turn(
    executed: str | None, turns: Sequence[str], rng, in_place: InPlaceTurns | None = None
) -> tuple[str, bool, Action | None]:
    """Fig. 3's fallback when no requested action was afforded (``executed`` None), shared
    by every controller: (name to execute, whether it is a random turn, the turn in place
    to run instead of a named action or None). Without ``in_place``, a random turn is one
    of the turning actions ``turns``."""
    if executed is not None:
        return executed, False, None
    if in_place is not None:
        turn = in_place.draw(rng)
        return turn.name, True, turn
    return turns[int(rng.integers(len(turns)))], True, None


class Controller:
    """Asks the actions in fixed priority order; executes the first one whose learned
    model says it is afforded, perceiving only that action's relevant features.

    ``models`` is a ``ModelSet`` or anything with ``names`` and ``[name]`` giving objects
    with ``feature_indices`` and ``decision(features_subset)``. ``priorities`` are action
    names (default: ``default_priorities``); they may leave actions out. If none is
    afforded, the robot makes a random turn, as the paper's robot in Fig. 5 (d): a turn in
    place from ``in_place`` if given, else a turning action (heading != 0) of ``actions``,
    drawn from ``rng``.
    """

    def __init__(
        self,
        models,
        actions: Sequence[Action],
        scanner_params: ScannerParams,
        feature_params: FeatureParams,
        priorities: Sequence[str] | None = None,
        rng: np.random.Generator | int | None = None,
        scan_rng: np.random.Generator | None = None,
        veto_stopped: bool = False,
        decision_margin: float = 0.0,
        in_place: InPlaceTurns | None = None,
    ):
        self.models = models
        self.in_place = in_place
        self.decision_margin = float(decision_margin)
        """An action is afforded when its model's decision value exceeds this; the paper's
        robot (0) acts on the sign."""
        self.veto_stopped = veto_stopped
        """An option, off by default: every action stopped since the robot last completed
        one is not asked (nor drawn as the random turn) until an action succeeds. A
        stopped robot has barely moved, so the physics' answer outranks the model's
        (models learned from the episodes alone afford forward in most contact states,
        benchmarks/diagnose_stuck.py)."""
        self.vetoed: set[str] = set()
        self.actions = {a.name: a for a in actions}
        self.priorities = (
            list(priorities) if priorities is not None else default_priorities(actions)
        )
        if not self.priorities:
            raise ValueError("priorities: need at least one action")
        if len(set(self.priorities)) != len(self.priorities):
            raise ValueError(f"priorities: repeated action names {self.priorities}")
        for name in self.priorities:
            if name not in self.actions:
                raise ValueError(
                    f"priorities: {name!r} is not an action; have {list(self.actions)}"
                )
            if name not in list(models.names):
                raise ValueError(f"priorities: no model for {name!r}; have {list(models.names)}")
        self.turns = [a.name for a in actions if a.heading_deg != 0]
        if not self.turns:
            raise ValueError("actions: need a turning action for the random turn")
        self.rng = np.random.default_rng(rng)
        self.scan_rng = scan_rng
        """Draws the range noise, if the scanner has any; kept apart from the turns' rng."""
        self.scanner_params = scanner_params
        self.feature_params = feature_params
        self.perceptions = {
            name: RelevantPerception.for_model(models[name], scanner_params, feature_params)
            for name in self.priorities
        }
        self._per_grid = feature_layout(scanner_params, feature_params).per_grid
        """Features per grid: which grid a model's feature belongs to, for its known share."""
        self._plans: dict = {
            p.grids.tobytes(): p.plan for p in self.perceptions.values() if p.n_grids
        }
        """The decisions' ``DecisionSweep`` plans, kept across decisions; a first request
        computes its model's grids, so each perception's own plan serves."""

    def full_decisions(self, x: np.ndarray) -> dict[str, float]:
        """Each model's cautious decision on the full feature vector ``x``, by action name
        (NaN where too little of its grids is known): for a caller that perceived in full,
        as curious exploration does, with the same rule as ``decide``."""
        values = known.cautious_decisions(self.models, x, self._per_grid)
        return dict(zip(self.models.names, values, strict=True))

    def decide(self, world) -> Decision:
        requested, values, afforded, rays, grids = [], [], [], [], []
        executed = None
        start, cpu_start = time.perf_counter(), time.process_time()
        sweep = DecisionSweep(self.scanner_params, self.feature_params, self._plans)
        with held_still(world):
            for name in self.priorities:
                if name in self.vetoed:
                    continue
                x, n_rays, n_grids = self.perceptions[name].perceive_in(sweep, world, self.scan_rng)
                value = known.cautious_decision(self.models[name], x, self._per_grid)
                requested.append(name)
                values.append(value)
                afforded.append(value > self.decision_margin)
                rays.append(n_rays)
                grids.append(n_grids)
                if value > self.decision_margin:
                    executed = name
                    break
        elapsed = time.perf_counter() - start
        cpu = time.process_time() - cpu_start
        turns = [t for t in self.turns if t not in self.vetoed] or self.turns
        executed, random_turn, turn = or_random_turn(executed, turns, self.rng, self.in_place)
        return Decision(
            turn=turn,
            cpu_s=cpu,
            requested=requested,
            values=values,
            afforded=afforded,
            executed=executed,
            random_turn=random_turn,
            rays=int(sum(rays)),
            grids=int(sum(grids)),
            time_s=elapsed,
            rays_per_request=rays,
            grids_per_request=grids,
            scan_s=sweep.scan_s,
            features_s=sweep.features_s,
        )

    def step(self, world, action: Action, success_fraction: float, record_every: int = 0):
        """Run the decided ``action`` from the current state and return its outcome (and
        remember a stop, for ``veto_stopped``). ``wander`` runs every controller's actions
        through its ``step``: a look-ahead controller hands back the outcome it already ran."""
        outcome = world.run_action(action, success_fraction, record_every)
        if outcome.success:
            self.vetoed.clear()
        elif self.veto_stopped:
            self.vetoed.add(action.name)
        return outcome

    def economy(self) -> pd.DataFrame:
        """Per action, in priority order: features, grids and rays against the full image's."""
        rows = [{"action": name, **p.economy()} for name, p in self.perceptions.items()]
        return pd.DataFrame(rows)


@dataclass
class WanderLog:
    """What happened while wandering: one row per step, and the robot's path."""

    steps: pd.DataFrame
    trajectory: np.ndarray
    """Rows (t, x, y, yaw) of the robot's centre: the start, then per step the recorded
    samples (with ``record_every``) and the end pose."""
    decisions: list[Decision] = field(default_factory=list, repr=False)

    @property
    def summary(self) -> dict:
        """Totals. ``stops``: actions stopped touching an object (``wall_stops``: touching
        only a wall; ``failures``: all stopped actions); ``pushes``: objects set in motion;
        ``confirmed``: share of afforded decisions (not random turns) whose executed action
        the physics let through (random turns are scored in ``random_turn_success``).
        ``repeat_stops`` counts stops right after a stop, ``longest_stop_streak`` the most
        stops in a row: a robot stuck against an object, predicting afforded the action that
        pushes it."""
        s = self.steps
        if not len(s):
            return {"actions": 0, "distance_m": 0.0}
        chosen, turns = s[~s["random_turn"]], s[s["random_turn"]]
        stopped = s["stopped"].to_numpy(dtype=bool)
        streak, longest = 0, 0
        for value in stopped:
            streak = streak + 1 if value else 0
            longest = max(longest, streak)
        return {
            "actions": len(s),
            "distance_m": float(s["distance_m"].sum()),
            "stops": int(stopped.sum()),
            "wall_stops": int(s["wall_stopped"].sum()),
            "failures": int(s["failed"].sum()),
            "pushes": int(s["n_pushed"].sum()),
            "touches": int(s["n_touched"].sum()),
            "random_turns": int(s["random_turn"].sum()),
            "confirmed": float(chosen["success"].mean()) if len(chosen) else math.nan,
            "random_turn_success": float(turns["success"].mean()) if len(turns) else math.nan,
            "repeat_stops": int((stopped[1:] & stopped[:-1]).sum()),
            "longest_stop_streak": longest,
            "mean_decide_ms": float(s["decide_s"].mean() * 1e3),
            "mean_rays": float(s["rays"].mean()),
        }


def _path_length(points: np.ndarray) -> float:
    return float(np.hypot(*np.diff(points[:, :2], axis=0).T).sum()) if len(points) > 1 else 0.0


def wander(
    world,
    controller: Controller,
    actions: Sequence[Action],
    n_steps: int,
    success_fraction: float,
    record_every: int = 0,
    observer=None,
) -> WanderLog:
    """Decide, then run the executed action from the current state, ``n_steps`` times.

    ``observer`` (e.g. a recorder) gets ``before_action(world, step, decision)`` and
    ``after_action(world, step, decision, outcome)``; it must not change the world.

    The world is not reset: the robot moves on through the room. ``distance_m`` of a step
    is the path length of the robot's centre: along the recorded samples with
    ``record_every`` > 0, else the chord from the pose before to the pose after.
    """
    by_name = {a.name: a for a in actions}
    rows, decisions = [], []
    x, y, yaw = world.robot_pose()
    trajectory = [(world.time_s, x, y, yaw)]
    was_moving = np.zeros(len(world.object_ids), dtype=bool)
    for step in range(n_steps):
        before = world.robot_pose()
        t0 = world.time_s
        decision = controller.decide(world)
        if observer is not None:
            observer.before_action(world, step, decision)
        action = decision.turn or by_name[decision.executed]
        outcome = controller.step(world, action, success_fraction, record_every)
        if observer is not None:
            observer.after_action(world, step, decision, outcome)
        after = world.robot_pose()
        path = [(t0, *before)]
        path += [(t0 + t, px, py, pyaw) for t, px, py, pyaw in outcome.trajectory]
        if path[-1][1:] != after:
            path.append((world.time_s, *after))
        trajectory.extend(path[1:])
        moving = outcome.object_shift_m > PUSH_SHIFT_M
        # A pushed ball keeps rolling through the next actions: count it once, when set
        # in motion (by the robot, or by an object the robot set in motion).
        pushed = tuple(int(i) for i in np.flatnonzero(moving & ~was_moving))
        was_moving = moving
        failed = not outcome.success
        rows.append(
            {
                "step": step,
                "x0": before[0],
                "y0": before[1],
                "yaw0": before[2],
                "x1": after[0],
                "y1": after[1],
                "yaw1": after[2],
                "executed": decision.executed,
                "random_turn": decision.random_turn,
                "requested": tuple(decision.requested),
                "afforded": tuple(decision.afforded),
                "values": tuple(decision.values),
                "success": outcome.success,
                "confirmed": None if decision.random_turn else outcome.success,
                "failed": failed,
                "stopped": failed and bool(outcome.touched),
                "wall_stopped": failed and not outcome.touched and outcome.touched_wall,
                "progress_m": outcome.progress_m,
                "distance_m": _path_length(np.array(path)[:, 1:]),
                "touched": outcome.touched,
                "pushed": pushed,
                "moving": tuple(int(i) for i in np.flatnonzero(moving)),
                "n_touched": len(outcome.touched),
                "touched_wall": outcome.touched_wall,
                "n_pushed": len(pushed),
                "rays": decision.rays,
                "grids": decision.grids,
                "decide_s": decision.time_s,
                "decide_cpu_s": decision.cpu_s,
                "decide_scan_s": decision.scan_s,
                "decide_features_s": decision.features_s,
            }
        )
        decisions.append(decision)
    return WanderLog(
        steps=pd.DataFrame(rows),
        trajectory=np.array(trajectory, dtype=np.float64).reshape(-1, 4),
        decisions=decisions,
    )


def economy_table(world, controller: Controller, repeats: int = 10) -> pd.DataFrame:
    """Per action, the fastest of ``repeats`` times of its relevant-only perception and
    prediction against a full scan and all features, in ``world`` as it stands (nothing
    is moved).

    Every repeat times each of them once, in turn, so that the machine's changing speed
    hits the full and the relevant-only perception alike: the savings are ratios measured
    side by side. The fastest repeat is the one least slowed by other jobs on the machine
    (a timing only ever grows with load), so its ratios move least with the load."""
    sp = next(iter(controller.perceptions.values())).scanner_params
    fp = next(iter(controller.perceptions.values())).feature_params
    image_holder = {}

    def full_scan():
        image_holder["image"] = scanner.scan(world, sp, rng=controller.scan_rng)

    timed = {"full_scan": full_scan}
    timed["full_features"] = lambda: compute_features(image_holder["image"], sp, fp)
    for name, p in controller.perceptions.items():
        model = controller.models[name]
        x = p.perceive(world, controller.scan_rng)
        timed[(name, "scan")] = lambda p=p: p.scan(world, controller.scan_rng)
        timed[(name, "features")] = lambda p=p: p.features(p._image)
        timed[(name, "predict")] = lambda m=model, x=x: m.decision(x)
        timed[(name, "total")] = lambda p=p, m=model: m.decision(
            p.perceive(world, controller.scan_rng)
        )
    times = {key: [] for key in timed}
    for _ in range(repeats):
        for key, fn in timed.items():
            start = time.perf_counter()
            fn()
            times[key].append(time.perf_counter() - start)
    fastest_s = {key: float(np.min(t)) for key, t in times.items()}
    full_scan_s, full_features_s = fastest_s["full_scan"], fastest_s["full_features"]
    rows = []
    for name, p in controller.perceptions.items():
        scan_s, features_s = fastest_s[(name, "scan")], fastest_s[(name, "features")]
        total_s = fastest_s[(name, "total")]
        rows.append(
            {
                **{"action": name},
                **p.economy(),
                "scan_ms": scan_s * 1e3,
                "features_ms": features_s * 1e3,
                "predict_ms": fastest_s[(name, "predict")] * 1e3,
                "relevant_total_ms": total_s * 1e3,
                "full_scan_ms": full_scan_s * 1e3,
                "full_features_ms": full_features_s * 1e3,
                "scan_saving": 1.0 - scan_s / full_scan_s,
                "features_saving": 1.0 - features_s / full_features_s,
                "total_saving": 1.0 - total_s / (full_scan_s + full_features_s),
            }
        )
    return pd.DataFrame(rows)
