"""Learning while wandering: the robot gets better from its own runs (notebook 08).

Three learners start from the episodes' models (round 0) and wander the training rooms of
``experience`` (never the evaluation rooms of ``wandering.rooms``):

- ``privileged``: the affordance controller wanders; from every state met every action is
  tried (``experience.observe_state``: Bullet's saveState/restoreState); the models are
  relearned by the deployed models' protocol on the episodes and every state labelled so
  far, and the next round wanders with them;
- ``one_outcome``: the robot labels only the action it executes (its decision, or, with
  ``epsilon``, a random one of the seven): ``OneOutcomeRecorder`` is handed the executed
  action's outcome by ``wander`` and the world is never snapshot; relearned every
  ``relearn_every`` steps (``wander_learning.learn_one_outcome``);
- ``random_walks``: random actions, one outcome each, the same steps and learner.

After each round or checkpoint the affordance controller runs with the models in the
evaluation rooms, from the seeds of notebook 04 (``wandering.run_room``). Every wander and
every scoring run is one engine task seeded from its own key, so the curves are the same
bits whatever the number of workers; the wanders of the next iteration and the scoring
runs of the current models go to the engine together.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from traversa import engine
from traversa.config import Params
from traversa.control.controller import perceive_full, wander
from traversa.experiments.experience import observe_state, training_rooms
from traversa.experiments.wander_learning import (
    LabelledStates,
    Outcomes,
    learn_one_outcome,
    learn_privileged,
    walks_like,
)
from traversa.experiments.wandering import make_controller, rooms, run_room
from traversa.fingerprints import fingerprint
from traversa.learning.models import ModelSet, params_fingerprint
from traversa.perception import scanner
from traversa.perception.features import compute_features
from traversa.world.robot import make_actions
from traversa.world.room import Room
from traversa.world.sim import World

#: The learners, in the order of their seeds' keys.
CHAINS = ("privileged", "one_outcome", "random_walks")
#: Beside the privileged rounds, learned from the same counts of today's random walks.
WALKS = "random_walks_privileged"
#: Per scoring run, the quantities kept (the log's times are not: they are the machine's).
SCORED = ("stops", "distance_m", "confirmed", "random_turns", "pushes", "failures")


class Labeller:
    """A ``wander`` observer with the simulator's privilege: before each action, the state
    scanned in full and every action tried from it; the world is left as it was."""

    def __init__(self, params: Params, rng: np.random.Generator):
        self.params, self.rng = params, rng
        self.actions = make_actions(params.actions)
        self.features: list[np.ndarray] = []
        self.labels: list[list[bool]] = []

    def before_action(self, world, step: int, decision) -> None:
        _, vector, outcomes = observe_state(world, self.params, self.actions, self.rng)
        self.features.append(vector)
        self.labels.append([o.success for o in outcomes])

    def after_action(self, world, step: int, decision, outcome) -> None:
        pass

    def states(self) -> LabelledStates:
        names = tuple(a.name for a in self.actions)
        return LabelledStates(
            np.array(self.features, dtype=np.float32), np.array(self.labels, dtype=bool), names
        )


class OneOutcomeRecorder:
    """A ``wander`` observer with a real robot's lot: it scans the state before each action
    (a scan reads, it runs nothing) and keeps the outcome ``wander`` hands it, the executed
    action's; a turn on the spot is none of the seven and labels nothing."""

    def __init__(self, params: Params, rng: np.random.Generator):
        self.params, self.rng = params, rng
        self.index = {a.name: i for i, a in enumerate(make_actions(params.actions))}
        self._seen: np.ndarray | None = None
        self.rows: list[tuple[np.ndarray, int, bool]] = []

    def before_action(self, world, step: int, decision) -> None:
        image = scanner.scan(world, self.params.scanner, rng=self.rng)
        self._seen = compute_features(image, self.params.scanner, self.params.features)

    def after_action(self, world, step: int, decision, outcome) -> None:
        if decision.executed in self.index:
            self.rows.append((self._seen, self.index[decision.executed], bool(outcome.success)))

    def outcomes(self) -> Outcomes:
        if not self.rows:
            return Outcomes.empty(0)
        features, action, success = zip(*self.rows, strict=True)
        return Outcomes(
            np.array(features, dtype=np.float32),
            np.array(action, dtype=np.int64),
            np.array(success, dtype=bool),
        )


