"""The room experiment of Sec. V-B: every controller wanders the same rooms from the same
start with the same random-turn seeds, and the perceptual economy is timed there.

``run_rooms`` gives one ``Run`` per (room, controller); ``controller_metrics`` reduces
them to mean and standard deviation over rooms; ``economy`` times the relevant-only
perception against the full one in the rooms' start states.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Iterable, Mapping, Sequence
from contextlib import closing
from dataclasses import dataclass

import numpy as np
import pandas as pd

from traversa import blas, engine
from traversa.config import Params
from traversa.control.baselines import (
    ObstacleAvoidanceController,
    OracleController,
    RandomController,
)
from traversa.control.controller import (
    Controller,
    InPlaceTurns,
    WanderLog,
    economy_table,
    wander,
)
from traversa.experiments import deviations, economy_counts
from traversa.perception import scanner
from traversa.perception.features import compute_features
from traversa.world.robot import make_actions
from traversa.world.room import Room, objects_at, room_seeds, sample_room
from traversa.world.sim import World

CONTROLLERS = ("affordance", "oracle", "obstacle_avoidance", "random")
#: The learned controllers: Fig. 3's loop with a model set, by name, each the set of the
#: deployed robot's deviations it keeps (``traversa.experiments.deviations``): the veto
#: (``Controller.veto_stopped``: no action stopped since the robot last completed one is
#: asked again until one succeeds), acting on decision values above
#: ``wandering.decision_margin`` rather than on their sign, random turns on the spot
#: (``wandering.turn_in_place_deg``) rather than turning actions of the seven, and models
#: learned from the episodes and the robot's walks through training rooms
#: (``traversa.experiments.experience``) rather than notebook 02's, from the episodes
#: alone. ``affordance`` is the robot as deployed; ``affordance_sign``,
#: ``affordance_memoryless``, ``affordance_scenes_only`` and ``affordance_action_turns``
#: take one deviation away each (docs/deviations.md), ``affordance_as_paper`` all four:
#: the paper's training and controller, as read here; ``affordance_as_paper_plus_*`` add
#: one to it.
LEARNED = deviations.LEARNED
#: Per-run quantities reported as mean and std over rooms.
METRICS = (
    "distance_m",
    "actions",
    "stops",
    "pushes",
    "random_turns",
    "confirmed",
    "wall_stops",
    "failures",
    "repeat_stops",
    "longest_stop_streak",
)


@dataclass
class Run:
    """One controller's wander through one room."""

    room_index: int
    controller: str
    room: Room
    log: WanderLog
    final_states: np.ndarray
    """(objects, 7): where the objects ended, xyz + xyzw."""


def models_for(name: str, models):
    """The model set a learned controller runs: ``models`` itself, or its entry in a
    mapping ``{"experienced": ..., "scenes_only": ...}`` (see ``LEARNED``)."""
    if not isinstance(models, Mapping):
        return models
    return models[LEARNED[name].model_set]


def make_controller(name: str, params: Params, models, seed):
    """The named controller, its random turns drawn from ``seed``; ``models``: see
    ``models_for``."""
    actions = make_actions(params.actions)
    rng = np.random.default_rng(seed)
    w = params.wandering
    in_place = InPlaceTurns(*w.turn_in_place_deg, params.actions.duration_s)
    if name in LEARNED:
        kept = LEARNED[name]
        return Controller(
            models_for(name, models),
            actions,
            params.scanner,
            params.features,
            rng=rng,
            veto_stopped=kept.veto,
            decision_margin=w.decision_margin if kept.margin else 0.0,
            in_place=in_place if kept.turns else None,
        )
    if name == "oracle":
        return OracleController(
            actions, params.actions.success_fraction, w.record_every, rng=rng, in_place=in_place
        )
    if name == "obstacle_avoidance":
        return ObstacleAvoidanceController(
            actions,
            params.scanner,
            params.robot,
            w.obstacle_margin_m,
            w.obstacle_floor_m,
            rng=rng,
            in_place=in_place,
        )
    if name == "random":
        return RandomController(actions, rng=rng)
    known = list(dict.fromkeys([*CONTROLLERS, *LEARNED]))
    raise ValueError(f"controller: unknown {name!r}; known: {known}")


