"""Learning while wandering, tried by hand: privileged rounds of a chosen size, the states
each round labelled saved, and learners tried on the saved states, each scored in the
evaluation rooms of notebook 04 (stops and distance per room, printed).

    .venv/bin/python benchmarks/experiment_lww.py collect --rounds 4 --rooms 5 --steps 150
    .venv/bin/python benchmarks/experiment_lww.py score --margins 0.5 1.0 1.5

Nothing here is a result of the pipeline; it prints tables for a note.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from traversa import engine
from traversa.config import load_params
from traversa.experiments import learning_while_wandering as lww
from traversa.experiments.experience import load_experienced_models, load_walks, training_rooms
from traversa.experiments.wander_learning import LabelledStates, learn_privileged, walks_like
from traversa.experiments.wandering import rooms
from traversa.learning.models import load_models
from traversa.storage.dataset import load_dataset


def _load(root: Path, params):
    episodes = load_dataset(root / params.episodes.out_dir, params)
    scenes_only = load_models(root / params.learning.models_path, params)
    deployed = load_experienced_models(params, root)
    return episodes, scenes_only, deployed, load_walks(params, root)


def _score(client, params, model_sets: dict) -> dict:
    tasks, keys = [], []
    for name, models in model_sets.items():
        for r, (room, seed) in enumerate(rooms(params)):
            kind = "oracle" if models is None else "affordance"
            tasks.append((kind, models, room, seed, None))
            keys.append((name, r))
    results = engine.run(
        lww._make_worker, (params,), lww._task, tasks, 2, None, False, client=client
    )
    out: dict = {}
    for (name, _), res in zip(keys, results, strict=True):
        out.setdefault(name, []).append(res)
    return out


def _print(scores: dict) -> None:
    for name, runs in scores.items():
        stops = [r["stops"] for r in runs]
        dist = [r["distance_m"] for r in runs]
        print(
            f"{name:<28} stops {np.mean(stops):5.1f} {stops}  distance {np.mean(dist):5.1f} m",
            flush=True,
        )


def collect(args, params) -> None:
    episodes, scenes_only, deployed, _ = _load(Path(args.root), params)
    lw = dataclasses.replace(
        params.learning_while_wandering,
        steps_per_room=args.steps,
        rooms_per_round=args.rooms,
        relearn_every=args.steps * 5,
        one_outcome_steps=args.steps * 5,
    )
    params = dataclasses.replace(params, learning_while_wandering=lw)
    training = training_rooms(params)
    out = Path(args.save)
    out.mkdir(parents=True, exist_ok=True)
    models = scenes_only
    states = LabelledStates.empty(episodes.features.shape[1], episodes.actions)
    with engine.session(2, None) as c:
        for i in range(args.rounds):
            t0 = time.perf_counter()
            tasks = [
                (
                    "privileged",
                    models,
                    training[(i * args.rooms + j) % len(training)],
                    (0, i, j),
                    None,
                )
                for j in range(args.rooms)
            ]
            for part in engine.run(
                lww._make_worker, (params,), lww._task, tasks, 2, None, False, client=c
            ):
                states = states + part
            t1 = time.perf_counter()
            np.savez(out / f"round_{i + 1}.npz", features=states.features, labels=states.labels)
            models = learn_privileged(episodes, states, params)
            t2 = time.perf_counter()
            scores = _score(c, params, {f"round {i + 1} ({len(states.labels)})": models})
            print(
                f"wander {t1 - t0:.0f} s, learn {t2 - t1:.0f} s, score {time.perf_counter() - t2:.0f} s"
            )
            _print(scores)


def score(args, params) -> None:
    episodes, scenes_only, deployed, walks = _load(Path(args.root), params)
    saved = np.load(Path(args.save) / f"round_{args.round}.npz")
    states = LabelledStates(saved["features"], saved["labels"], tuple(episodes.actions))
    if args.walks:
        # The on-policy states and the first ``--walks`` of today's random walks, whole.
        steps = params.experience.steps_per_room
        states = states + walks_like(walks, args.walks, steps, steps)
        print(f"{len(states.labels)} states: on-policy and {args.walks} random walks", flush=True)
    lw = dataclasses.replace(
        params.learning_while_wandering,
        steps_per_room=args.steps,
        relearn_every=args.steps * 5,
        one_outcome_steps=args.steps * 5,
    )
    params = dataclasses.replace(params, learning_while_wandering=lw)
    sets = {}
    for cap in args.caps:
        for share in args.test_shares:
            e = dataclasses.replace(params.experience, max_features=cap, test_share=share)
            p = dataclasses.replace(params, experience=e)
            t0 = time.perf_counter()
            sets[f"cap {cap} test {share}"] = learn_privileged(episodes, states, p)
            print(f"learn cap {cap} test {share}: {time.perf_counter() - t0:.0f} s", flush=True)
    with engine.session(2, None) as c:
        for margin in args.margins:
            w = dataclasses.replace(params.wandering, decision_margin=margin)
            pm = dataclasses.replace(params, wandering=w)
            print(f"-- margin {margin}")
            _print(_score(c, pm, {**sets, "deployed": deployed} if args.deployed else sets))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=["collect", "score"])
    parser.add_argument("--root", default=".")
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--save", default="/tmp/lww_states")
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--round", type=int, default=4)
    parser.add_argument("--rooms", type=int, default=5)
    parser.add_argument("--steps", type=int, default=150)
    parser.add_argument("--caps", type=int, nargs="+", default=[200])
    parser.add_argument("--test-shares", type=float, nargs="+", default=[0.3])
    parser.add_argument("--margins", type=float, nargs="+", default=[1.0])
    parser.add_argument("--deployed", action="store_true")
    parser.add_argument(
        "--walks", type=int, default=0, help="score: add this many of today's random walks"
    )
    args = parser.parse_args()
    params = load_params(args.params)
    (collect if args.what == "collect" else score)(args, params)


if __name__ == "__main__":
    main()