class Exploring:
    """A controller that, on a share ``epsilon`` of its steps, executes another action than
    what ``inner`` decided (its veto still learns from the outcome): one drawn among those
    whose model is unsure, ``|f| < band`` (notebook 07's curiosity band), perceived in
    full for the choice, or among all of ``names`` when it is sure of each or ``band`` is
    0. Nothing is run to choose: the choice reads the state's scan, never an outcome."""

    def __init__(self, inner, names, epsilon: float, rng: np.random.Generator, band: float = 0.0):
        self.inner, self.names, self.epsilon, self.rng = inner, list(names), epsilon, rng
        self.band = float(band)

    def unsure(self, world) -> list[str]:
        """The actions whose model's decision on the state lies inside the band (NaN: too
        little known to decide, unsure too), in ``names``' order."""
        inner = self.inner
        x = perceive_full(world, inner.scanner_params, inner.feature_params, rng=self.rng)
        by_name = inner.full_decisions(x)
        return [n for n in self.names if not abs(by_name[n]) >= self.band]

    def decide(self, world):
        decision = self.inner.decide(world)
        if self.rng.random() < self.epsilon:
            names = self.names
            if self.band > 0:
                names = self.unsure(world) or names
            name = names[int(self.rng.integers(len(names)))]
            decision = dataclasses.replace(decision, executed=name, turn=None, random_turn=False)
        return decision

    def step(self, world, action, success_fraction: float, record_every: int = 0):
        return self.inner.step(world, action, success_fraction, record_every)


def _seeds(params: Params, key: tuple[int, ...], n: int) -> list[np.random.SeedSequence]:
    return [
        np.random.SeedSequence(params.learning_while_wandering.seed, spawn_key=(*key, k))
        for k in range(n)
    ]


def wander_training(world: World, params: Params, chain: str, models, room: Room, key):
    """One learner's wander of ``steps_per_room`` actions through a training room, from
    its start: ``LabelledStates`` (privileged) or ``Outcomes``."""
    lw = params.learning_while_wandering
    turns, explore, scans = _seeds(params, key, 3)
    actions = make_actions(params.actions)
    name = "random" if chain == "random_walks" else "affordance"
    controller = make_controller(name, params, models, turns)
    if chain == "privileged":
        observer = Labeller(params, np.random.default_rng(scans))
    else:
        observer = OneOutcomeRecorder(params, np.random.default_rng(scans))
        if chain == "one_outcome":
            names = [a.name for a in actions]
            rng = np.random.default_rng(explore)
            controller = Exploring(controller, names, lw.epsilon, rng, lw.band)
    world.reset(room.objects, room.walls)
    wander(
        world, controller, actions, lw.steps_per_room, params.actions.success_fraction, 0, observer
    )
    return observer.states() if chain == "privileged" else observer.outcomes()


@dataclass
class _Worker:
    params: Params
    world: World

    def close(self) -> None:
        self.world.close()


def _make_worker(params: Params) -> _Worker:
    return _Worker(params, World(params.world, params.robot))


def _with_wandering(params: Params, **changes) -> Params:
    return dataclasses.replace(params, wandering=dataclasses.replace(params.wandering, **changes))


def with_rooms(params: Params, n_rooms: int) -> Params:
    """``params`` with ``n_rooms`` evaluation rooms: the first rooms of ``wandering.seed``'s
    stream are the same whatever their number."""
    return _with_wandering(params, n_rooms=n_rooms)


def with_margin(params: Params, margin: float | None) -> Params:
    """``params`` whose affordance controller acts on ``margin`` (None: as given)."""
    if margin is None or margin == params.wandering.decision_margin:
        return params
    return _with_wandering(params, decision_margin=margin)