def rooms(params: Params) -> list[tuple[Room, np.random.SeedSequence]]:
    """The ``n_rooms`` rooms and each one's run seed, from ``wandering.seed``."""
    return [
        (sample_room(layout, params.room, params.robot), run_seed)
        for layout, run_seed in room_seeds(params.wandering.seed, params.wandering.n_rooms)
    ]


def run_room(
    params: Params,
    models,
    room: Room,
    run_seed,
    name: str,
    world: World | None = None,
    observer=None,
) -> tuple[WanderLog, np.ndarray]:
    """One controller from the room's start for ``n_actions``; (log, final object states)."""
    own = world is None
    world = world or World(params.world, params.robot)
    try:
        world.reset(room.objects, room.walls)
        controller = make_controller(name, params, models, run_seed)
        if isinstance(controller, Controller):
            _warm_up(controller, params)
        log = wander(
            world,
            controller,
            make_actions(params.actions),
            params.wandering.n_actions,
            params.actions.success_fraction,
            params.wandering.record_every,
            observer,
        )
        return log, world.object_states()
    finally:
        if own:
            world.close()


def _warm_up(controller: Controller, params: Params) -> None:
    """Load the compiled plane fit before the first timed decision: a fresh process pays
    about 0.3 s for it on its first features, once, as a robot would at start-up. The
    features of an image of hits are computed and thrown away; nothing else is touched."""
    hits = np.ones((params.scanner.rows, params.scanner.cols), dtype=np.float32)
    for perception in controller.perceptions.values():
        perception.features(hits)


#: The controllers whose runs' wall-clock decision times are reported (``decision_times``,
#: ``economy_report``): ``run_rooms`` makes them in the calling process, alone.
TIMED = ("affordance", "affordance_as_paper")


@dataclass
class _Wanderer:
    """A worker's state for ``run_rooms``: the parameters, the models and one world."""

    params: Params
    models: object
    world: World

    def close(self) -> None:
        self.world.close()


def _make_wanderer(params: Params, models) -> _Wanderer:
    return _Wanderer(params, models, World(params.world, params.robot))


def _wander_task(state: _Wanderer, task) -> tuple[WanderLog, np.ndarray]:
    room, run_seed, name = task
    return run_room(state.params, state.models, room, run_seed, name, state.world)


def run_rooms(
    params: Params,
    models,
    controllers: Sequence[str] | None = None,
    progress=None,
    client=None,
) -> list[Run]:
    """Every controller in every room, room-major in ``controllers``' order; by default
    the four and, if ``variants_run``, the other learned controllers whose model set
    ``models`` holds (all of them for a mapping, those of the experienced models for a
    plain model set).

    The runs of the controllers not in ``TIMED`` go to the engine (``wandering.workers``
    processes, ``engine.scheduler``, or ``client``); once they are all done the ``TIMED``
    runs are made here, one after the other, with none of this call's other runs going:
    their decisions' wall times are reported, and a run beside others on shared cores
    would time the load instead. Each run rebuilds its world (``World.reset``) and draws
    from its own seed, so the runs are the same bits whatever the number of workers. With
    one worker, no scheduler and no client, every run is made here, in order.
    ``progress(room_index, name)`` is called before each run made here, and for an engine
    run when its result arrives (in task order).
    """
    if controllers is None:
        variants = [
            name
            for name, kept in LEARNED.items()
            if name != "affordance"
            and (
                kept.model_set in models
                if isinstance(models, Mapping)
                else kept.model_set == "experienced"
            )
        ]
        controllers = [*CONTROLLERS, *(variants if params.wandering.variants_run else [])]
    room_list = rooms(params)
    keys = [(i, name) for i in range(len(room_list)) for name in controllers]
    serial = client is None and params.wandering.workers == 1 and params.engine.scheduler is None
    away = [] if serial else [k for k, (_, name) in enumerate(keys) if name not in TIMED]
    done: dict[int, tuple[WanderLog, np.ndarray]] = {}
    tasks = [(*room_list[keys[k][0]], keys[k][1]) for k in away]
    with closing(
        engine.run(
            _make_wanderer,
            (params, models),
            _wander_task,
            tasks,
            workers=params.wandering.workers,
            scheduler=params.engine.scheduler,
            progress=False,
            client=client,
        )
    ) as results:
        for k, result in zip(away, results, strict=True):
            if progress is not None:
                progress(*keys[k])
            done[k] = result
    with blas.one_thread(), World(params.world, params.robot) as world:
        for k, (i, name) in enumerate(keys):
            if k in done:
                continue
            if progress is not None:
                progress(i, name)
            room, run_seed = room_list[i]
            done[k] = run_room(params, models, room, run_seed, name, world)
    return [Run(i, name, room_list[i][0], *done[k]) for k, (i, name) in enumerate(keys)]


