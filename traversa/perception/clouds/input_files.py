"""The one-line error of an input file that cannot be read, and the ``.npy`` loader that
both the range-image and the point-cloud readers use (so that neither imports the other's
module for them)."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from traversa.errors import TraversaError


class InputError(TraversaError):
    """An input file that cannot be read as a range image; the message names the file."""


def load_npy_array(path: Path, what: str = "range image") -> np.ndarray:
    """The one array of a ``.npy`` file, never unpickled."""
    try:
        image = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(f"{path}: not a readable .npy array ({exc})") from None
    if not isinstance(image, np.ndarray):
        raise InputError(f"{path}: holds several arrays; expected one {what}")
    return image