def _task(state: _Worker, task):
    """A scoring or tuning run (``affordance`` or ``oracle`` in a room, the controller
    acting on ``margin``: its summary) or a learner's wander of a training room."""
    kind, models, room, seed, margin = task
    params = with_margin(state.params, margin)
    if kind in CHAINS:
        return wander_training(state.world, params, kind, models, room, seed)
    log, _ = run_room(params, models, room, seed, kind, state.world)
    return {k: log.summary.get(k, math.nan) for k in SCORED}


def choose_margin(margins, stops, distance, distance_share: float) -> float:
    """The most cautious of ``margins`` (ascending) that keeps ``distance_share`` of the
    best distance, ``stops[k]`` and ``distance[k]`` being the tuning runs' totals at
    ``margins[k]``; of those, the one with the fewest stops (ties: the smaller margin).
    The robot's own runs in training rooms decide, never the evaluation rooms."""
    keeps = [k for k, d in enumerate(distance) if d >= distance_share * max(distance)]
    return float(margins[min(keeps, key=lambda k: (stops[k], k))])


def is_every_walk(same: LabelledStates, walks, params: Params) -> bool:
    """Whether ``same`` (``walks_like``) is every state of the ``walks``, whole walks in
    order: the deployed models were learned from exactly these by the same protocol."""
    return (
        len(same.labels) == len(walks.features)
        and params.learning_while_wandering.steps_per_room == params.experience.steps_per_room
    )


def same_room(a: Room, b: Room) -> bool:
    return a.objects == b.objects and a.walls == b.walls


@dataclass
class Study:
    """What ``run_study`` made: one row per scoring run, the rooms each learner wandered
    (index into ``training``) and the last models of each learner."""

    runs: pd.DataFrame
    wandered: list[tuple[str, int, int]]
    training: list[Room]
    models: dict[str, ModelSet] = field(default_factory=dict)
    tuning: list[dict] = field(default_factory=list)
    """Per relearned model set, the margin its tuning runs chose and their totals."""
    seconds: dict[str, float] = field(default_factory=dict)
    """Wall seconds per part of the study (the machine's, kept apart from the results)."""


def tune_margins(run, params: Params, model_sets: dict, rooms_: list[Room], key) -> dict:
    """Per model set, the margin ``choose_margin`` picks from runs at each of
    ``learning_while_wandering.margins`` in ``rooms_`` (training rooms, from their starts,
    seeded from ``key``), with the runs' totals per margin. ``run(tasks)``: the engine."""
    lw = params.learning_while_wandering
    seeds = _seeds(params, key, len(rooms_))
    tasks = [
        ("affordance", model_set, room, seed, m)
        for model_set in model_sets.values()
        for m in lw.margins
        for room, seed in zip(rooms_, seeds, strict=True)
    ]
    results = iter(run(tasks))
    out = {}
    for label in model_sets:
        runs = [[next(results) for _ in rooms_] for _ in lw.margins]
        stops = [sum(r["stops"] for r in rs) for rs in runs]
        distance = [sum(r["distance_m"] for r in rs) for rs in runs]
        out[label] = {
            "margin": choose_margin(lw.margins, stops, distance, lw.distance_share),
            "stops": stops,
            "distance_m": [round(d, 4) for d in distance],
        }
    return out


def _kind(label: str) -> str:
    """The controller a scored curve runs."""
    return "oracle" if label == "oracle" else "affordance"


def _rows(label: str, step: int, count: int, margin, results, first: int = 0) -> list[dict]:
    """The per-run rows of one point of a curve, its rooms numbered from ``first``."""
    head = {"curve": label, "step": step, "labelled_states": count}
    return [
        {**head, "room": r, "margin": margin, **result}
        for r, result in enumerate(results, start=first)
    ]


def score_beyond(run, last: dict, extra: list, first: int) -> list[dict]:
    """The rows of each curve's last point (``last``: per curve, its step, count, model set
    and margin) in the ``extra`` rooms, numbered from ``first``; a model set at a margin is
    run once, whichever curves share it. ``run(tasks)``: the engine."""
    sets = {}
    for label, (_, _, model_set, m) in last.items():
        sets.setdefault((id(model_set), m), (label, model_set, m))
    tasks = [
        (_kind(label), model_set, room, seed, m)
        for label, model_set, m in sets.values()
        for room, seed in extra
    ]
    results = iter(run(tasks))
    runs = {key: [next(results) for _ in extra] for key in sets}
    rows = []
    for label, (step, count, model_set, m) in last.items():
        rows += _rows(label, step, count, m, runs[id(model_set), m], first)
    return rows