def run_table(runs: Iterable[Run]) -> pd.DataFrame:
    """One row per run: the room, the controller and its log's summary."""
    return pd.DataFrame(
        [{"room": r.room_index, "controller": r.controller, **r.log.summary} for r in runs]
    )


def _mean_std(values: pd.Series) -> dict:
    values = values.dropna().astype(float)
    if not len(values):
        return {"mean": None, "std": None}
    std = float(values.std(ddof=1)) if len(values) > 1 else 0.0
    return {"mean": round(float(values.mean()), 4), "std": round(std, 4)}


def controller_metrics(table: pd.DataFrame) -> dict:
    """Per controller, each of METRICS as {"mean", "std"} over rooms (sample std)."""
    return {
        name: {m: _mean_std(group[m]) for m in METRICS}
        for name, group in table.groupby("controller", sort=False)
    }


def decision_times(runs: Iterable[Run], controller: str = "affordance") -> dict:
    """Wall time of the controller's decisions in its room runs (perception and prediction
    of every request of a decision), in ms over all its decisions in all rooms, against
    the 30 ms target (``share_over_30``); the one decision time ``economy.json`` reports."""
    times = np.concatenate(
        [r.log.steps["decide_s"].to_numpy() for r in runs if r.controller == controller]
    )
    requests = np.concatenate(
        [r.log.steps["requested"].map(len).to_numpy() for r in runs if r.controller == controller]
    )
    cpu = np.concatenate(
        [r.log.steps["decide_cpu_s"].to_numpy() for r in runs if r.controller == controller]
    )
    ms = times * 1e3
    return {
        "decisions": int(len(ms)),
        "median_cpu_ms": round(float(np.median(cpu * 1e3)), 3),
        "median_ms": round(float(np.median(ms)), 3),
        "mean_ms": round(float(ms.mean()), 3),
        "p95_ms": round(float(np.percentile(ms, 95)), 3),
        "p99_ms": round(float(np.percentile(ms, 99)), 3),
        "max_ms": round(float(ms.max()), 3),
        "share_over_30": round(float((ms > 30.0).mean()), 4),
        "mean_requests": round(float(requests.mean()), 3),
    }


def economy(
    params: Params, models, room_list: Sequence[Room], repeats: int, name: str = "affordance"
) -> pd.DataFrame:
    """``economy_table`` in each room's start state: per room and action, the fastest
    times of the relevant-only scan, features and prediction against the full ones, for
    the models of the learned controller ``name``."""
    tables = []
    with blas.one_thread(), World(params.world, params.robot) as world:
        for i, room in enumerate(room_list):
            world.reset(room.objects, room.walls)
            controller = make_controller(name, params, models, 0)
            table = economy_table(world, controller, repeats)
            table.insert(0, "room", i)
            tables.append(table)
    return pd.concat(tables, ignore_index=True)


