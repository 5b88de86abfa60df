"""What a user hands to ``traversa predict``, turned into the scanner's range image.

A ``.npy`` range image is checked against the scanner's geometry (NaN or a reading at
zero range: unknown; max range: a miss, or a lost echo, unknown, where the floor lies
within range); a point cloud
(``.ply``, ``.pcd``, uos ``.3d``, or an (N, 3) ``.npy``) is moved into the model's scanner
frame and projected into it, its gaps filled. Every problem is an :class:`InputError`
naming the file. (A scene file is simulated and scanned in the experiments layer,
``traversa.experiments.predict_input``.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from traversa.config import Params
from traversa.perception import scanner
from traversa.perception.clouds import cloud_formats, levelling, pointcloud
from traversa.perception.clouds.input_files import InputError, load_npy_array
from traversa.perception.clouds.levelling import ScannerPose
from traversa.perception.clouds.pointcloud import Coverage

#: The scanner poses a cloud may be read from: a robot's scanner between a toy's and a
#: tall mast's height, tilted no more than a servo-pitched mount (``check_pose``).
HEIGHT_RANGE_M = (0.05, 3.0)
TILT_LIMIT_DEG = 30.0
#: Fewer echoes than one line of a 2D scan (a SICK's 181 beams) cannot be a 3D scan.
MIN_CLOUD_POINTS = 181


def check_pose(pose: ScannerPose, where: str) -> None:
    """An InputError unless the pose could be a robot scanner's: finite, its height in
    ``HEIGHT_RANGE_M`` and its pitch and roll within ``TILT_LIMIT_DEG`` (a cloud in
    millimetres levels to a floor hundreds of "metres" below: refused here)."""
    low, high = HEIGHT_RANGE_M
    if not (math.isfinite(pose.height_m) and low <= pose.height_m <= high):
        raise InputError(
            f"{where}: scanner height {pose.height_m:.4g} m is not in [{low}, {high}] m"
            " (a cloud in millimetres? clouds are read in metres)"
        )
    for name, value in (("pitch", pose.pitch_deg), ("roll", pose.roll_deg)):
        if not (math.isfinite(value) and abs(value) <= TILT_LIMIT_DEG):
            raise InputError(
                f"{where}: scanner {name} {value:.4g} deg is not within +-{TILT_LIMIT_DEG:g} deg"
            )


def _checked_range_image(path: Path, image: np.ndarray, params: Params) -> np.ndarray:
    if not np.issubdtype(image.dtype, np.number):
        raise InputError(f"{path}: range image has dtype {image.dtype}, expected numbers")
    try:
        checked = scanner.check_range_image(image, params.scanner).astype(np.float32)
        # A reading at (near) zero range is a scanner's "no echo", as in a cloud: unknown.
        checked[checked < pointcloud.NO_ECHO_RANGE_M] = np.nan
        return scanner.mark_unknown(checked, params.scanner, params.robot.scanner_height_m)
    except ValueError as exc:
        shape = (params.scanner.rows, params.scanner.cols)
        hint = ", or an (N, 3) point cloud" if image.shape != shape else ""
        raise InputError(f"{path}: {exc}{hint}") from None


@dataclass(frozen=True)
class PredictInput:
    """A range image for the models, and for a point cloud how it was made."""

    image: np.ndarray
    coverage: Coverage | None = None
    """Point clouds: the pixels the cloud covered, before and after filling gaps."""
    pose: ScannerPose | None = None
    """Point clouds moved into the model's frame: the scanner pose used (fitted with
    ``level``)."""


def read_input(
    path: str | Path, params: Params, pose: ScannerPose | None = None, level: bool = False
) -> PredictInput:
    """The range image of a range image (``.npy``, rows x cols) or point cloud
    (``.ply``, ``.pcd``, uos ``.3d``, ``.npy`` (N, 3); scanner frame) file.

    A cloud is cleaned of no-echo readings, moved into the model's scanner frame from
    ``pose`` (a real scanner's height and tilt) or, with ``level``, from the floor it
    sees, cleaned of the robot's own body, projected, and its gaps filled
    (``pointcloud.cloud_image``). A pose or ``level`` applies to clouds only.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".npy":
        array = load_npy_array(path, "range image or point cloud")
        if not cloud_formats.is_cloud_array(array, params.scanner):
            _check_no_pose(path, pose, level)
            return PredictInput(_checked_range_image(path, array, params))
        points = cloud_formats.points_of_array(array, path)
    elif suffix in cloud_formats.CLOUD_SUFFIXES:
        points = cloud_formats.read_point_cloud(path)
    else:
        raise InputError(
            f"{path}: unknown input type {suffix!r}; give a scene .json, a range image .npy,"
            " or a point cloud .ply, .pcd, .3d or (N, 3) .npy"
        )
    return _cloud_input(path, points, params, pose, level)


def _check_no_pose(path, pose, level: bool) -> None:
    """A scene is scanned and a range image was taken by the model's own scanner: there is
    no other scanner's pose to undo."""
    if pose is not None or level:
        raise InputError(
            f"{path}: a scanner pose or --level applies to point clouds only,"
            " not to a scene or a range image"
        )


def _cloud_input(path, points, params: Params, pose, level: bool) -> PredictInput:
    if pose is not None:
        check_pose(pose, f"{path}")
    points = pointcloud.drop_no_echo(points, params.scanner)
    if len(points) < MIN_CLOUD_POINTS:
        raise InputError(
            f"{path}: {len(points)} echoes within {params.scanner.max_range_m:g} m; a scan has"
            f" at least {MIN_CLOUD_POINTS} (a cloud in millimetres? clouds are read in metres)"
        )
    if level:
        try:
            pose = levelling.fit_floor(points).pose
        except levelling.LevellingError as exc:
            raise InputError(f"{path}: {exc}") from None
        check_pose(pose, f"{path}: the floor it fits")
    if pose is not None:
        points = levelling.to_model_frame(points, pose, params.robot)
    points = pointcloud.drop_robot_body(points, params.robot)
    image, coverage = pointcloud.cloud_image(
        points, params.scanner, params.features, height_m=params.robot.scanner_height_m
    )
    return PredictInput(image, coverage, pose)
