"""What a user hands to ``traversa predict``, turned into the scanner's range image.

A scene file is simulated and scanned; a ``.npy`` range image is checked against the
scanner's geometry; a point cloud (``.ply``, ``.pcd``, uos ``.3d``, or an (N, 3) ``.npy``)
is moved into the model's scanner frame and projected into it, its gaps filled. Every
problem is an :class:`InputError` naming the file.
"""

from __future__ import annotations

import math
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from traversa.config import Params
from traversa.errors import TraversaError, clip, shorten
from traversa.perception import scanner
from traversa.scans import levelling, pointcloud
from traversa.scans.levelling import ScannerPose
from traversa.scans.pointcloud import Coverage


class InputError(TraversaError):
    """An input file that cannot be read as a range image; the message names the file."""


#: Larger ``.npy`` inputs are no range image or scan (a 20 million point cloud is 480 MB).
MAX_NPY_BYTES = 2**30


def _npy_header(path: Path, f) -> tuple[tuple, bool, np.dtype]:
    """The shape, order and dtype a ``.npy`` header promises, refused unless the file
    holds exactly that many bytes of data after it: read before numpy allocates the
    array (a 1 KB file may promise 10**12 rows)."""
    try:
        version = np.lib.format.read_magic(f)
        # The 2.0 reader reads 3.0 headers too (utf-8 field names, as latin-1: only
        # the sizes are used here).
        reader = (
            np.lib.format.read_array_header_1_0
            if version == (1, 0)
            else np.lib.format.read_array_header_2_0
        )
        if version not in ((1, 0), (2, 0), (3, 0)):
            raise ValueError(f"unknown .npy format version {version}")
        shape, fortran, dtype = reader(f)
    except Exception as exc:  # numpy's header parser raises what its tokenizer does
        raise InputError(f"{path}: not a readable .npy array ({shorten(str(exc))})") from None
    if dtype.hasobject:
        raise InputError(f"{path}: holds Python objects (pickled data is never loaded)")
    need = math.prod(shape) * dtype.itemsize
    have = os.fstat(f.fileno()).st_size - f.tell()
    if need != have:
        raise InputError(
            f"{path}: the .npy header promises {clip(shape)} of {dtype.str} ({need} bytes),"
            f" the file holds {have} bytes of data"
        )
    if need > MAX_NPY_BYTES:
        raise InputError(f"{path}: {need} bytes of data, more than any range image or scan")
    return shape, fortran, dtype


def load_npy_array(path: Path, what: str = "range image") -> np.ndarray:
    """The one array of a ``.npy`` file, never unpickled, its header checked first."""
    try:
        with open(path, "rb") as f:
            if f.read(6) == b"\x93NUMPY":
                f.seek(0)
                _npy_header(path, f)
        image = np.load(path, allow_pickle=False)
    except InputError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(f"{path}: not a readable .npy array ({shorten(str(exc))})") from None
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
    from traversa.experiments.episodes import EpisodeRunner
    from traversa.world.scene import load_scene

    objects = load_scene(path)
    runner = EpisodeRunner(params)
    try:
        runner.refuse_overlaps(objects, str(path))
        image, _ = runner.perceive(objects, np.random.default_rng(params.episodes.seed))
    finally:
        runner.close()
    return image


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
    """The range image of a scene (``.json``), range image (``.npy``, rows x cols) or point
    cloud (``.ply``, ``.pcd``, uos ``.3d``, ``.npy`` (N, 3); scanner frame) file.

    A cloud is cleaned of no-echo readings, moved into the model's scanner frame from
    ``pose`` (a real scanner's height and tilt) or, with ``level``, from the floor it
    sees, cleaned of the robot's own body, projected, and its gaps filled
    (``pointcloud.cloud_image``). A pose or ``level`` applies to clouds only.
    """
    # Imported here: cloud_formats imports InputError from this module.
    from traversa.scans import cloud_formats

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".json":
        _check_no_pose(path, pose, level)
        return PredictInput(scan_scene_file(path, params))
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
    points = pointcloud.drop_no_echo(points, params.scanner)
    if level:
        try:
            pose = levelling.fit_floor(points).pose
        except levelling.LevellingError as exc:
            raise InputError(f"{path}: {exc}") from None
    if pose is not None:
        points = levelling.to_model_frame(points, pose, params.robot)
    points = pointcloud.drop_robot_body(points, params.robot)
    image, coverage = pointcloud.cloud_image(points, params.scanner, params.features)
    return PredictInput(image, coverage, pose)


def range_image_of(path: str | Path, params: Params) -> np.ndarray:
    """The range image ``read_input`` makes of a file, without a pose."""
    return read_input(path, params).image
