"""Benchmark of the scan's cull, side by side in one process: the image's rows and columns
(``scanner.ImageCull``, what ``scanner.scan`` uses) against the caster's generic cone test
of every ray and object (what it used before session 4), alternating, for the full image,
one action's relevant pixels and the union of all seven (a decision that asks them all),
in the first wandering room (40 objects, 26 wall blocks) and in an episode scene (10
objects). Both give the same bits (tests/perception/test_scanner.py). Prints a table; asserts nothing.

    .venv/bin/python benchmarks/bench_scan.py [--repeats 30]
"""

from __future__ import annotations

import argparse
import contextlib
import time
import unittest.mock

import numpy as np

from traversa import blas
from traversa.config import load_params
from traversa.control.controller import RelevantPerception
from traversa.experiments import episodes, experience, wandering
from traversa.perception import scanner
from traversa.world.sim import World


def median_ms(fn, repeats: int, cone: bool) -> float:
    """Median time of ``fn``; with ``cone``, scans get no image cull (the caster's own)."""
    no_cull = unittest.mock.patch.object(scanner, "ImageCull", lambda *a, **k: None)
    times = []
    with no_cull if cone else contextlib.nullcontext():
        for _ in range(repeats):
            start = time.perf_counter()
            fn()
            times.append(time.perf_counter() - start)
    return float(np.median(times)) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--repeats", type=int, default=30)
    args = ap.parse_args()
    params = load_params(args.params)
    sp = params.scanner
    models = experience.load_experienced_models(params)
    pixel_sets = [
        RelevantPerception.for_model(m, sp, params.features).pixels for m in models.models
    ]
    union = np.unique(np.concatenate(pixel_sets))
    room, _ = wandering.rooms(params)[0]
    scene = episodes.sample_scene(np.random.default_rng(0), params.scenes, params.robot)
    print(f"{'scene':<10}{'pixels':<22}{'rays':>8}{'image cull':>12}{'cone':>9}{'ratio':>7}")
    with blas.one_thread(), World(params.world, params.robot) as world:
        for label, objects, walls in (("room", room.objects, room.walls), ("episode", scene, ())):
            world.reset(objects, walls)
            with world.still():
                for what, pixels in (
                    ("full image", None),
                    ("forward's relevant", pixel_sets[0]),
                    ("all seven actions'", union),
                ):
                    fn = lambda p=pixels: scanner.scan(world, sp, pixels=p)  # noqa: E731
                    culled, cone = [], []
                    for _ in range(3):  # alternate in rounds: load hits both alike
                        culled.append(median_ms(fn, args.repeats // 3, cone=False))
                        cone.append(median_ms(fn, args.repeats // 3, cone=True))
                    a, b = np.median(culled), np.median(cone)
                    rays = sp.rows * sp.cols if pixels is None else len(pixels)
                    print(f"{label:<10}{what:<22}{rays:>8}{a:>10.2f}ms{b:>7.2f}ms{a / b:>7.2f}")


if __name__ == "__main__":
    main()
