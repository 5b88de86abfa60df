"""The learned robot over more rooms than the pipeline's, to compare controllers or
margins with a smaller standard error (5 rooms: about 3 stops). Prints per room and the
mean +- standard error; asserts nothing.

    .venv/bin/python benchmarks/wander_rooms.py [--rooms 20] [--first 0]
        [--controller affordance] [--margin 1.0]
        [--models data/models_experienced/affordances.json]

Rooms are spawned from ``wandering.seed`` by index and the first ``wandering.n_rooms`` are
the pipeline's; ``--first 5`` starts after them, so a choice made on these rooms is not
made on the rooms it is reported on.
"""

from __future__ import annotations

import argparse
import dataclasses
from concurrent.futures import ProcessPoolExecutor

import numpy as np

KEYS = ("stops", "failures", "random_turns", "confirmed", "pushes", "distance_m", "wall_stops")


def room_params(n_rooms: int, margin: float | None):
    """params.yaml with ``n_rooms`` rooms drawn and the learned robot's margin (None:
    params.yaml's); also for ``wander_dead_ends.py``."""
    from traversa.config import load_params

    params = load_params("params.yaml")
    w = params.wandering
    w = dataclasses.replace(
        w, n_rooms=n_rooms, decision_margin=w.decision_margin if margin is None else margin
    )
    return dataclasses.replace(params, wandering=w)


def room_arguments(description: str) -> argparse.ArgumentParser:
    """The rooms, controller, margin and workers of a run over rooms."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--rooms", type=int, default=20)
    parser.add_argument("--first", type=int, default=0, help="index of the first room")
    parser.add_argument("--controller", default="affordance")
    parser.add_argument("--margin", type=float, default=None, help="default: params.yaml's")
    parser.add_argument("--workers", type=int, default=2)
    return parser


def _run(task) -> dict:
    from traversa import blas
    from traversa.experiments import wandering
    from traversa.learning import models

    index, n_rooms, name, margin, models_path = task  # n_rooms: all rooms drawn
    params = room_params(n_rooms, margin)
    model_set = models.load_models(models_path) if name in wandering.LEARNED else None
    room, run_seed = wandering.rooms(params)[index]
    with blas.one_thread():
        log, _ = wandering.run_room(params, model_set, room, run_seed, name)
    return log.summary


def main() -> None:
    parser = room_arguments(__doc__.splitlines()[0])
    parser.add_argument("--models", default="data/models_experienced/affordances.json")
    args = parser.parse_args()
    end = args.first + args.rooms
    tasks = [(i, end, args.controller, args.margin, args.models) for i in range(args.first, end)]
    with ProcessPoolExecutor(args.workers) as pool:
        summaries = list(pool.map(_run, tasks))
    for i, s in enumerate(summaries, start=args.first):
        print(i, {k: round(float(s[k]), 3) for k in KEYS})
    stops = np.array([s["stops"] for s in summaries], dtype=float)
    means = {k: round(float(np.nanmean([s[k] for s in summaries])), 3) for k in KEYS}
    se = stops.std(ddof=1) / np.sqrt(len(stops)) if len(stops) > 1 else float("nan")
    rooms = f"rooms {args.first}-{end - 1}"
    print(f"{args.controller} over {args.rooms} rooms ({rooms}): {means}; stops SE {se:.2f}")


if __name__ == "__main__":
    main()
