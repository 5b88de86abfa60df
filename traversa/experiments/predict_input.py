"""What ``traversa predict`` reads: a scene file simulated and scanned (the episodes'
world), any other file read by ``perception.clouds.inputs.read_input``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from traversa.config import Params
from traversa.experiments.episodes import EpisodeRunner
from traversa.perception.clouds.inputs import PredictInput, _check_no_pose, read_input
from traversa.perception.clouds.levelling import ScannerPose
from traversa.world.scene import load_scene


def scan_scene_file(path: str | Path, params: Params) -> np.ndarray:
    """Build a scene file's world and scan it, as the robot at the origin sees it."""
    objects = load_scene(path)
    runner = EpisodeRunner(params)
    try:
        runner.refuse_overlaps(objects, str(path))
        image, _ = runner.perceive(objects, np.random.default_rng(params.episodes.seed))
    finally:
        runner.close()
    return image


def read_predict_input(
    path: str | Path, params: Params, pose: ScannerPose | None = None, level: bool = False
) -> PredictInput:
    """The range image of a scene (``.json``: simulated and scanned), or of any file
    ``read_input`` reads (a range image or a point cloud, with ``pose`` or ``level``)."""
    path = Path(path)
    if path.suffix.lower() == ".json":
        _check_no_pose(path, pose, level)
        return PredictInput(scan_scene_file(path, params))
    return read_input(path, params, pose=pose, level=level)