def economy_summary(table: pd.DataFrame) -> dict:
    """The timed savings per request (mean over actions of each action's fastest times,
    ``economy_table``), with the ray and grid counts behind them (their savings:
    ``economy_counts``; per decision: ``decision_economy``)."""
    per_action = table.groupby("action", sort=False).median(numeric_only=True)
    full_scan, full_features = (
        per_action["full_scan_ms"].mean(),
        per_action["full_features_ms"].mean(),
    )
    first = table.iloc[0]
    return {
        "scan_time_saving": round(float(1.0 - per_action["scan_ms"].mean() / full_scan), 4),
        "feature_time_saving": round(
            float(1.0 - per_action["features_ms"].mean() / full_features), 4
        ),
        "paper": {"scan_time_saving": 0.766, "feature_time_saving": 0.81},
        "rays": {
            "full": int(first["full_rays"]),
            "per_action": {a: int(v) for a, v in per_action["rays"].items()},
            "mean": round(float(per_action["rays"].mean()), 1),
        },
        "grids": {
            "full": int(first["full_grids"]),
            "per_action": {a: int(v) for a, v in per_action["grids"].items()},
            "mean": round(float(per_action["grids"].mean()), 2),
        },
        "times_ms": {
            "full_scan": round(float(full_scan), 3),
            "full_features": round(float(full_features), 3),
            "per_action": {
                a: {
                    k: round(float(row[f"{k}_ms"]), 3)
                    for k in ("scan", "features", "predict", "relevant_total")
                }
                for a, row in per_action.iterrows()
            },
        },
        "timing": "fastest of the repeats per room and action, then the median over rooms",
    }


class FullPerceptionTimer:
    """A ``wander`` observer that, at every decision, times the full perception (every
    pixel cast, all features) of the state the decision was made in, right after it:
    each decision's relevant-only cost beside the full one, side by side."""

    def __init__(self, params: Params):
        self.scanner_params, self.feature_params = params.scanner, params.features
        self._rng = np.random.default_rng(0)  # range noise for the full scans, if any
        self.rows: list[dict] = []

    def before_action(self, world, step: int, decision) -> None:
        start = time.perf_counter()
        image = scanner.scan(world, self.scanner_params, rng=self._rng)
        scanned = time.perf_counter()
        compute_features(image, self.scanner_params, self.feature_params)
        done = time.perf_counter()
        self.rows.append(
            {
                "step": step,
                "requests": len(decision.requested),
                "rays": decision.rays,
                "grids": decision.grids,
                "decision_ms": decision.time_s * 1e3,
                "scan_ms": decision.scan_s * 1e3,
                "features_ms": decision.features_s * 1e3,
                "full_scan_ms": (scanned - start) * 1e3,
                "full_features_ms": (done - scanned) * 1e3,
            }
        )

    def after_action(self, world, step: int, decision, outcome) -> None:
        pass


def decision_economy(
    params: Params, models, room_list: Sequence[tuple[Room, object]], name: str = "affordance"
) -> tuple[pd.DataFrame, list[WanderLog]]:
    """The learned controller ``name`` run again in each (room, run seed), every decision
    timed beside the full perception of its state (``FullPerceptionTimer``): one row per
    decision, and the runs' logs (the same as without the timer: it only casts rays)."""
    tables, logs = [], []
    with blas.one_thread(), World(params.world, params.robot) as world:
        for i, (room, run_seed) in enumerate(room_list):
            timer = FullPerceptionTimer(params)
            log, _ = run_room(params, models, room, run_seed, name, world, observer=timer)
            tables.append(pd.DataFrame(timer.rows).assign(room=i))
            logs.append(log)
    return pd.concat(tables, ignore_index=True), logs


def decision_economy_summary(table: pd.DataFrame) -> dict:
    """Per decision, timed: a decision's scan and feature time (a pixel cast and a grid
    computed once, whatever its requests) against the full perception's, in the same
    states, and the rays and grids it used (their savings: ``economy_counts``; the
    decisions' own times: ``decision_times``, from the runs)."""
    full_scan, full_features = table["full_scan_ms"].sum(), table["full_features_ms"].sum()
    ms = table["decision_ms"].to_numpy()
    return {
        "decisions": int(len(table)),
        "requests_per_decision": round(float(table["requests"].mean()), 4),
        "scan_time_saving": round(float(1.0 - table["scan_ms"].sum() / full_scan), 4),
        "feature_time_saving": round(float(1.0 - table["features_ms"].sum() / full_features), 4),
        "total_time_saving": round(float(1.0 - ms.sum() / (full_scan + full_features)), 4),
        "mean_rays": round(float(table["rays"].mean()), 1),
        "mean_grids": round(float(table["grids"].mean()), 2),
        "full_perception_ms": {
            "median": round(float(np.median(table["full_scan_ms"] + table["full_features_ms"])), 3)
        },
        "timing": "each decision's own wall time in the replay, and the full perception's of "
        "its state just after it; savings from the sums over all decisions",
    }


