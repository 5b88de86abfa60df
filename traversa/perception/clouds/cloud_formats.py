"""Point cloud files in and out: PLY, PCD v0.7, the uos ``.3d`` scans of 3DTK, ``.npy``.

Every reader returns (N, 3) float64 points in the scanner frame of ``traversa.perception.scanner``
(x forward, y left, z up, metres); every problem is an :class:`InputError` of one line
naming the file. NaN or infinite points are refused, except in an organized PCD cloud
(HEIGHT > 1), where NaN is PCL's mark of a beam with no return: those are dropped.
"""

from __future__ import annotations

import io
import re
import struct
from pathlib import Path

import lzf
import numpy as np
import pandas as pd
import plyfile

from traversa.config import ScannerParams
from traversa.errors import clip, shorten
from traversa.perception.clouds.input_files import InputError, load_npy_array

#: File suffixes ``read_point_cloud`` reads.
CLOUD_SUFFIXES = (".ply", ".pcd", ".3d", ".npy")

#: A 2-D ``.npy`` array with this many columns or fewer (and at least 3) is a point cloud
#: (x, y, z, then e.g. intensity, colour or a normal); a wider one is a range image.
MAX_CLOUD_COLUMNS = 16

#: More points than any scan we read (a 3D laser scan holds a few million): a header that
#: promises more is refused before anything is allocated.
MAX_CLOUD_POINTS = 20_000_000
#: Farther than any scanner measures, in metres: beyond, a coordinate is damage (and
#: squaring it overflows).
MAX_COORDINATE_M = 1e6
#: More fields than any PCD or PLY cloud has (x y z, normals, colour, intensity, ...).
MAX_FIELDS = 256
#: A uos point line holds a handful of numbers; a longer first line is no uos scan.
MAX_UOS_LINE_BYTES = 4096

_PCD_TYPES = {("F", 4), ("F", 8), *((t, s) for t in "IU" for s in (1, 2, 4, 8))}
_XYZ = ("x", "y", "z")

#: uos (3DTK) coordinates are centimetres, left-handed: x right, y up, z forward.
UOS_CM_PER_M = 100.0
#: The optional first line of a uos file, "<columns> x <rows>" of the scan.
_UOS_HEADER = re.compile(rb"\A[ \t]*\d+ x \d+[ \t]*\r?\n")


# -- reading --------------------------------------------------------------------------


