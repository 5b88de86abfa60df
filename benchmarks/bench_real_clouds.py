"""Real scanners' clouds, measured: reading 80,000-point files of each format, `traversa
predict` end to end, levelling a raised tilted scan (noise-free and with 1 cm of noise),
the image's coverage of sparser scans before and after filling their gaps, and the
decisions of seven small trained models (``traversa.scans.synthetic.small_trained_models``)
on sparser and on levelled scans against the full level scan. Prints; asserts nothing.

    .venv/bin/python benchmarks/bench_real_clouds.py [--scenes 40]
"""

from __future__ import annotations

import argparse
import dataclasses
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from traversa.config import load_params
from traversa.experiments import episodes, reality
from traversa.learning.models import save_models
from traversa.perception import scanner
from traversa.scans import levelling, pointcloud, synthetic
from traversa.scans.cloud_formats import read_point_cloud, write_uos
from traversa.scans.synthetic import FORMATS, RAISE_M, TILTS_DEG, RaisedTiltedScanner
from traversa.world.sim import World

PARAMS_YAML = Path(__file__).resolve().parent.parent / "params.yaml"
P = load_params(PARAMS_YAML)
SP = P.scanner


def scene(seed: int):
    return synthetic.training_scene(P, seed)


def decisions(models, images):
    return synthetic.decisions(models, images, P)


def best_of(fn, repeats: int = 5) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def read_times(folder: Path) -> None:
    points = np.random.default_rng(0).uniform([0.1, -3.0, -0.42], [4.0, 3.0, 1.0], (80_000, 3))
    print("reading 80,000 points (best of 5)")
    for label, (name, write) in FORMATS.items():
        if label == ".npy":
            continue  # not a file format to parse
        path = folder / name
        write(path, points)
        print(f"  {label:<24}{best_of(lambda p=path: read_point_cloud(p)) * 1e3:>8.1f} ms")


def predict_time(world, models_path: Path, folder: Path) -> None:
    seen = RaisedTiltedScanner(world, RAISE_M, reality.tilt_rotation(5.0, 0.0))
    world.reset(scene(5))
    points = scanner.scan_points(scanner.scan(seen, SP), SP)
    path = folder / "scan.3d"
    write_uos(path, points)
    command = [sys.executable, "-m", "traversa.cli", "predict", str(path)]
    command += ["--params", str(PARAMS_YAML), "--models", str(models_path), "--level"]
    elapsed = best_of(
        lambda: subprocess.run(command, check=True, capture_output=True, cwd=folder), 3
    )
    print(f"traversa predict --level, a {len(points)}-point .3d, seven models: {elapsed:.2f} s")


def levelling_errors(world, seeds) -> None:
    print(f"levelling a scanner {RAISE_M * 100:.0f} cm higher, tilted: max |error| over scenes")
    for noise in (0.0, 0.01):
        sp = dataclasses.replace(SP, noise_std_m=noise)
        errors = []
        for k, seed in enumerate(seeds):
            pitch, roll = TILTS_DEG[k % len(TILTS_DEG)]
            world.reset(scene(int(seed)))
            seen = RaisedTiltedScanner(world, RAISE_M, reality.tilt_rotation(pitch, roll))
            image = scanner.scan(seen, sp, rng=np.random.default_rng(k))
            pose = levelling.fit_floor(scanner.scan_points(image, sp)).pose
            height = P.robot.scanner_height_m + RAISE_M
            errors.append((pose.height_m - height, pose.pitch_deg - pitch, pose.roll_deg - roll))
        h, p, r = np.abs(errors).max(axis=0)
        print(
            f"  noise {noise * 100:.0f} cm: height {h * 1e3:.3f} mm, pitch {p:.4f} deg, roll {r:.4f} deg"
        )


def sparse_scans(world, models, seeds) -> None:
    print("sparser scans over the same span (full: 360 rows x 360 columns)")
    for rows in (331, 226):
        full, filled, unfilled = synthetic.sparse_scan_images(world, P, rows, seeds)
        hit = ~scanner.miss_mask(np.stack(full), SP)
        empty_before = scanner.miss_mask(np.stack(unfilled), SP)[hit].mean()
        empty_after = scanner.miss_mask(np.stack(filled), SP)[hit].mean()
        reference = decisions(models, full)
        agree = (decisions(models, filled) == reference).mean()
        agree_unfilled = (decisions(models, unfilled) == reference).mean()
        print(
            f"  {rows} rows: hit pixels empty {empty_before:.1%} -> {empty_after:.1%} filled;"
            f" decisions agree {agree:.1%} filled, {agree_unfilled:.1%} unfilled"
            f" ({reference.size} decisions, {(~reference).mean():.0%} not afforded)"
        )


def levelled_decisions(world, models, seeds) -> None:
    noisy = dataclasses.replace(SP, noise_std_m=0.01)
    full, levelled = [], []
    for k, seed in enumerate(seeds):
        pitch, roll = TILTS_DEG[k % len(TILTS_DEG)]
        world.reset(scene(int(seed)))
        full.append(scanner.scan(world, SP))
        seen = RaisedTiltedScanner(world, RAISE_M, reality.tilt_rotation(pitch, roll))
        points = pointcloud.drop_no_echo(
            scanner.scan_points(scanner.scan(seen, noisy, rng=np.random.default_rng(k)), SP), SP
        )
        moved = levelling.to_model_frame(points, levelling.fit_floor(points).pose, P.robot)
        levelled.append(
            pointcloud.cloud_image(pointcloud.drop_robot_body(moved, P.robot), SP, P.features)[0]
        )
    agree = (decisions(models, levelled) == decisions(models, full)).mean()
    print(
        f"raised, tilted, 1 cm noise, levelled and filled: decisions agree {agree:.1%} with the level scan"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=40)
    args = ap.parse_args()
    seeds = episodes.episode_seeds(99, args.scenes)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        read_times(folder)
        models = synthetic.small_trained_models(P)
        save_models(folder / "models.json", models)
        with World(P.world, P.robot) as world:
            predict_time(world, folder / "models.json", folder)
            levelling_errors(world, seeds)
            sparse_scans(world, models, seeds)
            levelled_decisions(world, models, seeds)


if __name__ == "__main__":
    main()
