"""Benchmark of one decision of the deployed affordance controller, side by side: each
pixel cast once per decision (``DecisionSweep``, what the controller does) against every
request casting its own pixels (as before session 3). The states are those the controller
meets in the first rooms of notebook 04; both ways are timed alternately at each state,
so machine load hits both alike. Prints a table; asserts nothing.

    .venv/bin/python benchmarks/bench_decision.py [--rooms 2] [--actions 40] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from traversa import experience, models, wandering
from traversa.config import load_params
from traversa.robot import make_actions
from traversa.sim import World


def decide_per_request(controller, world) -> None:
    """The decision as before: each requested action perceives on its own."""
    for name in controller.priorities:
        if name in controller.vetoed:
            continue
        x = controller.perceptions[name].perceive(world, controller.scan_rng)
        if controller.models[name].decision(x) > 0:
            return


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--rooms", type=int, default=2)
    ap.add_argument("--actions", type=int, default=40)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    params = load_params(args.params)
    learned = {
        "experienced": experience.load_experienced_models(params),
        "scenes_only": models.load_models(params.learning.models_path, params),
    }
    actions = {a.name: a for a in make_actions(params.actions)}
    shared, alone = [], []
    with wandering.one_blas_thread(), World(params.world, params.robot) as world:
        for room, run_seed in wandering.rooms(params)[: args.rooms]:
            world.reset(room.objects, room.walls)
            controller = wandering.make_controller("affordance", params, learned, run_seed)
            for _ in range(args.actions):
                a, b = [], []
                for _ in range(args.repeats):
                    t = time.perf_counter()
                    decision = controller.decide(world)
                    a.append(time.perf_counter() - t)
                    t = time.perf_counter()
                    decide_per_request(controller, world)
                    b.append(time.perf_counter() - t)
                shared.append(np.median(a) * 1e3)
                alone.append(np.median(b) * 1e3)
                controller.step(world, actions[decision.executed], params.actions.success_fraction)
    shared, alone = np.array(shared), np.array(alone)
    print(f"{len(shared)} decisions, median of {args.repeats} repeats each (ms)")
    print(f"{'':<28}{'median':>8}{'mean':>8}{'p95':>8}{'max':>8}{'> 30 ms':>9}")
    for label, t in (("each pixel once (sweep)", shared), ("each request its own", alone)):
        print(
            f"{label:<28}{np.median(t):>8.2f}{t.mean():>8.2f}{np.percentile(t, 95):>8.2f}"
            f"{t.max():>8.2f}{(t > 30).mean():>9.1%}"
        )
    print(f"ratio of means (sweep / own): {shared.mean() / alone.mean():.2f}")


if __name__ == "__main__":
    main()
