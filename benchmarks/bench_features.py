"""Feature time per image, each normal estimator side by side in one process: all 35100
features of one image, and the features of a block of grids (a decision's request); and
the plane fit on the same images with ``--unknown`` of their hit pixels unknown (NaN: the
windows' centred moments, the grids' known-pixel shares). Prints a table; asserts nothing.

    .venv/bin/python benchmarks/bench_features.py [--images 20] [--noise 0.01] [--unknown 0.05]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np

from traversa.config import load_params
from traversa.experiments.episodes import sample_scene
from traversa.perception import features, scanner
from traversa.world.sim import World


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--params", default="params.yaml")
    parser.add_argument("--images", type=int, default=20)
    parser.add_argument("--noise", type=float, default=0.01, help="range noise of the scans (m)")
    parser.add_argument(
        "--unknown", type=float, default=0.05, help="share of hit pixels unknown in the third row"
    )
    args = parser.parse_args()
    params = load_params(args.params)
    sp = dataclasses.replace(params.scanner, noise_std_m=args.noise)
    world = World(params.world, params.robot)
    rng = np.random.default_rng(0)
    images = []
    for _ in range(args.images):
        world.reset(sample_scene(rng, params.scenes, params.robot))
        images.append(scanner.scan(world, sp, rng=rng if args.noise > 0 else None))
    world.close()
    layout = features.feature_layout(sp, params.features)
    block = np.array(  # 4 x 6 grids low in the middle: where forward looks
        [r * layout.grid_cols + c for r in range(20, 24) for c in range(12, 18)]
    )
    estimators = {
        "central": dataclasses.replace(params.features, normals="central"),
        "plane (params)": params.features,
    }
    holed = f"plane, {args.unknown:.0%} unknown"
    estimators[holed] = params.features
    times = {(name, kind): [] for name in estimators for kind in ("full", "block")}
    for image in images:  # alternate the estimators image by image: the same machine state
        lost = (rng.random(image.shape) < args.unknown) & ~scanner.miss_mask(image, sp)
        with_unknown = np.where(lost, np.float32(np.nan), image)
        for name, fp in estimators.items():
            seen = with_unknown if name == holed else image
            t = time.perf_counter()
            features.compute_features(seen, sp, fp)
            times[(name, "full")].append(1000 * (time.perf_counter() - t))
            t = time.perf_counter()
            features.compute_features(seen, sp, fp, grids=block)
            times[(name, "block")].append(1000 * (time.perf_counter() - t))
    print(f"{args.images} episode images, {args.noise * 1000:g} mm range noise")
    print(f"{'estimator':<22} {'features of':<22} {'min ms':>7} {'median ms':>9} {'rays':>7}")
    for (name, kind), values in times.items():
        what = "all 900 grids" if kind == "full" else f"{len(block)} grids (a block)"
        rays = (
            sp.rows * sp.cols
            if kind == "full"
            else len(features.pixels_for_grids(block, sp, estimators[name]))
        )
        print(
            f"{name:<22} {what:<22} {min(values):>7.1f} {statistics.median(values):>9.1f} {rays:>7}"
        )


if __name__ == "__main__":
    main()
