"""A cloud onto the range image: ``pointcloud.project_points`` of a full scan's 129,600
points (about 4 ms on one core) and ``pointcloud.cloud_image`` (projection and gap
filling) of 80,000 random points (about 50 ms). The best of a few runs each; prints,
asserts nothing (times belong here, not in the tests).

    .venv/bin/python benchmarks/bench_projection.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from traversa.config import load_params
from traversa.perception import scanner
from traversa.perception.clouds import pointcloud


def best_of(repeats: int, f, *args) -> float:
    """The shortest of ``repeats`` timed calls of ``f(*args)``, in seconds."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        f(*args)
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    params = load_params(args.params)
    sp = params.scanner
    full = scanner.scan_points(np.full((sp.rows, sp.cols), 2.0), sp)
    cloud = np.random.default_rng(0).uniform([0.1, -3.0, -0.42], [4.0, 3.0, 1.0], (80_000, 3))
    rows = [
        (
            f"project_points, {len(full):,} points",
            best_of(args.repeats, pointcloud.project_points, full, sp),
        ),
        (
            f"cloud_image, {len(cloud):,} points",
            best_of(args.repeats, pointcloud.cloud_image, cloud, sp, params.features),
        ),
    ]
    print(f"{'what':<36} {'best ms':>8}")
    for what, seconds in rows:
        print(f"{what:<36} {seconds * 1e3:>8.1f}")


if __name__ == "__main__":
    main()
