"""Notebook 04's room runs: the serial loop ``wandering.run_rooms`` was (a copy kept here,
and only here) against ``run_rooms`` on ``wandering.workers`` processes (the timed
``affordance`` runs in this process, after the others), one after the other, on the
committed models (loaded as notebook 04 loads them). Prints both wall times, the load
average and whether every run is the same (step tables without their timings,
trajectories, final object states); asserts nothing.

    .venv/bin/python benchmarks/bench_run_rooms.py [--rooms 2] [--workers 2] [--root .]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from pathlib import Path

import numpy as np

from traversa import blas
from traversa.config import load_params
from traversa.experiments import experience, wandering
from traversa.learning import models
from traversa.world.sim import World

TIMINGS = ["decide_s", "decide_cpu_s", "decide_scan_s", "decide_features_s"]


def serial_run_rooms(params, learned, controllers) -> list[wandering.Run]:
    """Every run in this process, in one world, room-major: 8abfcd3's ``run_rooms``."""
    runs = []
    with blas.one_thread(), World(params.world, params.robot) as world:
        for i, (room, run_seed) in enumerate(wandering.rooms(params)):
            for name in controllers:
                log, final = wandering.run_room(params, learned, room, run_seed, name, world)
                runs.append(wandering.Run(i, name, room, log, final))
    return runs


def same_run(a: wandering.Run, b: wandering.Run) -> bool:
    """Exact reprs of the step tables (a NaN in a tuple equals only itself as an object)."""
    steps = [r.log.steps.drop(columns=TIMINGS).map(repr) for r in (a, b)]
    return (
        (a.room_index, a.controller) == (b.room_index, b.controller)
        and steps[0].equals(steps[1])
        and np.array_equal(a.log.trajectory, b.log.trajectory)
        and np.array_equal(a.final_states, b.final_states)
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rooms", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--root", type=Path, default=Path("."), help="where data/ is")
    ap.add_argument("--params", type=Path, default=Path("params.yaml"))
    args = ap.parse_args()
    main_params = load_params(args.params)
    params = dataclasses.replace(
        main_params,
        wandering=dataclasses.replace(
            main_params.wandering, n_rooms=args.rooms, workers=args.workers
        ),
    )
    learned = {
        "experienced": experience.load_experienced_models(params, args.root),
        "scenes_only": models.load_models(args.root / params.learning.models_path, params),
    }
    names = [  # run_rooms' default for a mapping of both model sets
        *wandering.CONTROLLERS,
        *(n for n in wandering.LEARNED if n != "affordance" and params.wandering.variants_run),
    ]
    print(f"{args.rooms} rooms x {len(names)} controllers, {params.wandering.n_actions} actions")
    load = os.getloadavg()[0]
    start = time.perf_counter()
    serial = serial_run_rooms(params, learned, names)
    serial_s = time.perf_counter() - start
    start = time.perf_counter()
    parallel = wandering.run_rooms(params, learned)
    parallel_s = time.perf_counter() - start
    same = len(serial) == len(parallel) and all(map(same_run, serial, parallel))
    print(
        f"serial {serial_s:.1f} s, run_rooms on {args.workers} workers {parallel_s:.1f} s "
        f"(ratio {parallel_s / serial_s:.2f}); load average {load:.2f} before, "
        f"{os.getloadavg()[0]:.2f} after; {len(serial)} runs, the same: {same}"
    )
    for label, runs in (("serial", serial), ("parallel", parallel)):
        d = wandering.decision_times(runs)
        print(f"  {label}: affordance decisions median {d['median_ms']} ms, p95 {d['p95_ms']} ms")


if __name__ == "__main__":
    main()
