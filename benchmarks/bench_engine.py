"""The engine's overhead: an episodes dataset on a 2-process LocalCluster
(``traversa.engine``) against the spawn-process pool traversa used before it (a copy of
that loop is kept here, and only here), alternated, from the same parameters. Prints the
wall times, the ratio and whether the two wrote the same bytes; asserts nothing.

    .venv/bin/python benchmarks/bench_engine.py [--episodes 3000] [--rounds 2] [--params params.yaml]
"""

from __future__ import annotations

import argparse
import dataclasses
import multiprocessing
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from traversa import blas
from traversa.config import load_params
from traversa.experiments import episodes
from traversa.storage import dataset
from traversa.world.robot import make_actions

FILES = ("features.npz", "episodes.parquet", "outcomes.parquet", "meta.json")

# -- the old loop: a spawn pool, each process writing its chunks ---------------------------

_runner = None


def _init_pool_worker(params) -> None:
    global _runner
    blas.one_thread()
    _runner = episodes.make_runner(params)


def _pool_chunk(task) -> int:
    index, ids, seeds, path = task
    _, arrays = episodes._chunk_arrays(_runner, (index, ids, seeds))
    dataset.save_chunk(Path(path), arrays)
    return len(seeds)


def pool_generate(params, out: Path, workers: int) -> None:
    """The dataset as 88a9c6b's ``episodes.generate`` made it, from scratch."""
    ep = params.episodes
    partial = out / "partial"
    partial.mkdir(parents=True)
    seeds = episodes.episode_seeds(ep.seed, ep.n_episodes)
    ids = np.arange(ep.n_episodes)
    tasks = [
        (
            i,
            ids[lo : lo + ep.chunk_size],
            seeds[lo : lo + ep.chunk_size],
            dataset.chunk_path(partial, i),
        )
        for i, lo in enumerate(range(0, ep.n_episodes, ep.chunk_size))
    ]
    context = multiprocessing.get_context("spawn")
    with context.Pool(min(workers, len(tasks)), _init_pool_worker, (params,)) as pool:
        for _ in pool.imap_unordered(_pool_chunk, tasks):
            pass
    chunks = [dataset.load_chunk(dataset.chunk_path(partial, i)) for i in range(len(tasks))]
    actions = make_actions(params.actions)
    dataset.write_final(
        out, params, chunks, [a.name for a in actions], [a.heading_deg for a in actions]
    )
    dataset.remove_partial(partial)


def engine_generate(params, out: Path, workers: int) -> None:
    episodes.generate(params, out_dir=out, workers=workers, progress=False)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--episodes", type=int, default=3000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--rounds", type=int, default=2, help="runs of each, alternated")
    args = parser.parse_args()
    params = load_params(args.params)
    ep = dataclasses.replace(params.episodes, n_episodes=args.episodes)
    params = dataclasses.replace(params, episodes=ep)

    runs = {"spawn pool": pool_generate, "dask engine": engine_generate}
    times = {name: [] for name in runs}
    same = True
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            order = list(runs) if r % 2 == 0 else list(reversed(runs))
            outs = {}
            for name in order:
                out = Path(tmp) / f"{r}-{name.replace(' ', '_')}"
                start = time.perf_counter()
                runs[name](params, out, args.workers)
                times[name].append(time.perf_counter() - start)
                outs[name] = out
                print(f"round {r + 1}: {name:<12} {times[name][-1]:8.1f} s", flush=True)
            a, b = outs.values()
            same &= all((a / f).read_bytes() == (b / f).read_bytes() for f in FILES)
    pool, eng = (statistics.median(times[n]) for n in runs)
    print(
        f"{args.episodes} episodes, chunks of {ep.chunk_size}, {args.workers} workers, "
        f"median of {args.rounds}: spawn pool {pool:.1f} s, dask engine {eng:.1f} s, "
        f"engine/pool {eng / pool:.3f}; same bytes: {same}"
    )


if __name__ == "__main__":
    main()