def stuck_episodes(log: WanderLog, min_streak: int = 2) -> list[dict]:
    """Runs of at least ``min_streak`` stops in a row: where the robot stood, which
    actions it kept choosing, and how often the first choice was forward."""
    steps = log.steps
    out, start = [], None
    stopped = list(steps["stopped"]) + [False]
    for i, value in enumerate(stopped):
        if value and start is None:
            start = i
        elif not value and start is not None:
            if i - start >= min_streak:
                seg = steps.iloc[start:i]
                out.append(
                    {
                        "first_step": int(start),
                        "length": int(i - start),
                        "x": round(float(seg["x0"].iloc[0]), 3),
                        "y": round(float(seg["y0"].iloc[0]), 3),
                        "executed": sorted(set(seg["executed"])),
                        "forward_afforded": int((seg["executed"] == "forward").sum()),
                        "objects": sorted({o for t in seg["touched"] for o in t}),
                    }
                )
            start = None
    return out


def stuck_summary(runs: Iterable[Run], controller: str = "affordance") -> dict:
    """How often the controller got stuck (two or more stops in a row), for how long, and
    against which shapes (of the objects touched during the streaks)."""
    chosen = [r for r in runs if r.controller == controller]
    episodes, shapes = [], {}
    for r in chosen:
        for e in stuck_episodes(r.log):
            episodes.append(e)
            for i in e["objects"]:
                shape = r.room.objects[i].shape
                shapes[shape] = shapes.get(shape, 0) + 1
    total_steps = sum(len(r.log.steps) for r in chosen)
    stuck_steps = sum(e["length"] for e in episodes)
    return {
        "controller": controller,
        "episodes": len(episodes),
        "stuck_steps": int(stuck_steps),
        "share_of_actions": round(stuck_steps / total_steps, 4) if total_steps else math.nan,
        "longest": max((e["length"] for e in episodes), default=0),
        "forward_afforded_while_stuck": int(sum(e["forward_afforded"] for e in episodes)),
        "runs_with_an_episode": int(sum(bool(stuck_episodes(r.log)) for r in chosen)),
        "objects_touched_by_shape": dict(sorted(shapes.items())),
    }


def final_objects(run: Run):
    """The run's objects where they ended, for top-down drawing."""
    return objects_at(run.room.objects, run.final_states)


def wandering_metrics(params: Params, runs: Sequence[Run]) -> dict:
    """The content of ``wandering.json``: the room parameters, the four controllers'
    metrics (mean and sample std over rooms), the other learned runs apart as variants
    (``wandering.variants_run``), and how often each learned controller got stuck."""
    table = run_table(runs)
    metrics = controller_metrics(table)
    controllers = {n: metrics[n] for n in CONTROLLERS if n in metrics}
    variants = {n: m for n, m in metrics.items() if n not in CONTROLLERS}
    names = [n for n in LEARNED if n in metrics]
    return {
        "room": dataclasses.asdict(params.room),
        "wandering": {k: getattr(params.wandering, k) for k in ("n_rooms", "n_actions", "seed")},
        "controllers": controllers,
        "variants": variants,
        "stuck": {n: stuck_summary(runs, n) for n in names},
        "definitions": {
            "distance_m": "path length of the robot's centre",
            "stops": "actions stopped (progress < success fraction) touching an object",
            "wall_stops": "actions stopped touching only a wall",
            "failures": "all stopped actions",
            "pushes": "objects set in motion (moved > 5 cm in an action, not in the one before)",
            "random_turns": "decisions with no afforded action: a turn on the spot by an angle "
            "drawn from wandering.turn_in_place_deg, to either side (for "
            "affordance_action_turns and affordance_as_paper: a turning action of the seven)",
            "confirmed": "share of afforded decisions (not random turns) the physics let through",
            "repeat_stops": "stops right after a stop",
            "std": "sample standard deviation over rooms (ddof=1)",
            "affordance": "Fig. 3's controller with the veto (no action stopped since the "
            "last success is asked again until one succeeds), acting on decision values "
            "above wandering.decision_margin, and the models learned from the episodes and "
            "the robot's walks through training rooms (docs/deviations.md)",
            "affordance_sign": "the same, acting on the decision's sign, as the paper",
            "affordance_memoryless": "the same models and margin, without the veto",
            "affordance_action_turns": "the same, its random turns a turning action of the "
            "seven instead of a turn on the spot",
            "affordance_scenes_only": "with the veto and the margin; models learned from the "
            "episodes alone (notebook 02)",
            "affordance_as_paper": "Fig. 3's controller without the veto, on the sign, random "
            "turns among the seven actions, models learned from the episodes alone: the "
            "paper's training and controller",
            **{
                deviations.added(n).name: f"affordance_as_paper with one deviation: {text}"
                for n, text in ADDED_DEFINITIONS.items()
            },
            "deviations": "per deviation, the mean stops and distance of the paper's robot "
            "with it alone (added_to_paper, deltas against affordance_as_paper) and of the "
            "deployed robot without it (removed_from_deployed, deltas against affordance)",
        },
        **({"deviations": dev} if (dev := deviations.deviations_summary(metrics)) else {}),
    }