def run_study(
    params: Params,
    episodes,
    scenes_only,
    deployed,
    weights,
    walks=None,
    client=None,
    progress=None,
):
    """The three learners from the episodes' models (``scenes_only``), scored with the
    oracle and today's robot (``deployed``) in the evaluation rooms; ``weights``: the
    episodes' ReliefF weights (the one-outcome learner's ranking). With ``walks`` (the
    ``experience`` dataset), after each privileged round the same protocol also learns
    from as many states of today's random walks (``walks_like``), scored as ``WALKS``.
    ``progress(text)`` is called as each iteration starts."""
    lw = params.learning_while_wandering
    training, evaluation = training_rooms(params), rooms(params)
    final = rooms(with_rooms(params, lw.final_rooms))
    if any(same_room(t, e) for t in training for e, _ in final):
        raise ValueError("a training room is an evaluation room: experience.seed = wandering.seed?")
    checkpoints = lw.one_outcome_steps // lw.relearn_every
    per_segment = lw.relearn_every // lw.steps_per_room
    n_features = episodes.features.shape[1]
    default = params.wandering.decision_margin
    models = dict.fromkeys(CHAINS, scenes_only)
    margin = dict.fromkeys(CHAINS, default)
    states = LabelledStates.empty(n_features, episodes.actions)
    outcomes = {c: Outcomes.empty(n_features) for c in CHAINS[1:]}
    to_score = [
        ("oracle", -1, 0, None, default),
        ("deployed", -1, 0, deployed, default),
        ("round_0", 0, 0, scenes_only, default),
    ]
    rows, wandered, tuning = [], [], []
    last: dict = {}  # per curve, its last scored (step, count, model set, margin)
    parts = ("engine_s", "relearn_privileged_s", "tuning_s", "relearn_one_outcome_s")
    seconds = dict.fromkeys(parts, 0.0)
    scored: dict = {}  # (id of a model set, margin) -> its scoring runs' summaries
    with (
        engine.session(lw.workers, params.engine.scheduler)
        if client is None
        else contextlib.nullcontext(client) as c
    ):

        def run(tasks):
            return list(
                engine.run(
                    _make_worker,
                    (params,),
                    _task,
                    tasks,
                    lw.workers,
                    params.engine.scheduler,
                    False,
                    client=c,
                )
            )

        for i in range(max(lw.rounds, checkpoints) + 1):
            if progress is not None:
                progress(f"iteration {i}")
            tasks, keys = [], []
            # The long tasks (wanders) first, the short scoring runs fill in after them.
            plan = {"privileged": lw.rooms_per_round if i < lw.rounds else 0}
            plan.update(dict.fromkeys(CHAINS[1:], per_segment if i < checkpoints else 0))
            for k, chain in enumerate(CHAINS):
                for j in range(plan[chain]):
                    index = (i * plan[chain] + j) % len(training)
                    tasks.append((chain, models[chain], training[index], (k, i, j), margin[chain]))
                    keys.append(("wander", chain))
                    wandered.append((chain, i, index))
            for label, _, _, model_set, m in to_score:
                if (id(model_set), m) in scored:
                    continue
                # The model set is kept beside its runs, so that its id is never reused.
                scored[id(model_set), m] = (model_set, [])
                for room, run_seed in evaluation:
                    tasks.append((_kind(label), model_set, room, run_seed, m))
                    keys.append(("score", id(model_set), m))
            new = {c_: [] for c_ in CHAINS}
            t0 = time.perf_counter()
            results = run(tasks)
            seconds["engine_s"] += time.perf_counter() - t0
            for key, result in zip(keys, results, strict=True):
                if key[0] == "score":
                    scored[key[1:]][1].append(result)
                else:
                    new[key[1]].append(result)
            for label, step, count, model_set, m in to_score:
                last[label] = (step, count, model_set, m)
                rows += _rows(label, step, count, m, scored[id(model_set), m][1])
            to_score = []
            if new["privileged"]:
                for part in new["privileged"]:
                    states = states + part
                t0 = time.perf_counter()
                relearned = {"privileged": learn_privileged(episodes, states, params)}
                counts = {"privileged": len(states.labels)}
                if walks is not None:
                    n_walks = (i + 1) * lw.rooms_per_round
                    same = walks_like(
                        walks, n_walks, lw.steps_per_room, params.experience.steps_per_room
                    )
                    # Every walk, whole: the deployed models' own states and protocol.
                    every = is_every_walk(same, walks, params)
                    relearned[WALKS] = (
                        deployed if every else learn_privileged(episodes, same, params)
                    )
                    counts[WALKS] = len(same.labels)
                rooms_now = [r for chain, at, r in wandered if chain == "privileged" and at == i]
                t1 = time.perf_counter()
                seconds["relearn_privileged_s"] += t1 - t0
                chosen = tune_margins(
                    run, params, relearned, [training[r] for r in rooms_now], (3, i)
                )
                seconds["tuning_s"] += time.perf_counter() - t1
                for label, model_set in relearned.items():
                    models[label], margin[label] = model_set, chosen[label]["margin"]
                    to_score.append((label, i + 1, counts[label], model_set, margin[label]))
                    tuning.append(
                        {"curve": label, "step": i + 1, "rooms": rooms_now, **chosen[label]}
                    )
            for chain in CHAINS[1:]:
                if new[chain]:
                    for part in new[chain]:
                        outcomes[chain] = outcomes[chain] + part if len(part) else outcomes[chain]
                    t0 = time.perf_counter()
                    models[chain] = learn_one_outcome(episodes, outcomes[chain], weights, params)
                    seconds["relearn_one_outcome_s"] += time.perf_counter() - t0
                    steps = (i + 1) * lw.relearn_every
                    to_score.append(
                        (chain, steps, len(outcomes[chain]), models[chain], margin[chain])
                    )
            if not to_score:
                break
        t0 = time.perf_counter()
        last.pop("round_0")
        rows += score_beyond(run, last, final[len(evaluation) :], len(evaluation))
        seconds["final_rooms_s"] = time.perf_counter() - t0
    seconds = {k: round(v, 1) for k, v in seconds.items()}
    return Study(pd.DataFrame(rows), wandered, training, models, tuning, seconds)