def read_point_cloud(path: str | Path) -> np.ndarray:
    """(N, 3) float64 points of a ``.ply``, ``.pcd``, uos ``.3d`` or ``.npy`` file, in
    the scanner frame; any problem is an InputError naming the file."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in CLOUD_SUFFIXES:
        raise InputError(
            f"{path}: unknown point cloud type {suffix!r}; give a .ply, .pcd, .3d or .npy file"
        )
    if suffix == ".npy":
        return points_of_array(load_npy_array(path, "point cloud"), path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror or exc})") from None
    reader = {".ply": _read_ply, ".pcd": _read_pcd, ".3d": _read_uos}[suffix]
    return _not_empty(path, reader(path, data))


def _not_empty(path, points: np.ndarray) -> np.ndarray:
    if len(points) == 0:
        raise InputError(f"{path}: the cloud has no points")
    return points


def is_cloud_array(array: np.ndarray, params: ScannerParams) -> bool:
    """Whether a ``.npy`` array is a point cloud rather than a range image, by shape: a
    range image is (rows, cols); a cloud has fields x, y, z or 3..MAX_CLOUD_COLUMNS columns."""
    if array.dtype.names is not None:
        return all(name in array.dtype.names for name in _XYZ)
    return (
        array.ndim == 2
        and 3 <= array.shape[1] <= MAX_CLOUD_COLUMNS
        and array.shape != (params.rows, params.cols)
    )


def points_of_array(array: np.ndarray, path: str | Path) -> np.ndarray:
    """(N, 3) float64 points of an (N, >=3) numeric array (x, y, z first) or of a
    structured array with fields x, y, z."""
    if array.dtype.names is not None:
        missing = [name for name in _XYZ if name not in array.dtype.names]
        if missing:
            raise InputError(f"{path}: point cloud has no field {' '.join(missing)}")
        try:
            points = np.stack([array[name].astype(np.float64) for name in _XYZ], axis=-1)
        except (TypeError, ValueError) as exc:
            raise InputError(
                f"{path}: point cloud fields are not numbers ({shorten(str(exc))})"
            ) from None
        return _not_empty(path, _finite(path, points.reshape(-1, 3)))
    if not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)):
        raise InputError(
            f"{path}: point cloud has dtype {clip(str(array.dtype))}, expected real numbers"
        )
    if array.ndim != 2 or not 3 <= array.shape[1] <= MAX_CLOUD_COLUMNS:
        raise InputError(f"{path}: array has shape {array.shape}, expected an (N, 3) point cloud")
    return _not_empty(path, _finite(path, array[:, :3].astype(np.float64)))


def _finite(path, points: np.ndarray) -> np.ndarray:
    """The points, or an InputError: outside an organized cloud NaN has no agreed
    meaning, so a predict input should say what it saw rather than guess it away; and
    no scanner measures MAX_COORDINATE_M away (such a value is a damaged file)."""
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():
        raise InputError(
            f"{path}: {int(bad.sum())} of {len(points)} points have NaN or infinite"
            " coordinates; remove invalid points first"
        )
    far = (np.abs(points) > MAX_COORDINATE_M).any(axis=1)
    if far.any():
        raise InputError(
            f"{path}: {int(far.sum())} of {len(points)} points lie more than"
            f" {MAX_COORDINATE_M:g} m from the scanner; the file is damaged or not in metres"
        )
    return points


def _returns_of_organized(path, points: np.ndarray) -> np.ndarray:
    """The finite points of an organized cloud, whose NaN points are beams without a
    return (PCL's convention); an error if no beam returned at all."""
    finite = np.isfinite(points).all(axis=1)
    if not finite.any():
        raise InputError(
            f"{path}: none of the {len(points)} points of the organized cloud is finite"
        )
    return _finite(path, points[finite])


def _ascii_table(path, body: bytes, n_rows: int | None, n_cols: int | None, what: str):
    """Whitespace-separated numbers, one record a line, as float64 (rows, cols): the first
    n_rows non-blank lines (all if None), each of n_cols values (the first line's count
    if None). pandas' C parser reads them; only if something is off are the lines
    counted one by one, to name the first bad one."""
    try:
        table = pd.read_csv(
            io.BytesIO(body), sep=r"\s+", header=None, nrows=n_rows, dtype=np.float64, engine="c"
        ).to_numpy()
    except pd.errors.EmptyDataError:
        table = np.zeros((0, n_cols or 0))
    except pd.errors.ParserError:
        table = None  # a line with more values than the first: found below
    except ValueError as exc:
        raise InputError(f"{path}: {what} data is not numbers ({shorten(str(exc))})") from None
    expected = n_cols if n_cols is not None else (None if table is None else table.shape[1])
    if table is None or table.shape[1] != expected or np.isnan(table).any():
        _check_line_lengths(path, body, n_rows, expected, what)
    if table is None:
        raise InputError(f"{path}: {what} data could not be parsed")
    if n_rows is not None and len(table) < n_rows:
        raise InputError(f"{path}: truncated: {len(table)} {what} lines, expected {n_rows}")
    return table


def _check_line_end(path, body: bytes, what: str) -> None:
    """Refuse ascii data whose last line has no line end: every writer ends its lines, and
    a file cut inside its last number ("0.0744" cut to "0.0") would read as another
    number, silently."""
    if body.strip() and not body.rstrip(b" \t").endswith(b"\n"):
        raise InputError(f"{path}: truncated: the last {what} line has no line end")


def _check_line_lengths(path, body: bytes, n_rows: int | None, n_cols: int | None, what: str):
    """An InputError naming the first of the (first n_rows) non-blank lines whose number of
    values differs from n_cols (from the first line's if None); nothing if none does."""
    b = np.frombuffer(body, dtype=np.uint8)
    blank = np.isin(b, np.frombuffer(b" \t\r\n", dtype=np.uint8))
    starts = ~blank
    starts[1:] &= blank[:-1]
    line_of_byte = np.cumsum(b == ord("\n")) - (b == ord("\n"))
    counts = np.bincount(line_of_byte[starts], minlength=int(line_of_byte[-1]) + 1 if b.size else 0)
    counts = counts[counts > 0][:n_rows]
    if counts.size == 0:
        return
    expected = int(counts[0]) if n_cols is None else n_cols
    wrong = np.flatnonzero(counts != expected)
    if wrong.size:
        k = int(wrong[0])
        raise InputError(f"{path}: {what} line {k + 1} has {counts[k]} values, expected {expected}")


def _binary_table(path, data: bytes, offset: int, dtype: np.dtype, n: int, what: str):
    """n records of dtype from data at offset, or an InputError if the file is short."""
    need, have = n * dtype.itemsize, len(data) - offset
    if have < need:
        raise InputError(
            f"{path}: truncated: {n} {what} need {need} bytes of data, the file has {have}"
        )
    return np.frombuffer(data, dtype=dtype, count=n, offset=offset)


_PLY_SIZES = {
    **dict.fromkeys(("char", "uchar", "int8", "uint8"), 1),
    **dict.fromkeys(("short", "ushort", "int16", "uint16"), 2),
    **dict.fromkeys(("int", "uint", "int32", "uint32", "float", "float32"), 4),
    **dict.fromkeys(("double", "float64"), 8),
}


def _check_ply_counts(path, data: bytes) -> None:
    """Refuse a PLY header whose element counts need more bytes than the file holds,
    before plyfile allocates the arrays: each ascii value takes at least two bytes (a
    digit and a separator), each binary row its scalars and list lengths. A header that
    cannot be read is left to plyfile to name."""
    end = data.find(b"end_header")
    if end < 0:
        return
    lines = data[:end].decode("ascii", "replace").splitlines()
    ascii = any(line.split()[:2] == ["format", "ascii"] for line in lines)
    newline = data.find(b"\n", end)
    body = len(data) - newline - 1 if newline >= 0 else 0
    if ascii and newline >= 0:
        _check_line_end(path, data[newline + 1 :], "PLY data")
    elements: list[list] = []  # [name, count, minimal bytes a row]
    for line in lines:
        words = line.split()
        if len(words) == 3 and words[0] == "element" and words[2].isdigit():
            elements.append([words[1], int(words[2]), 0])
        elif words[:1] == ["property"] and elements and len(words) >= 3:
            kind = words[2] if words[1] == "list" else words[1]
            elements[-1][2] += 2 if ascii else _PLY_SIZES.get(kind, 1)
    need = 0
    for name, count, row in elements:
        if count > MAX_CLOUD_POINTS:
            raise InputError(
                f"{path}: PLY element {clip(name)} has {count} rows, more than the"
                f" {MAX_CLOUD_POINTS} points of any scan"
            )
        need += count * max(row, 1)
    if need > body + 1:
        raise InputError(
            f"{path}: truncated: the PLY header's elements need at least {need} bytes,"
            f" the file has {body}"
        )


def _read_ply(path: Path, data: bytes) -> np.ndarray:
    """The x, y, z of the ``vertex`` element of a PLY file, read by ``plyfile`` (ascii,
    binary of either byte order, any other elements and properties)."""
    if not data.startswith(b"ply"):
        raise InputError(f"{path}: not a PLY file (it does not start with 'ply')")
    _check_ply_counts(path, data)
    try:
        # From the file, not the bytes: plyfile memory-maps binary data, 100 x faster.
        ply = plyfile.PlyData.read(str(path))
    except plyfile.PlyParseError as exc:
        raise InputError(f"{path}: bad PLY file: {shorten(str(exc), 160)}") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a PLY file (the header is not ASCII text)") from None
    except (ValueError, EOFError, struct.error, OSError) as exc:
        raise InputError(f"{path}: bad PLY file: {shorten(str(exc), 160)}") from None
    try:
        vertex = ply["vertex"]
    except KeyError:
        raise InputError(f"{path}: PLY file has no 'vertex' element") from None
    names = [prop.name for prop in vertex.properties]
    columns = _xyz_columns(path, names, "PLY vertex property")
    for c in columns:
        if isinstance(vertex.properties[c], plyfile.PlyListProperty):
            raise InputError(f"{path}: PLY vertex property {clip(names[c])} is a list")
    points = np.stack([vertex[axis].astype(np.float64) for axis in _XYZ], axis=-1)
    return _finite(path, points.reshape(-1, 3))


def _xyz_columns(path, names: list[str], what: str) -> list[int]:
    missing = [axis for axis in _XYZ if axis not in names]
    if missing:
        raise InputError(f"{path}: no {what} {' '.join(missing)}")
    for axis in _XYZ:
        if names.count(axis) > 1:
            raise InputError(f"{path}: {what} {axis} appears twice")
    return [names.index(axis) for axis in _XYZ]


def _header_text(path, header: bytes, kind: str) -> list[str]:
    try:
        return header.decode("ascii").splitlines()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a {kind} file (the header is not ASCII text)") from None


def _read_pcd(path: Path, data: bytes) -> np.ndarray:
    """The x, y, z of a PCD v0.7 file (DATA ascii, binary or binary_compressed), moved
    into the sensor's frame by undoing its VIEWPOINT (identity when points are in it)."""
    fields = {}
    pos = 0
    while "DATA" not in fields:
        nl = data.find(b"\n", pos)
        if nl < 0:
            raise InputError(f"{path}: PCD header has no DATA line (not a PCD file, or truncated)")
        words = " ".join(_header_text(path, data[pos:nl], "PCD")).split()
        pos = nl + 1
        if not words or words[0].startswith("#"):
            continue
        fields[words[0].upper()] = words[1:]
    names = fields.get("FIELDS")
    if not names:
        raise InputError(f"{path}: PCD header has no FIELDS line")
    k = len(names)
    if k > MAX_FIELDS:
        raise InputError(f"{path}: PCD header has {k} FIELDS, more than any cloud's {MAX_FIELDS}")
    sizes = _pcd_ints(path, fields, "SIZE", k)
    types = fields.get("TYPE", [])
    counts = _pcd_ints(path, fields, "COUNT", k) if "COUNT" in fields else [1] * k
    if len(types) != k:
        raise InputError(f"{path}: PCD TYPE has {len(types)} entries for {k} FIELDS")
    for name, t, s in zip(names, types, sizes, strict=True):
        if (t.upper(), s) not in _PCD_TYPES:
            raise InputError(
                f"{path}: PCD field {clip(name)} has unknown TYPE {shorten(t, 20)} SIZE {s}"
            )
    columns = _xyz_columns(path, names, "PCD field")
    for axis, c in zip(_XYZ, columns, strict=True):
        if counts[c] != 1:
            raise InputError(f"{path}: PCD field {axis} has COUNT {counts[c]}, expected 1")
    width = _pcd_ints(path, fields, "WIDTH", 1)[0] if "WIDTH" in fields else None
    height = _pcd_ints(path, fields, "HEIGHT", 1)[0] if "HEIGHT" in fields else 1
    n = _pcd_ints(path, fields, "POINTS", 1)[0] if "POINTS" in fields else None
    if n is None and width is None:
        raise InputError(f"{path}: PCD header has neither POINTS nor WIDTH")
    n = width * height if n is None else n
    if width is not None and width * height != n:
        raise InputError(f"{path}: PCD WIDTH x HEIGHT = {width * height} but POINTS = {n}")
    if n > MAX_CLOUD_POINTS or sum(counts) > MAX_FIELDS:
        raise InputError(
            f"{path}: PCD header promises {n} points of {sum(counts)} values, more than any"
            f" scan's {MAX_CLOUD_POINTS} of {MAX_FIELDS}"
        )
    mode = fields["DATA"][0].lower() if fields["DATA"] else ""
    dtypes = [np.dtype(f"<{t.lower()}{s}") for t, s in zip(types, sizes, strict=True)]
    if mode == "ascii":
        offsets = np.cumsum([0, *counts])
        _check_line_end(path, data[pos:], "point")
        table = _ascii_table(path, data[pos:], None, int(offsets[-1]), "point")
        if len(table) != n:
            raise InputError(
                f"{path}: {'truncated: ' if len(table) < n else ''}the PCD data holds"
                f" {len(table)} point lines, its header says POINTS {n}"
            )
        points = table[:, [int(offsets[c]) for c in columns]]
    elif mode == "binary":
        dtype = np.dtype(
            [(f"f{j}", dt, (c,)) for j, (dt, c) in enumerate(zip(dtypes, counts, strict=True))]
        )
        records = _binary_table(path, data, pos, dtype, n, "points")
        if len(data) - pos > n * dtype.itemsize:
            raise InputError(
                f"{path}: the PCD data holds {len(data) - pos} bytes, its header's POINTS"
                f" {n} make {n * dtype.itemsize}"
            )
        points = np.stack([records[f"f{c}"][:, 0].astype(np.float64) for c in columns], axis=-1)
    elif mode == "binary_compressed":
        # Struct of arrays: each field's n values (times its COUNT) one after the other.
        field_bytes = [n * d.itemsize * c for d, c in zip(dtypes, counts, strict=True)]
        raw = _lzf_block(path, data, pos, sum(field_bytes))
        starts = np.cumsum([0, *field_bytes])
        points = np.stack(
            [np.frombuffer(raw, dtype=dtypes[c], count=n, offset=int(starts[c])) for c in columns],
            axis=-1,
        ).astype(np.float64)
    else:
        raise InputError(
            f"{path}: unknown PCD DATA {clip(mode)}; expected ascii, binary or binary_compressed"
        )
    points = _undo_viewpoint(path, fields.get("VIEWPOINT"), points)
    return _returns_of_organized(path, points) if height > 1 else _finite(path, points)


#: LZF's densest code, a back reference of 264 bytes in 3: no block expands more.
_LZF_MAX_RATIO = 88


def _lzf_block(path, data: bytes, pos: int, expected: int) -> bytes:
    """The data of a PCD binary_compressed body: uint32 compressed size, uint32
    uncompressed size, then that many bytes of LZF (liblzf, as PCL writes it)."""
    if len(data) - pos < 8:
        raise InputError(f"{path}: truncated: PCD binary_compressed data has no size header")
    compressed, uncompressed = struct.unpack_from("<II", data, pos)
    if uncompressed != expected:
        raise InputError(
            f"{path}: PCD binary_compressed holds {uncompressed} bytes, the header's fields"
            f" and POINTS make {expected}"
        )
    block = data[pos + 8 : pos + 8 + compressed]
    if len(block) < compressed:
        raise InputError(
            f"{path}: truncated: {compressed} bytes of compressed PCD data, the file has"
            f" {len(block)}"
        )
    if len(data) - pos - 8 > compressed:
        raise InputError(
            f"{path}: the PCD data holds {len(data) - pos - 8} bytes after its size header,"
            f" which says {compressed}"
        )
    if expected > _LZF_MAX_RATIO * compressed + 16:
        raise InputError(
            f"{path}: PCD binary_compressed data of {compressed} bytes cannot hold the"
            f" {expected} its header promises (LZF expands at most {_LZF_MAX_RATIO} times)"
        )
    if expected == 0:
        return b""
    try:
        raw = lzf.decompress(block, expected)
    except ValueError:
        raw = None
    if raw is None or len(raw) != expected:
        raise InputError(f"{path}: PCD binary_compressed data is corrupt (LZF does not decode)")
    return raw


def _pcd_ints(path, fields: dict, key: str, k: int) -> list[int]:
    words = fields.get(key, [])
    if len(words) != k or not all(w.isdigit() and len(w) <= 12 for w in words):
        raise InputError(
            f"{path}: PCD {key} must be {k} non-negative integer(s) of at most 12 digits,"
            f" got {clip(words)}"
        )
    return [int(w) for w in words]


def _undo_viewpoint(path, words, points: np.ndarray) -> np.ndarray:
    """Points in the sensor frame: R^T (p - t) for the VIEWPOINT tx ty tz qw qx qy qz."""
    if words is None:
        return points
    try:
        view = np.array(words, dtype=np.float64)
    except ValueError:
        view = np.zeros(0)
    if view.shape != (7,) or not np.isfinite(view).all() or not np.any(view[3:]):
        raise InputError(f"{path}: PCD VIEWPOINT must be 7 numbers tx ty tz qw qx qy qz")
    t, (w, x, y, z) = view[:3], view[3:] / np.linalg.norm(view[3:])
    if not t.any() and abs(w) == 1.0:
        return points
    rotation = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    return (points - t) @ rotation


def _read_uos(path: Path, data: bytes) -> np.ndarray:
    """The points of a uos ``.3d`` scan (3DTK / slam6d, the Osnabrueck Kurt3D scans):
    one point a line, x y z in centimetres in the scanner's left-handed frame (x right,
    y up, z forward), then any extra columns (reflectance, colour), all lines alike;
    an optional first line "<columns> x <rows>" is skipped.

    The ``.pose`` file beside a scan is the robot's pose in the map, where slam6d puts
    the scan; the points themselves stay in the scanner's frame, which is the frame we
    want, so it is not read.
    """
    header = _UOS_HEADER.match(data)
    body = data[header.end() :] if header else data
    _check_uos_shape(path, body)
    _check_line_end(path, body, "point")
    table = _ascii_table(path, body, None, None, "point")
    if len(table) == 0:
        return np.zeros((0, 3))
    if table.shape[1] < 3:
        raise InputError(
            f"{path}: uos points have {table.shape[1]} values a line, expected x y z"
            " (and optional extra columns)"
        )
    x_right, y_up, z_forward = (table[:, k] / UOS_CM_PER_M for k in range(3))
    return _finite(path, np.column_stack([z_forward, -x_right, y_up]))


def _check_uos_shape(path, body: bytes) -> None:
    """Refuse, before parsing, a uos scan whose first line is not a point (3 to
    MAX_CLOUD_COLUMNS numbers) or that has more lines than any scan has points: pandas
    would spend minutes on a line of a million numbers."""
    first = body.lstrip()[: MAX_UOS_LINE_BYTES + 1].split(b"\n", 1)[0]
    if len(first) > MAX_UOS_LINE_BYTES:
        raise InputError(
            f"{path}: uos line 1 is longer than {MAX_UOS_LINE_BYTES} bytes; a point line"
            " holds x y z and a few extra values"
        )
    n_values = len(first.split())
    if first and not 3 <= n_values <= MAX_CLOUD_COLUMNS:
        raise InputError(
            f"{path}: uos points have {n_values} values a line, expected x y z"
            f" (and at most {MAX_CLOUD_COLUMNS - 3} extra columns)"
        )
    if body.count(b"\n") > MAX_CLOUD_POINTS:
        raise InputError(f"{path}: more lines than the {MAX_CLOUD_POINTS} points of any scan")


# -- writing --------------------------------------------------------------------------


def _as_points(points) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must be an (N, 3) array, got shape {pts.shape}")
    return pts


def _ascii_rows(points: np.ndarray) -> bytes:
    """One line per point, at full double precision (repr round-trips exactly)."""
    return "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in points.tolist()).encode()


def write_ply(path: str | Path, points, binary: bool = True) -> None:
    """Write (N, 3) points as a PLY file of double x, y, z (binary little-endian or ascii)."""
    pts = _as_points(points)
    header = (
        "ply\n"
        f"format {'binary_little_endian' if binary else 'ascii'} 1.0\n"
        "comment traversa scanner frame: x forward, y left, z up, metres\n"
        f"element vertex {len(pts)}\n"
        "property double x\nproperty double y\nproperty double z\nend_header\n"
    )
    body = pts.astype("<f8").tobytes() if binary else _ascii_rows(pts)
    Path(path).write_bytes(header.encode() + body)


def write_pcd(
    path: str | Path, points, binary: bool = True, compressed: bool = False, height: int = 1
) -> None:
    """Write (N, 3) points as a PCD v0.7 file of double x, y, z: DATA binary, ascii or
    (``compressed``) binary_compressed, PCL's LZF format. ``height`` > 1 writes an
    organized cloud of N / height columns (NaN points: beams without a return)."""
    pts = _as_points(points)
    if height < 1 or len(pts) % height:
        raise ValueError(f"{len(pts)} points do not make an organized cloud of height {height}")
    mode = "binary_compressed" if compressed else "binary" if binary else "ascii"
    header = (
        "# .PCD v0.7 - Point Cloud Data file format (traversa scanner frame)\n"
        "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\n"
        f"WIDTH {len(pts) // height}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\n"
        f"POINTS {len(pts)}\nDATA {mode}\n"
    )
    if compressed:
        raw = np.ascontiguousarray(pts.T, dtype="<f8").tobytes()  # struct of arrays
        # liblzf needs room to give up on incompressible data: PCL allows 1.5 x + 8.
        block = lzf.compress(raw, len(raw) * 3 // 2 + 8) if raw else b""
        body = struct.pack("<II", len(block), len(raw)) + block
    else:
        body = pts.astype("<f8").tobytes() if binary else _ascii_rows(pts)
    Path(path).write_bytes(header.encode() + body)


def write_uos(path: str | Path, points) -> None:
    """Write (N, 3) scanner-frame points as a uos ``.3d`` scan: x right, y up, z forward,
    centimetres, one point a line at full precision."""
    pts = _as_points(points)
    uos = np.column_stack([-pts[:, 1], pts[:, 2], pts[:, 0]]) * UOS_CM_PER_M
    Path(path).write_bytes(_ascii_rows(uos))
