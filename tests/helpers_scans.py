"""Helpers the tests and ``benchmarks/bench_real_clouds.py`` share for real scanners'
clouds: training scenes, seven small trained models, sparser scans, their decisions. They
serve checks only, so they live here rather than in the package."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from traversa.config import Params
from traversa.experiments import episodes
from traversa.learning import training
from traversa.learning.models import ModelSet, params_fingerprint
from traversa.perception import features, scanner
from traversa.perception.clouds import pointcloud
from traversa.perception.clouds.inputs import read_input
from traversa.world.scene import ObjectSpec

#: Tilts (pitch, roll in degrees) of the raised scanners the checks level back.
TILTS_DEG = ((5.0, 0.0), (0.0, 5.0), (3.0, -4.0), (-5.0, 2.0))


def training_scene(params: Params, seed: int) -> list[ObjectSpec]:
    """A random scene of the episodes' kind (``episodes.sample_scene``), of ``seed``."""
    return episodes.sample_scene(np.random.default_rng(seed), params.scenes, params.robot)


def decisions(model_set: ModelSet, images, params: Params) -> np.ndarray:
    """(n, actions) bool: the models' afforded actions for each range image."""
    vectors = np.stack(
        [features.compute_features(im, params.scanner, params.features) for im in images]
    )
    return model_set.decisions(vectors) > 0


def small_trained_models(params: Params, n_episodes: int = 100, seed: int = 11) -> ModelSet:
    """Seven linear SVMs of the paper's protocol (``training.run_protocol``), learned on
    ``n_episodes`` simulated episodes with small ReliefF and search settings: models
    that depend on the scan, in a minute rather than a pipeline run."""
    runner = episodes.EpisodeRunner(params)
    try:
        results = [runner.run(int(s)) for s in episodes.episode_seeds(seed, n_episodes)]
    finally:
        runner.close()
    small = dataclasses.replace(
        params.learning,
        n_test=10,
        n_relief=45,
        relieff_neighbors=5,
        candidate_counts=(5, 10, 20, 50, 100),
        spread_seeds=(1, 2),
        curve_sizes=(50,),
    )
    protocol = training.run_protocol(
        np.stack([e.features for e in results]),
        np.stack([e.success for e in results]),
        list(params.actions.names),
        small,
        seed=0,
    )
    return protocol.model_set(params.actions.headings_deg, params_fingerprint(params))


def sparse_scan_images(world, params: Params, rows: int, seeds):
    """Per training scene of ``seeds``: the full scan, and a scan of ``rows`` rows over the
    same span as a cloud projected into the full image with its gaps filled and without."""
    sp = params.scanner
    sparse = dataclasses.replace(sp, rows=rows)
    full, filled, unfilled = [], [], []
    for seed in seeds:
        world.reset(training_scene(params, int(seed)))
        full.append(scanner.scan(world, sp))
        points = scanner.scan_points(scanner.scan(world, sparse), sparse)
        filled.append(pointcloud.cloud_image(points, sp, params.features)[0])
        unfilled.append(pointcloud.project_points(points, sp))
    return full, filled, unfilled


def range_image_of(path: str | Path, params: Params) -> np.ndarray:
    """The range image ``read_input`` makes of a file, without a pose."""
    return read_input(path, params).image
