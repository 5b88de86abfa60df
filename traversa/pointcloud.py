"""Point clouds to and from the pitching scanner's range image, and the files they come in.

``project_points`` inverts ``scanner.scan_points``; ``read_point_cloud`` reads ``.ply``,
``.pcd`` and ``.npy`` clouds; ``write_ply`` and ``write_pcd`` export a (simulated) scan.

Frame and conventions: points are in the scanner frame of ``traversa.scanner`` (x forward,
y left, z up, origin at the optical centre, metres). A point's range is r = |p|, its pitch
p = atan2(z, x) and its fan angle a = atan2(y, hypot(x, z)) (= asin(y / r), but exact near
+-90 degrees): for the beam (cos a cos p, sin a, cos a sin p) these give back a and p
whenever cos a > 0, which holds for every pixel centre. Row i covers the continuous index
u = rows * (1 - p / pitch_deg) / 2 in [i, i + 1), column j likewise with
v = cols * (1 - a / (fan_deg / 2)) / 2, so the pixel whose centre angles are nearest is
(floor u, floor v); the image's outer edges are closed (u = rows goes to the last row).

Choices: points with x <= 0 are dropped. Every beam has x = cos a cos p > 0 (|p| <=
pitch_deg < 90 degrees and |a| < 90 degrees at the pixel centres), so such a point is
behind the scanner (|p| >= 90 degrees, outside the span anyway) or on the pitch axis, where
its pitch is undefined. Also dropped: points outside the angular span, at r = 0, beyond
max_range_m, or not finite. Where several points fall in one pixel the nearest wins (the
laser reports its first return); pixels with no point read max_range_m, a miss, as do
points within float32 rounding of max_range_m.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from traversa.config import ScannerParams
from traversa.inputs import InputError, load_npy_array

#: A 2-D ``.npy`` array with this many columns or fewer (and at least 3) is a point cloud
#: (x, y, z, then e.g. intensity, colour or a normal); a wider one is a range image.
MAX_CLOUD_COLUMNS = 16

_PLY_TYPES = {
    "char": "i1",
    "int8": "i1",
    "uchar": "u1",
    "uint8": "u1",
    "short": "i2",
    "int16": "i2",
    "ushort": "u2",
    "uint16": "u2",
    "int": "i4",
    "int32": "i4",
    "uint": "u4",
    "uint32": "u4",
    "float": "f4",
    "float32": "f4",
    "double": "f8",
    "float64": "f8",
}
_PLY_FORMATS = {"ascii": None, "binary_little_endian": "<", "binary_big_endian": ">"}
_PCD_TYPES = {("F", 4), ("F", 8), *((t, s) for t in "IU" for s in (1, 2, 4, 8))}
_XYZ = ("x", "y", "z")


# -- projection -----------------------------------------------------------------------


def project_points(points, params: ScannerParams) -> np.ndarray:
    """The (rows, cols) float32 range image the scanner would read off these (N, 3)
    scanner-frame points: the nearest point per pixel, misses at max_range_m."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must be an (N, 3) array, got shape {pts.shape}")
    x, y, z = pts[:, 0], pts[:, 1], pts[:, 2]
    r = np.sqrt(x * x + y * y + z * z)
    keep = (x > 0) & (r > 0) & (r <= params.max_range_m)  # NaN compares False: dropped
    if not keep.all():
        x, y, z, r = x[keep], y[keep], z[keep], r[keep]
    pitch = np.arctan2(z, x)
    fan = np.arctan2(y, np.hypot(x, z))
    u = params.rows * 0.5 * (1.0 - pitch / np.radians(params.pitch_deg))
    v = params.cols * 0.5 * (1.0 - fan / np.radians(params.fan_deg / 2.0))
    inside = (u >= 0) & (u <= params.rows) & (v >= 0) & (v <= params.cols)
    rows = np.minimum(u[inside].astype(np.intp), params.rows - 1)  # floor: u >= 0
    cols = np.minimum(v[inside].astype(np.intp), params.cols - 1)
    image = np.full(params.rows * params.cols, np.inf)
    np.minimum.at(image, rows * params.cols + cols, r[inside])
    np.minimum(image, params.max_range_m, out=image)  # empty pixels: misses
    return image.reshape(params.rows, params.cols).astype(np.float32)