#: What each deviation added alone to the paper's robot changes (``wandering_metrics``).
ADDED_DEFINITIONS = {
    "experience": "the models learned from the episodes and the robot's walks",
    "margin": "acting on decision values above wandering.decision_margin",
    "veto": "the veto (no action stopped since the last success is asked again)",
    "turns": "its random turns a turn on the spot",
}


def checked_decision_economy(params: Params, models, room_list, name: str, runs):
    """Controller ``name``'s runs again, each decision timed beside the full perception of
    its state (``decision_economy``), checked to be the runs of ``runs``; returns the table
    and its summary."""
    table, logs = decision_economy(params, models, room_list, name)
    ran = [r.log for r in runs if r.controller == name]
    assert all(
        a.steps["executed"].equals(b.steps["executed"]) for a, b in zip(logs, ran, strict=True)
    ), f"the replayed {name} runs are not the runs"
    return table, decision_economy_summary(table)


def counted(params: Params, models, runs: Iterable[Run], name: str) -> dict:
    """``economy_counts.deterministic_economy`` of controller ``name`` over its ``runs``."""
    steps = [r.log.steps for r in runs if r.controller == name]
    return economy_counts.deterministic_economy(make_controller(name, params, models, 0), steps)


def economy_report(params: Params, models, room_list, runs, load_average: float) -> tuple:
    """The content of ``economy.json`` (notebook 04) and the tables behind it: per request
    and per decision, timed and (``deterministic``) counted, and the decisions' times in
    the runs (``decision_time``), for the affordance controller and, under ``as_paper``,
    for the paper's models and controller. Returns (economy, request table, as-paper request
    table, decision table, as-paper decision table)."""
    starts = [room for room, _ in room_list]
    repeats = params.wandering.economy_repeats
    table = economy(params, models, starts, repeats)
    summary = economy_summary(table)
    decisions, summary["per_decision"] = checked_decision_economy(
        params, models, room_list, "affordance", runs
    )
    summary["deterministic"] = counted(params, models, runs, "affordance")
    summary["decision_time"] = {
        **decision_times(runs),
        "target_ms": 30.0,
        "load_average_1min": round(load_average, 2),
    }
    paper_table = economy(params, models, starts, repeats, "affordance_as_paper")
    summary["as_paper"] = economy_summary(paper_table)
    paper_decisions, summary["as_paper"]["per_decision"] = checked_decision_economy(
        params, models, room_list, "affordance_as_paper", runs
    )
    summary["as_paper"]["deterministic"] = counted(params, models, runs, "affordance_as_paper")
    summary["as_paper"]["decision_time"] = decision_times(runs, "affordance_as_paper")
    return summary, table, paper_table, decisions, paper_decisions
