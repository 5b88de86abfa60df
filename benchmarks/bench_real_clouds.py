"""Real scanners' clouds, measured: reading 80,000-point files of each format, `traversa
predict` end to end, levelling a raised tilted scan (noise-free and with 1 cm of noise),
the image's coverage of sparser scans before and after filling their gaps, and the
decisions of seven small trained models (``tests.helpers_scans.small_trained_models``)
on sparser and on levelled scans against the full level scan; and with ``--fill-study``
(only that), notebook 06's real-scan study (``synthetic.real_scan_study``, the deployed
models ``data/models_experienced``) for several raises, tilts, beam steps and noise, with
the one-pixel fill and with ``pointcloud.fill_gaps``'s default. Prints; asserts nothing.

    .venv/bin/python benchmarks/bench_real_clouds.py [--scenes 40]
    .venv/bin/python benchmarks/bench_real_clouds.py --fill-study [--placements 10]
"""

from __future__ import annotations

import argparse
import dataclasses
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

import numpy as np

from traversa.config import load_params
from traversa.experiments import episodes, sim_to_real
from traversa.experiments import real_scans as synthetic
from traversa.experiments.real_scans import FORMATS, RAISE_M, RaisedTiltedScanner
from traversa.learning.models import load_models, save_models
from traversa.perception import scanner
from traversa.perception.clouds import levelling, pointcloud
from traversa.perception.clouds.cloud_formats import read_point_cloud, write_uos
from traversa.perception.tilt import tilt_rotation
from traversa.world.sim import World

# The repository root, for the helpers this benchmark shares with the tests.
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from tests import helpers_scans  # noqa: E402
from tests.helpers_scans import TILTS_DEG  # noqa: E402

PARAMS_YAML = Path(__file__).resolve().parent.parent / "params.yaml"
P = load_params(PARAMS_YAML)
SP = P.scanner


def scene(seed: int):
    return helpers_scans.training_scene(P, seed)


def decisions(models, images):
    return helpers_scans.decisions(models, images, P)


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
    seen = RaisedTiltedScanner(world, RAISE_M, tilt_rotation(5.0, 0.0))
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
            seen = RaisedTiltedScanner(world, RAISE_M, tilt_rotation(pitch, roll))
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
        full, filled, unfilled = helpers_scans.sparse_scan_images(world, P, rows, seeds)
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
        seen = RaisedTiltedScanner(world, RAISE_M, tilt_rotation(pitch, roll))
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


#: (scanner, range noise on) of the fill study: the model's own grid and a SICK's 0.5
#: degree steps at the model's pose, then raised and tilted ones.
FILL_STUDY = (
    (synthetic.RealScanner(0.0), True),
    (synthetic.RealScanner(0.0, step_deg=(0.5, 0.5)), True),
    (synthetic.RealScanner(0.1, 4.0, -3.0, (0.5, 0.5)), True),
    (synthetic.RealScanner(0.1, 4.0, -3.0, (0.5, 0.5)), False),
    (synthetic.RealScanner(0.1, 4.0, -3.0, (0.25, 0.25)), True),
    (synthetic.RealScanner(0.2, 5.0, 0.0, (0.5, 0.5)), True),
)


def fill_study(n_placements: int) -> None:
    """real_scan_study per scanner of FILL_STUDY, read with the one-pixel fill and with
    the default radius: the level scan's hits read as misses and the decisions agreeing
    with the level scan, over every ``100 // n_placements``-th placement (.npy only: every
    format gives the same image)."""
    models = load_models(PARAMS_YAML.parent / "data" / "models_experienced" / "affordances.json")
    placements = sim_to_real.fig6_placements(P) + sim_to_real.office_placements(P)
    indices = list(range(0, len(placements), max(1, len(placements) // n_placements)))
    formats, cloud_image = synthetic.FORMATS, pointcloud.cloud_image
    synthetic.FORMATS = {".npy": formats[".npy"]}
    print(f"real_scan_study, {len(indices)} placements, deployed models; per scanner and fill:")
    print("  raise  pitch  roll  step   noise  radius | empty px before/after fill,"
          " level hits read as miss, agree with level scan")  # fmt: skip
    try:
        for real, noisy in FILL_STUDY:
            reality_profile = P.reality
            if not noisy:
                reality_profile = dataclasses.replace(P.reality, range_noise_std_m=0.0)
            params = dataclasses.replace(P, reality=reality_profile)
            for radius in (1, pointcloud.FILL_RADIUS_PX):
                # read_input calls pointcloud.cloud_image: this radius, for this run only.
                pointcloud.cloud_image = partial(cloud_image, radius_px=radius)
                m = synthetic.real_scan_metrics(
                    synthetic.real_scan_study(params, models, placements, indices, real)
                )
                step = "model" if real.step_deg is None else f"{real.step_deg[0]:g}"
                print(
                    f"  {real.raise_m:5.2f} {real.pitch_deg:6.1f} {real.roll_deg:5.1f}"
                    f" {step:>5} {reality_profile.range_noise_std_m:6.2f} {radius:6d} |"
                    f" {m['empty_px_before_fill_mean']:8.0f} {m['empty_px_after_fill_mean']:8.0f}"
                    f" {m['level_hits_read_as_miss_mean']:7.0f}"
                    f" {m['agreement_with_level_scan']:7.1%}",
                    flush=True,
                )
    finally:
        synthetic.FORMATS, pointcloud.cloud_image = formats, cloud_image


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=40)
    ap.add_argument("--fill-study", action="store_true")
    ap.add_argument("--placements", type=int, default=10)
    args = ap.parse_args()
    if args.fill_study:
        fill_study(args.placements)
        return
    seeds = episodes.episode_seeds(99, args.scenes)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        read_times(folder)
        models = helpers_scans.small_trained_models(P)
        save_models(folder / "models.json", models)
        with World(P.world, P.robot) as world:
            predict_time(world, folder / "models.json", folder)
            levelling_errors(world, seeds)
            sparse_scans(world, models, seeds)
            levelled_decisions(world, models, seeds)


if __name__ == "__main__":
    main()
