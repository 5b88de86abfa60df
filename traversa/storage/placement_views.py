"""Notebook 06's recording: reality-profile placements side by side, each with its scan,
the robot, the object, the models' predictions (arrows) and each action's run."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from traversa.config import RobotParams
from traversa.storage.recording_views import (
    _SCENE_EYE,
    _arrows,
    action_color,
    log_object_poses,
    log_object_shapes,
    log_robot_pose,
    log_robot_shape,
    log_scan,
    log_trajectory,
    log_value_styles,
    make_blueprint,
    rest_states,
)
from traversa.storage.recordings import (
    APPLICATION_ID,
    DEFAULT_MAX_RANGE_M,
    LOG,
    MAX_CLOUD_POINTS,
    OBJECTS,
    PLACEMENT,
    PREDICTIONS,
    TRAJECTORIES,
    VALUES,
    ZERO,
    open_recording,
)
from traversa.world.robot import Action

#: Each run's path is drawn this far above the robot's top: the body at the start pose
#: would hide a run stopped within centimetres of it.
_RUNS_ABOVE_ROBOT_M = 0.02


def placements_blueprint() -> rrb.Blueprint:
    """Notebook 06's layout: the placement, its scan, each model's decision value, the log."""
    return make_blueprint(
        values=VALUES,
        values_name="decision value per action (> 0: afforded)",
        timeline=PLACEMENT,
        eye=_SCENE_EYE,
    )


def placement_root(root: str, k: int) -> str:
    """The subtree of placement ``k`` under ``root`` (its objects, its runs): cleared when
    the next placement begins, so no placement's data shares a timestamp with a Clear."""
    return f"{root}/placement_{k}"


def record_placements(
    path: str | Path,
    results: Sequence,
    clouds: Sequence[np.ndarray],
    actions: Sequence[Action],
    robot_params: RobotParams,
    *,
    ray_m: float = 0.6,
    max_points: int = MAX_CLOUD_POINTS,
    max_range_m: float = DEFAULT_MAX_RANGE_M,
    ids: Sequence[int] | None = None,
) -> Path:
    """Sim-to-real placements (``sim_to_real.PlacementResult``), each under its id (``ids``:
    the experiment's placement numbers, as the notebook prints them; default 0, 1, ...),
    at its id on the PLACEMENT timeline: the objects as scanned (under
    ``placement_root(OBJECTS, id)``, where the scene puts them), the scan, an arrow per
    action in its colour (long where the models afford it, short where they eliminate it;
    labelled with whether the physics agrees), each action's run (thick if it succeeded,
    drawn above the robot's top, so that its body hides no short run; unlabelled, the
    arrows' labels say it), each decision value in the plot, and the log: a line with the
    verdict first, then one per action. A placement's objects and runs are cleared when the
    next one begins."""
    if len(results) != len(clouds):
        raise ValueError(f"got {len(results)} placements but {len(clouds)} clouds")
    ids = list(range(len(results))) if ids is None else [int(i) for i in ids]
    if len(ids) != len(results):
        raise ValueError(f"got {len(results)} placements but {len(ids)} ids")
    names = [a.name for a in actions]
    runs_z_m = robot_params.height_m + _RUNS_ABOVE_ROBOT_M
    with open_recording(
        path, blueprint=placements_blueprint(), application_id=f"{APPLICATION_ID}_sim_to_real"
    ) as rec:
        log_robot_shape(rec, robot_params)
        log_value_styles(rec, VALUES, names, lines=False)
        previous = None
        for k, result, cloud in zip(ids, results, clouds, strict=True):
            rec.reset_time()
            rec.set_time(PLACEMENT, sequence=k)
            if previous is not None:
                rec.log(placement_root(OBJECTS, previous), rr.Clear(recursive=True))
                rec.log(placement_root(TRAJECTORIES, previous), rr.Clear(recursive=True))
            previous = k
            objects_root = placement_root(OBJECTS, k)
            log_object_shapes(rec, result.scan_objects, objects_root, static=False)
            log_object_poses(
                rec, result.scan_objects, rest_states(result.scan_objects), objects_root
            )
            log_robot_pose(rec, (0.0, 0.0, 0.0))
            log_scan(rec, result.image, cloud, max_points, max_range_m)
            lengths, labels, lines, wrong = [], [], [], []
            for a, predicted, truth, value in zip(
                actions, result.predicted, result.truth, result.decisions, strict=True
            ):
                verdict = "right" if predicted == truth else "WRONG"
                lengths.append(ray_m if predicted else 0.3 * ray_m)
                labels.append(f"{a.name}: {verdict}")
                if predicted != truth:
                    wrong.append(a.name)
                lines.append(
                    (
                        f"placement {k} {a.name}: {verdict}: model "
                        f"{'affords' if predicted else 'eliminates'} ({value:+.2f}), "
                        f"physics {'success' if truth else 'failure'}",
                        predicted == truth,
                    )
                )
                rec.log(f"{VALUES}/{a.name}", rr.Scalars(float(value)))
            rec.log(f"{VALUES}/{ZERO}", rr.Scalars(0.0))
            origins, vectors = _arrows(robot_params, [a.heading_deg for a in actions], lengths)
            rec.log(
                PREDICTIONS,
                rr.Arrows3D(
                    origins=origins,
                    vectors=vectors,
                    colors=[action_color(n, i) for i, n in enumerate(names)],
                    labels=labels,
                    radii=0.012,
                ),
            )
            runs_root = placement_root(TRAJECTORIES, k)
            for i, (a, outcome) in enumerate(zip(actions, result.outcomes, strict=True)):
                if len(outcome.trajectory):
                    poses = np.vstack([[0.0, 0.0], outcome.trajectory[:, 1:3]])
                    log_trajectory(
                        rec,
                        a.name,
                        poses,
                        outcome.success,
                        root=runs_root,
                        color=action_color(a.name, i),
                        z_m=runs_z_m,
                        label=False,
                    )
            p = result.placement
            n = len(lines)
            verdict = f"{n - len(wrong)} of {n} right" + (
                f" (wrong: {', '.join(wrong)})" if wrong else ""
            )
            rec.log(
                LOG,
                rr.TextLog(
                    f"placement {k}: {verdict}; {p.kind} at {p.distance_m:.2f} m, "
                    f"{p.bearing_deg:+.0f} deg, {result.world} world, tilt "
                    f"{result.tilt_deg[0]:+.2f}/{result.tilt_deg[1]:+.2f} deg",
                    level=rr.TextLogLevel.WARN if wrong else rr.TextLogLevel.INFO,
                ),
            )
            for text, right in lines:
                level = rr.TextLogLevel.INFO if right else rr.TextLogLevel.WARN
                rec.log(LOG, rr.TextLog(text, level=level))
    return Path(path)
