"""What a user hands to ``traversa predict``, turned into the scanner's range image.

A scene file is simulated and scanned; a ``.npy`` range image is checked against the
scanner's geometry; a point cloud (``.ply``, ``.pcd``, or an (N, 3) ``.npy``) is projected
into it. Every problem is an :class:`InputError` naming the file.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from traversa import scanner
from traversa.config import Params


class InputError(ValueError):
    """An input file that cannot be read as a range image; the message names the file."""


def load_range_image(path: str | Path, params: Params) -> np.ndarray:
    """A ``.npy`` range image (rows x cols of the scanner, metres, misses at max range)."""
    path = Path(path)
    return _checked_range_image(path, load_npy_array(path), params)


def load_npy_array(path: Path, what: str = "range image") -> np.ndarray:
    """The one array of a ``.npy`` file, never unpickled."""
    try:
        image = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(f"{path}: not a readable .npy array ({exc})") from None
    if not isinstance(image, np.ndarray):
        raise InputError(f"{path}: holds several arrays; expected one {what}")
    return image


def _checked_range_image(path: Path, image: np.ndarray, params: Params) -> np.ndarray:
    if not np.issubdtype(image.dtype, np.number):
        raise InputError(f"{path}: range image has dtype {image.dtype}, expected numbers")
    try:
        return scanner.check_range_image(image, params.scanner).astype(np.float32)
    except ValueError as exc:
        shape = (params.scanner.rows, params.scanner.cols)
        hint = ", or an (N, 3) point cloud" if image.shape != shape else ""
        raise InputError(f"{path}: {exc}{hint}") from None


def scan_scene_file(path: str | Path, params: Params) -> np.ndarray:
    """Build a scene file's world and scan it, as the robot at the origin sees it."""
    from traversa.episodes import EpisodeRunner
    from traversa.scene import load_scene

    objects = load_scene(path)
    runner = EpisodeRunner(params)
    try:
        image, _ = runner.perceive(objects, np.random.default_rng(params.episodes.seed))
    finally:
        runner.close()
    return image


def range_image_of(path: str | Path, params: Params) -> np.ndarray:
    """The range image of a scene (``.json``), range image (``.npy``, rows x cols) or point
    cloud (``.ply``, ``.pcd``, ``.npy`` (N, 3); scanner frame) file."""
    # Imported here: pointcloud imports InputError from this module.
    from traversa import pointcloud

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".json":
        return scan_scene_file(path, params)
    if suffix == ".npy":
        array = load_npy_array(path, "range image or point cloud")
        if pointcloud.is_cloud_array(array, params.scanner):
            points = pointcloud.points_of_array(array, path)
            return pointcloud.project_points(points, params.scanner)
        return _checked_range_image(path, array, params)
    if suffix in (".ply", ".pcd"):
        return pointcloud.project_points(pointcloud.read_point_cloud(path), params.scanner)
    raise InputError(
        f"{path}: unknown input type {suffix!r}; give a scene .json, a range image .npy,"
        " or a point cloud .ply, .pcd or (N, 3) .npy"
    )
