"""Benchmark of one decision of the deployed affordance controller (perception of the
requested actions' relevant features and their predictions, up to the first afforded
one), this working tree against other git revisions, side by side.

Every version runs in its own process (its own ``traversa``, from a temporary git
worktree; the data and params of this tree), and all walk the same rooms: at each state
the driver has each version time ``--repeats`` decisions in turn (the order alternating
from state to state, so that the machine's changing speed hits all alike), then all take
the same action. The versions must decide alike: a state where they do not stops the run.
(Each repeat draws a random turn anew, so the walk is not notebook 04's, only alike.)
Prints wall-time figures per version (per state the median of the repeats, and their
minimum: the cost when nothing slows this shared machine down) and the ratios of means;
asserts nothing.

    .venv/bin/python benchmarks/bench_decision.py [--against REV ...] [--rooms 3]
        [--actions 30] [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def worker(params_path: str, n_rooms: int, n_actions: int, repeats: int) -> None:
    """One version: for each state, on a line from the driver, time ``repeats``
    decisions and answer with their median and the decision; on the next, act."""
    from traversa import blas
    from traversa.config import load_params
    from traversa.experiments import experience, wandering
    from traversa.learning import models
    from traversa.world.robot import make_actions
    from traversa.world.sim import World

    params = load_params(params_path)
    learned = {
        "experienced": experience.load_experienced_models(params),
        "scenes_only": models.load_models(params.learning.models_path, params),
    }
    actions = {a.name: a for a in make_actions(params.actions)}
    with blas.one_thread(), World(params.world, params.robot) as world:
        for room, run_seed in wandering.rooms(params)[:n_rooms]:
            world.reset(room.objects, room.walls)
            controller = wandering.make_controller("affordance", params, learned, run_seed)
            for _ in range(n_actions):
                sys.stdin.readline()
                controller.decide(world)  # warm: caches, and a clock woken from waiting
                times = []
                for _ in range(repeats):
                    start = time.perf_counter()
                    decision = controller.decide(world)
                    times.append(time.perf_counter() - start)
                answer = {
                    "ms": float(np.median(times)) * 1e3,
                    "min_ms": float(np.min(times)) * 1e3,
                    "requested": decision.requested,
                    "executed": decision.executed,
                }
                print(json.dumps(answer), flush=True)
                sys.stdin.readline()
                # A turn in place is the decision's own action (older revisions have none).
                action = getattr(decision, "turn", None) or actions[decision.executed]
                controller.step(world, action, params.actions.success_fraction)


def start_worker(source: Path, args) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(source))
    command = [sys.executable, str(Path(__file__).resolve()), "--worker", "--params", args.params]
    command += ["--rooms", str(args.rooms), "--actions", str(args.actions)]
    command += ["--repeats", str(args.repeats)]
    return subprocess.Popen(
        command, cwd=ROOT, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )


def ask(process: subprocess.Popen, line: str = "go") -> str:
    process.stdin.write(line + "\n")
    process.stdin.flush()
    return process.stdout.readline()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--against", nargs="*", default=[], help="git revisions to compare")
    ap.add_argument("--rooms", type=int, default=3)
    ap.add_argument("--actions", type=int, default=30)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        worker(args.params, args.rooms, args.actions, args.repeats)
        return
    with tempfile.TemporaryDirectory(prefix="bench_decision_") as tmp:
        sources = {"this tree": ROOT}
        for rev in args.against:
            path = Path(tmp) / rev
            subprocess.run(
                ["git", "worktree", "add", "--detach", "-q", str(path), rev], cwd=ROOT, check=True
            )
            sources[rev] = path
        try:
            times = run(sources, args)
        finally:
            for rev in args.against:
                subprocess.run(
                    ["git", "worktree", "remove", "--force", str(sources[rev])], cwd=ROOT
                )
    report(times, args)


def run(sources: dict[str, Path], args) -> dict[str, np.ndarray]:
    workers = {label: start_worker(path, args) for label, path in sources.items()}
    times = {label: [] for label in workers}
    fastest = {label: [] for label in workers}
    labels = list(workers)
    for state in range(args.rooms * args.actions):
        order = labels if state % 2 == 0 else labels[::-1]
        answers = {label: json.loads(ask(workers[label])) for label in order}
        decided = {(tuple(a["requested"]), a["executed"]) for a in answers.values()}
        if len(decided) != 1:
            raise SystemExit(f"state {state}: the versions decide differently: {answers}")
        for label, answer in answers.items():
            times[label].append(answer["ms"])
            fastest[label].append(answer["min_ms"])
        for label in labels:
            workers[label].stdin.write("act\n")
            workers[label].stdin.flush()
    for process in workers.values():
        process.stdin.close()
        process.wait()
    as_arrays = {label: np.array(t) for label, t in times.items()}
    return as_arrays, {label: np.array(t) for label, t in fastest.items()}


def report(times: tuple[dict[str, np.ndarray], dict[str, np.ndarray]], args) -> None:
    """Per state the median of the repeats (what a decision costs as the machine runs)
    and their minimum (what it costs when nothing slows the machine down)."""
    for title, per_state in zip(("median", "fastest"), times, strict=True):
        n = len(next(iter(per_state.values())))
        print(f"{n} decisions (the same in every version), {title} of {args.repeats} repeats (ms)")
        print(f"{'':<14}{'median':>8}{'mean':>8}{'p95':>8}{'p99':>8}{'max':>8}{'> 30 ms':>9}")
        for label, t in per_state.items():
            print(
                f"{label:<14}{np.median(t):>8.2f}{t.mean():>8.2f}{np.percentile(t, 95):>8.2f}"
                f"{np.percentile(t, 99):>8.2f}{t.max():>8.2f}{(t > 30).mean():>9.1%}"
            )
        mine = per_state["this tree"]
        for label, t in per_state.items():
            if label != "this tree":
                print(f"ratio of means (this tree / {label}): {mine.mean() / t.mean():.2f}")


if __name__ == "__main__":
    main()