def _mean(table: pd.DataFrame) -> dict:
    out = {}
    for k in ("stops", "distance_m", "confirmed"):
        values = table[k].astype(float).dropna()
        out[k] = round(float(values.mean()), 4) if len(values) else None
        if k != "confirmed":
            out[f"{k}_std"] = round(float(values.std(ddof=1)), 4) if len(values) > 1 else 0.0
    return out


def study_metrics(params: Params, study: Study) -> dict:
    """The content of ``learning_while_wandering.json``: per learner its curve (mean over
    the evaluation rooms at each round or checkpoint), the oracle and today's robot there;
    under ``final`` the last point of each and the two references over ``final_rooms``
    rooms, where the targets are judged."""
    runs = study.runs
    curve = {c: g for c, g in runs[runs["room"] < params.wandering.n_rooms].groupby("curve")}
    start = curve["round_0"]

    def point(g: pd.DataFrame, what: str) -> dict:
        step, count = int(g["step"].iloc[0]), int(g["labelled_states"].iloc[0])
        head = {"round": step} if what == "rounds" else {"steps": step}
        return {**head, "labelled_states": count, "margin": float(g["margin"].iloc[0]), **_mean(g)}

    def points(chain: str, what: str) -> list[dict]:
        parts = (
            [start, *(g for _, g in curve[chain].groupby("step", sort=True))]
            if chain in curve
            else [start]
        )
        return [point(g, what) for g in parts]

    def last_point(chain: str, what: str) -> dict:
        of = runs[runs["curve"] == chain]
        return point(of[of["step"] == of["step"].max()], what)

    lw = params.learning_while_wandering
    metrics = {
        "params": dataclasses.asdict(lw),
        "evaluation": {k: getattr(params.wandering, k) for k in ("n_rooms", "n_actions", "seed")},
        "privileged": {"rounds": points("privileged", "rounds")},
        WALKS: {"rounds": points(WALKS, "rounds")} if WALKS in curve else None,
        "one_outcome": {"epsilon": lw.epsilon, "checkpoints": points("one_outcome", "checkpoints")},
        "random_walks": {"checkpoints": points("random_walks", "checkpoints")},
        "oracle": _mean(curve["oracle"]),
        "deployed": _mean(curve["deployed"]),
        "final": {
            "rooms": lw.final_rooms,
            **{
                chain: last_point(chain, "rounds" if chain == "privileged" else "checkpoints")
                for chain in CHAINS
            },
            WALKS: last_point(WALKS, "rounds") if WALKS in curve else None,
            "oracle": _mean(runs[runs["curve"] == "oracle"]),
            "deployed": _mean(runs[runs["curve"] == "deployed"]),
        },
        "training_rooms_wandered": sorted({index for _, _, index in study.wandered}),
        "margin_tuning": study.tuning,
    }
    metrics["targets"] = targets(metrics["final"])
    return metrics


