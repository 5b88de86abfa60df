"""``traversa scene run``: every action tried in one given scene, and with a recording
path its rerun recording (``storage.recording_views.record_episode``)."""

from __future__ import annotations

import numpy as np

from traversa.config import Params
from traversa.experiments.episodes import EpisodeRunner
from traversa.perception import scanner
from traversa.storage import recording_views
from traversa.world.scene import ObjectSpec


def run_scene(
    params: Params,
    objects: list[ObjectSpec],
    record_path: str | None = None,
    where: str = "scene",
) -> list[dict]:
    """Run every action in a given scene; per action its outcome, as ``scene run`` prints.

    With ``record_path``, also writes a rerun recording of the scan and of every action.
    A scene whose objects overlap the robot or each other is refused (SceneError).
    """
    runner = EpisodeRunner(params)
    try:
        runner.refuse_overlaps(objects, where)
        rng = np.random.default_rng(params.episodes.seed)
        image, _ = runner.perceive(objects, rng)
        origin, rotation = runner.world.scanner_pose()
        outcomes = runner.try_actions(objects, record_every=8 if record_path else 0)
    finally:
        runner.close()
    if record_path:
        points = scanner.scan_points(image, params.scanner) @ rotation.T + origin
        recording_views.record_episode(
            record_path,
            objects,
            image,
            points,
            runner.actions,
            outcomes,
            params.robot,
            max_range_m=params.scanner.max_range_m,
        )
    return [
        {
            "name": a.name,
            "heading_deg": a.heading_deg,
            "success": o.success,
            "displacement_m": round(o.progress_m, 4),
            "expected_m": a.expected_m,
        }
        for a, o in zip(runner.actions, outcomes, strict=True)
    ]
