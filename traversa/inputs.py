"""What a user hands to ``traversa predict``, turned into the scanner's range image.

A scene file is simulated and scanned; a ``.npy`` range image is checked against the
scanner's geometry. Every problem is an :class:`InputError` naming the file.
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
    try:
        image = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(f"{path}: not a readable .npy array ({exc})") from None
    if not isinstance(image, np.ndarray):
        raise InputError(f"{path}: holds several arrays; expected one range image")
    if not np.issubdtype(image.dtype, np.number):
        raise InputError(f"{path}: range image has dtype {image.dtype}, expected numbers")
    try:
        return scanner.check_range_image(image, params.scanner).astype(np.float32)
    except ValueError as exc:
        raise InputError(f"{path}: {exc}") from None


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
    """The range image of a scene (``.json``) or range image (``.npy``) file."""
    suffix = Path(path).suffix.lower()
    if suffix == ".json":
        return scan_scene_file(path, params)
    if suffix == ".npy":
        return load_range_image(path, params)
    raise InputError(
        f"{path}: unknown input type {suffix!r}; give a scene .json or a range image .npy"
    )