def targets(final: dict) -> dict:
    """The issue's targets, judged on the last point of each curve over the final rooms."""
    oracle, deployed = final["oracle"]["stops"], final["deployed"]
    beside = {}
    if final.get(WALKS):
        beside["privileged_fewer_stops_than_random_walks_privileged"] = bool(
            final["privileged"]["stops"] < final[WALKS]["stops"]
        )
    return beside | {
        "privileged_stops_within_2x_oracle": bool(final["privileged"]["stops"] <= 2 * oracle),
        "privileged_distance_at_least_deployed": bool(
            final["privileged"]["distance_m"] >= deployed["distance_m"]
        ),
        "one_outcome_stops_at_most_deployed": bool(
            final["one_outcome"]["stops"] <= deployed["stops"]
        ),
        "one_outcome_fewer_stops_than_random_walks": bool(
            final["one_outcome"]["stops"] < final["random_walks"]["stops"]
        ),
    }


def models_fingerprint(params: Params) -> str:
    """Hash of what makes the last privileged round's models."""
    return fingerprint(
        {
            "models": params_fingerprint(params),
            "lww": dataclasses.asdict(params.learning_while_wandering),
        }
    )


def run_stage(params: Params, root, metrics_path, table_path, progress=None) -> tuple[dict, dict]:
    """The stage: the episodes, the paper's and the deployed models read under ``root``,
    the study run, its metrics, its per-run table and the last privileged models written.
    Returns the metrics and the study's wall seconds per part (the machine's: the caller
    keeps them apart from the results)."""
    from pathlib import Path

    from traversa.experiments.experience import load_experienced_models, load_walks
    from traversa.learning.models import ModelError, load_models, save_models
    from traversa.learning.protocol_files import load_protocol
    from traversa.storage.atomic import atomic_write
    from traversa.storage.dataset import load_dataset

    root = Path(root)
    episodes = load_dataset(root / params.episodes.out_dir, params)
    paper = root / params.learning.models_path
    scenes_only = load_models(paper, params)
    deployed = load_experienced_models(params, root)
    try:
        weights = load_protocol(paper.parent)[0]
    except FileNotFoundError as exc:
        raise ModelError(str(exc)) from None
    walks = load_walks(params, root)
    study = run_study(params, episodes, scenes_only, deployed, weights, walks, progress=progress)
    metrics = study_metrics(params, study)
    last = dataclasses.replace(study.models["privileged"], fingerprint=models_fingerprint(params))
    out = root / params.learning_while_wandering.models_path
    out.parent.mkdir(parents=True, exist_ok=True)
    save_models(out, last)
    for path in (metrics_path, table_path):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
    atomic_write(
        Path(table_path), lambda tmp: study.runs.to_csv(tmp, index=False, float_format="%.6g")
    )
    text = json.dumps(metrics, indent=2) + "\n"
    atomic_write(Path(metrics_path), lambda tmp: tmp.write_text(text))
    return metrics, study.seconds
