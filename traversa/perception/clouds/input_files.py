"""The one-line error of an input file that cannot be read, and the ``.npy`` loader that
both the range-image and the point-cloud readers use (so that neither imports the other's
module for them)."""

from __future__ import annotations

import math
import os
import zipfile
from pathlib import Path

import numpy as np

from traversa.errors import TraversaError, clip, shorten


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
