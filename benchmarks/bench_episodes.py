"""Benchmark of the foundation: scan, subset scan, features, episode throughput with 1
and 2 workers, dataset size and peak memory. Prints a table; asserts nothing.

    .venv/bin/python benchmarks/bench_episodes.py [--episodes 100] [--params params.yaml]
"""

from __future__ import annotations

import argparse
import dataclasses
import resource
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from traversa.config import load_params
from traversa.experiments.episodes import EpisodeRunner, episode_seeds, generate, sample_scene
from traversa.perception import features, scanner


def best_ms(fn, repeat: int) -> tuple[float, float]:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1000)
    return min(times), statistics.median(times)


def folder_mb(path: Path) -> float:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file()) / 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--repeat", type=int, default=10)
    args = parser.parse_args()
    params = load_params(args.params)

    runner = EpisodeRunner(params)
    rng = np.random.default_rng(0)
    objects = sample_scene(rng, params.scenes, params.robot)
    runner.world.reset(objects)
    sp, fp = params.scanner, params.features
    image = scanner.scan(runner.world, sp, rng=rng)
    n_pixels = sp.rows * sp.cols
    subset = np.sort(np.random.default_rng(1).choice(n_pixels, n_pixels // 10, replace=False))
    rows = []
    rows.append(
        (
            "full scan",
            *best_ms(lambda: scanner.scan(runner.world, sp, rng=rng), args.repeat),
            f"{n_pixels} rays",
        )
    )
    rows.append(
        (
            "scan of a 10% pixel subset",
            *best_ms(lambda: scanner.scan(runner.world, sp, pixels=subset, rng=rng), args.repeat),
            f"{len(subset)} rays",
        )
    )
    rows.append(
        (
            "features (all grids)",
            *best_ms(lambda: features.compute_features(image, sp, fp), args.repeat),
            "",
        )
    )
    rows.append(
        (
            "actions of one episode",
            *best_ms(lambda: runner.try_actions(objects), max(3, args.repeat // 3)),
            f"{len(runner.actions)} actions",
        )
    )
    rows.append(
        (
            "one whole episode",
            *best_ms(lambda: runner.run(int(episode_seeds(1, 1)[0])), max(3, args.repeat // 3)),
            "",
        )
    )
    runner.close()

    throughput = {}
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            p = dataclasses.replace(
                params, episodes=dataclasses.replace(params.episodes, n_episodes=args.episodes)
            )
            out = Path(tmp) / f"w{workers}"
            t = time.perf_counter()
            generate(p, out_dir=out, workers=workers, progress=False)
            elapsed = time.perf_counter() - t
            throughput[workers] = args.episodes / elapsed
            size_mb = folder_mb(out)
        same = all(
            (Path(tmp) / "w1" / f).read_bytes() == (Path(tmp) / "w2" / f).read_bytes()
            for f in ("features.npz", "outcomes.parquet", "episodes.parquet", "meta.json")
        )

    print(f"{'measure':<30} {'best':>10} {'median':>10}  note")
    for name, best, median, note in rows:
        print(f"{name:<30} {best:>8.1f}ms {median:>8.1f}ms  {note}")
    for workers, eps in throughput.items():
        print(
            f"{f'episodes/s, {workers} worker(s)':<30} {eps:>10.2f} {'':>10}  {args.episodes} episodes"
        )
    print(f"{'2 vs 1 worker speed-up':<30} {throughput[2] / throughput[1]:>10.2f}")
    est = params.episodes.n_episodes / throughput[2] / 60
    print(
        f"{'paper scale (2 workers), est.':<30} {est:>9.1f}m {'':>10}  {params.episodes.n_episodes} episodes"
    )
    print(f"{'dataset MB per 1000 episodes':<30} {size_mb / args.episodes * 1000:>10.1f}")
    print(f"{'1 and 2 workers same bytes':<30} {str(same):>10}")
    self_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    child_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f"{'peak RSS, main process':<30} {self_mb:>8.0f}MB")
    print(f"{'peak RSS, largest worker':<30} {child_mb:>8.0f}MB")


if __name__ == "__main__":
    main()
