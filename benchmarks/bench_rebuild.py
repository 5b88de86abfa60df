"""The world's rebuild without pybullet's software renderer, side by side in one process:
a World as traversa makes it (the TinyRenderer plugin unloaded) against one that keeps
it, alternating, on the same episodes (each episode rebuilds its scene
once per action) and on the first wandering room's rebuild (40 objects, 26 wall blocks).
Prints a table and whether both gave the same bits; asserts nothing.

    .venv/bin/python benchmarks/bench_rebuild.py [--episodes 40] [--rounds 3]
"""

from __future__ import annotations

import argparse
import statistics
import time
import unittest.mock

import numpy as np

from traversa import blas
from traversa.config import load_params
from traversa.experiments import episodes, wandering
from traversa.world import sim


def runner(params, rendering: bool):
    """An episode runner; with ``rendering``, its World keeps pybullet's renderer."""
    if not rendering:
        return episodes.make_runner(params)
    with unittest.mock.patch.object(sim, "_drop_renderer", lambda client: None):
        return episodes.make_runner(params)


def run_episodes(r, seeds) -> tuple[float, list]:
    start = time.perf_counter()
    results = [r.run(int(s)) for s in seeds]
    return (time.perf_counter() - start) / len(seeds), results


def rebuild_ms(world, room, repeats: int = 20) -> float:
    start = time.perf_counter()
    for _ in range(repeats):
        world.reset(room.objects, room.walls)
    return (time.perf_counter() - start) / repeats * 1000


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--params", default="params.yaml")
    args = ap.parse_args()
    blas.one_thread()
    params = load_params(args.params)
    seeds = episodes.episode_seeds(params.episodes.seed, args.episodes)
    room, _ = next(iter(wandering.rooms(params)))
    runners = {"without renderer (traversa)": runner(params, False)}
    runners["with renderer (pybullet default)"] = runner(params, True)
    times = {k: [] for k in runners}
    rooms = {k: [] for k in runners}
    same = True
    for _ in range(args.rounds):
        outcomes = []
        for name, r in runners.items():
            seconds, results = run_episodes(r, seeds)
            times[name].append(seconds * 1000)
            rooms[name].append(rebuild_ms(r.world, room))
            outcomes.append(
                [(res.features, res.success, res.progress_m, res.steps) for res in results]
            )
        for a, b in zip(*outcomes, strict=True):
            same &= all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    print(f"{args.episodes} episodes x {args.rounds} rounds, alternating; medians")
    print(f"{'world':34s} {'ms/episode':>11s} {'room rebuild ms':>16s}")
    for name in runners:
        print(
            f"{name:34s} {statistics.median(times[name]):11.1f} "
            f"{statistics.median(rooms[name]):16.1f}"
        )
    base, other = (statistics.median(t) for t in times.values())
    print(f"episode time without / with the renderer: {base / other:.2f}; same bits: {same}")
    for r in runners.values():
        r.close()


if __name__ == "__main__":
    main()