# -- reading --------------------------------------------------------------------------


def read_point_cloud(path: str | Path) -> np.ndarray:
    """(N, 3) float64 points of a ``.ply``, ``.pcd`` or ``.npy`` file, in the scanner
    frame; any problem is an InputError naming the file."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".npy":
        return points_of_array(load_npy_array(path, "point cloud"), path)
    if suffix not in (".ply", ".pcd"):
        raise InputError(
            f"{path}: unknown point cloud type {suffix!r}; give a .ply, .pcd or .npy file"
        )
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror or exc})") from None
    points = _read_ply(path, data) if suffix == ".ply" else _read_pcd(path, data)
    return _finite(path, points)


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
            raise InputError(f"{path}: point cloud fields are not numbers ({exc})") from None
        return _finite(path, points.reshape(-1, 3))
    if not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)):
        raise InputError(f"{path}: point cloud has dtype {array.dtype}, expected real numbers")
    if array.ndim != 2 or not 3 <= array.shape[1] <= MAX_CLOUD_COLUMNS:
        raise InputError(f"{path}: array has shape {array.shape}, expected an (N, 3) point cloud")
    return _finite(path, array[:, :3].astype(np.float64))


def _finite(path, points: np.ndarray) -> np.ndarray:
    """The points, or an InputError: NaN is how many tools mark a missing return, but a
    predict input should say what it saw, so such points are not guessed away here."""
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():
        raise InputError(
            f"{path}: {int(bad.sum())} of {len(points)} points have NaN or infinite"
            " coordinates; remove invalid points first"
        )
    return points


def _ascii_table(path, body: bytes, n_rows: int, n_cols: int, what: str) -> np.ndarray:
    """The first n_rows non-blank lines of n_cols numbers each, as float64 (n_rows, n_cols)."""
    rows = [words for words in map(bytes.split, body.splitlines()) if words][:n_rows]
    if len(rows) < n_rows:
        raise InputError(f"{path}: truncated: {len(rows)} {what} lines, expected {n_rows}")
    for k, words in enumerate(rows):
        if len(words) != n_cols:
            raise InputError(
                f"{path}: {what} line {k + 1} has {len(words)} values, expected {n_cols}"
            )
    try:
        values = np.array([word for words in rows for word in words], dtype=np.float64)
    except ValueError as exc:
        raise InputError(f"{path}: {what} data is not numbers ({exc})") from None
    return values.reshape(n_rows, n_cols)


def _binary_table(path, data: bytes, offset: int, dtype: np.dtype, n: int, what: str):
    """n records of dtype from data at offset, or an InputError if the file is short."""
    need, have = n * dtype.itemsize, len(data) - offset
    if have < need:
        raise InputError(
            f"{path}: truncated: {n} {what} need {need} bytes of data, the file has {have}"
        )
    return np.frombuffer(data, dtype=dtype, count=n, offset=offset)


def _header_text(path, header: bytes, kind: str) -> list[str]:
    try:
        return header.decode("ascii").splitlines()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a {kind} file (the header is not ASCII text)") from None


def _read_ply(path: Path, data: bytes) -> np.ndarray:
    """The x, y, z of the first element, ``vertex``, of an ascii or binary PLY file."""
    if not data.startswith(b"ply"):
        raise InputError(f"{path}: not a PLY file (it does not start with 'ply')")
    end = re.search(rb"^end_header[ \t]*\r?\n", data, re.MULTILINE)
    if end is None:
        raise InputError(f"{path}: PLY header has no end_header line (truncated?)")
    lines = _header_text(path, data[: end.start()], "PLY")
    fmt = None
    elements: list[tuple[str, int, list]] = []
    for line in lines[1:]:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) == 3:
            if words[1] not in _PLY_FORMATS:
                raise InputError(f"{path}: unknown PLY format {words[1]!r}")
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3 and words[2].isdigit():
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property" and elements and len(words) >= 3:
            elements[-1][2].append(words[1:])
        else:
            raise InputError(f"{path}: bad PLY header line {line.strip()!r}")
    if fmt is None:
        raise InputError(f"{path}: PLY header has no format line")
    if not elements or elements[0][0] != "vertex":
        first = elements[0][0] if elements else "none"
        raise InputError(f"{path}: the first PLY element must be 'vertex', got {first!r}")
    _, n, props = elements[0]
    names = []
    for prop in props:
        if prop[0] == "list":
            raise InputError(f"{path}: PLY vertex property {prop[-1]!r} is a list")
        if len(prop) != 2 or prop[0] not in _PLY_TYPES:
            raise InputError(f"{path}: bad PLY vertex property {' '.join(prop)!r}")
        names.append(prop[1])
    columns = _xyz_columns(path, names, "PLY vertex property")
    body = data[end.end() :]
    if fmt == "ascii":
        table = _ascii_table(path, body, n, len(props), "vertex")
        return table[:, columns]
    endian = _PLY_FORMATS[fmt]
    dtype = np.dtype([(f"p{k}", endian + _PLY_TYPES[t]) for k, (t, _) in enumerate(props)])
    records = _binary_table(path, body, 0, dtype, n, "vertices")
    return np.stack([records[f"p{k}"].astype(np.float64) for k in columns], axis=-1)


def _xyz_columns(path, names: list[str], what: str) -> list[int]:
    missing = [axis for axis in _XYZ if axis not in names]
    if missing:
        raise InputError(f"{path}: no {what} {' '.join(missing)}")
    for axis in _XYZ:
        if names.count(axis) > 1:
            raise InputError(f"{path}: {what} {axis} appears twice")
    return [names.index(axis) for axis in _XYZ]


def _read_pcd(path: Path, data: bytes) -> np.ndarray:
    """The x, y, z of a PCD v0.7 file (DATA ascii or binary), moved into the sensor's
    frame by undoing its VIEWPOINT (the sensor pose; identity when points are in it)."""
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
    sizes = _pcd_ints(path, fields, "SIZE", k)
    types = fields.get("TYPE", [])
    counts = _pcd_ints(path, fields, "COUNT", k) if "COUNT" in fields else [1] * k
    if len(types) != k:
        raise InputError(f"{path}: PCD TYPE has {len(types)} entries for {k} FIELDS")
    for name, t, s in zip(names, types, sizes, strict=True):
        if (t.upper(), s) not in _PCD_TYPES:
            raise InputError(f"{path}: PCD field {name!r} has unknown TYPE {t} SIZE {s}")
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
    mode = fields["DATA"][0].lower() if fields["DATA"] else ""
    if mode == "ascii":
        offsets = np.cumsum([0, *counts])
        table = _ascii_table(path, data[pos:], n, int(offsets[-1]), "point")
        points = table[:, [int(offsets[c]) for c in columns]]
    elif mode == "binary":
        dtype = np.dtype(
            [
                (f"f{j}", f"<{t.lower()}{s}", (c,))
                for j, (t, s, c) in enumerate(zip(types, sizes, counts, strict=True))
            ]
        )
        records = _binary_table(path, data, pos, dtype, n, "points")
        points = np.stack([records[f"f{c}"][:, 0].astype(np.float64) for c in columns], axis=-1)
    elif mode == "binary_compressed":
        raise InputError(
            f"{path}: PCD DATA binary_compressed is not supported; save it as binary or ascii"
            " (e.g. pcl_convert_pcd_ascii_binary in.pcd out.pcd 1)"
        )
    else:
        raise InputError(f"{path}: unknown PCD DATA {mode!r}; expected ascii or binary")
    return _undo_viewpoint(path, fields.get("VIEWPOINT"), points)


def _pcd_ints(path, fields: dict, key: str, k: int) -> list[int]:
    words = fields.get(key, [])
    if len(words) != k or not all(w.isdigit() for w in words):
        raise InputError(f"{path}: PCD {key} must be {k} non-negative integer(s), got {words}")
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


def write_pcd(path: str | Path, points, binary: bool = True) -> None:
    """Write (N, 3) points as a PCD v0.7 file of double x, y, z (DATA binary or ascii)."""
    pts = _as_points(points)
    header = (
        "# .PCD v0.7 - Point Cloud Data file format (traversa scanner frame)\n"
        "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\n"
        f"WIDTH {len(pts)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(pts)}\n"
        f"DATA {'binary' if binary else 'ascii'}\n"
    )
    body = pts.astype("<f8").tobytes() if binary else _ascii_rows(pts)
    Path(path).write_bytes(header.encode() + body)
