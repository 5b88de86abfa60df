"""Point clouds into the pitching scanner's range image: projection, the readings a real
scanner adds that the model never saw, and the gaps its own sampling leaves.

``project_points`` inverts ``scanner.scan_points``; ``nearest_ranges`` is the same
projection with empty pixels kept apart from misses, and ``fill_gaps`` fills the pixels a
sparser scan left without a point; ``cloud_image`` chains them. The files clouds come in
are read by ``traversa.perception.clouds.cloud_formats``.

Frame and conventions: points are in the scanner frame of ``traversa.perception.scanner`` (x forward,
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
laser reports its first return); pixels with no point are unknown (NaN) where the floor
would lie within range and misses (max_range_m) elsewhere (``as_range_image``); points
within float32 rounding of max_range_m are misses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from traversa.config import FeatureParams, RobotParams, ScannerParams
from traversa.perception import scanner

#: Readings nearer than this are a scanner's "no echo" (many report 0 for it).
NO_ECHO_RANGE_M = 0.005
#: Added to the robot's box on every side but the floor's: mounts, cables, bumpers.
BODY_MARGIN_M = 0.02
#: The longest gap ``fill_gaps`` bridges, in pixels along a line (so its two points are
#: at most this many steps from the pixel): 3 pixels, 1.4 deg of pitch and 1.5 deg of fan
#: at the default image. Chosen on notebook 06's real-scan study (a scanner 10 cm higher,
#: tilted, 0.5 deg steps, levelled): the decisions' agreement with the level scan rises
#: from radius 1 to 2 to 3 and no further at 4 or 6, nor with a second pass
#: (``benchmarks/bench_real_clouds.py --fill-study`` measures 1 against this default).
FILL_RADIUS_PX = 3
#: How many times ``fill_gaps`` fills, the filled ranges points for the next time.
FILL_PASSES = 1


# -- projection -----------------------------------------------------------------------


def nearest_ranges(points, params: ScannerParams) -> np.ndarray:
    """(rows, cols) float64: the nearest point's range per pixel of these (N, 3)
    scanner-frame points, NaN where no point falls (not yet a miss: see ``fill_gaps``)."""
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
    image[np.isinf(image)] = np.nan
    return image.reshape(params.rows, params.cols)


def as_range_image(
    ranges: np.ndarray, params: ScannerParams, height_m: float | None = None
) -> np.ndarray:
    """The float32 range image of ``nearest_ranges``. Pixels without a point are misses
    where no floor ``height_m`` below the scanner lies within range (``scanner.floor_reach``),
    and unknown (NaN) where it does: a beam there cannot have returned nothing, so no point
    means no reading, not free space. Without ``height_m`` every such pixel is a miss (a
    cloud that is a dense scan's own points, as ``project_points`` inverts)."""
    empty = np.isnan(ranges)
    image = np.where(empty, params.max_range_m, ranges)
    np.minimum(image, params.max_range_m, out=image)
    if height_m is not None:
        image[empty & scanner.floor_reach(params, height_m)] = np.nan
    return image.astype(np.float32)


def project_points(points, params: ScannerParams) -> np.ndarray:
    """The (rows, cols) float32 range image the scanner would read off these (N, 3)
    scanner-frame points: the nearest point per pixel, misses at max_range_m."""
    return as_range_image(nearest_ranges(points, params), params)


# -- a real scanner's readings --------------------------------------------------------


def drop_no_echo(points: np.ndarray, params: ScannerParams) -> np.ndarray:
    """The points that are echoes: without the readings at (near) zero range and at or
    beyond max_range_m, which scanners report for a beam that returned nothing. Done in
    the scanner's own frame, before any pose change could move such a reading into range."""
    r = np.linalg.norm(points, axis=1)
    return points[(r >= NO_ECHO_RANGE_M) & (r < params.max_range_m)]


def drop_robot_body(points: np.ndarray, robot: RobotParams) -> np.ndarray:
    """The points outside the robot's own box, in the model's scanner frame (level, the
    floor scanner_height_m below): a real scanner sees its chassis, the simulated one
    never does. A box, not a sphere around the scanner: a sphere that holds the
    chassis' far corner (57 cm) would also take the floor just ahead of the robot."""
    centre_x = -robot.scanner_forward_m
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    inside = (
        (np.abs(x - centre_x) <= robot.length_m / 2 + BODY_MARGIN_M)
        & (np.abs(y) <= robot.width_m / 2 + BODY_MARGIN_M)
        & (z > robot.ground_clearance_m - robot.scanner_height_m)
        & (z <= robot.height_m - robot.scanner_height_m + BODY_MARGIN_M)
    )
    return points[~inside]


# -- gaps -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Coverage:
    """How much of the image a cloud covered: shares of all pixels."""

    sampled_share: float
    """Pixels with a point of the cloud."""
    filled_share: float
    """Pixels with a point or a filled range, after ``fill_gaps``."""
    empty_pixels: int
    """Pixels still without either: misses where the floor lies beyond range (sky,
    beyond range), unknown where it lies within it (``as_range_image``)."""

    def to_dict(self) -> dict:
        return {
            "sampled_share": round(self.sampled_share, 6),
            "filled_share": round(self.filled_share, 6),
            "empty_pixels": self.empty_pixels,
        }


#: The four lines through a pixel, (row, column) steps: a column, a row, two diagonals.
_LINES = ((1, 0), (0, 1), (1, 1), (1, -1))


def fill_gaps(
    ranges: np.ndarray,
    scanner_params: ScannerParams,
    fp: FeatureParams,
    radius_px: int = FILL_RADIUS_PX,
    passes: int = FILL_PASSES,
):
    """The ranges of ``nearest_ranges`` with gaps filled by interpolation between two
    points of one surface on opposite sides of the gap.

    The rule, per pixel without a point and per line through it (its column, its row,
    two diagonals): the nearest pixel holding a point (an echo, no miss) on each side
    along the line, the run of pixels without a point between the two (the pixel's
    gap) at most ``radius_px`` long, so each point at most ``radius_px`` steps away (a
    gap is only ever bridged across pixels without a point, and filled whole or not at
    all); the two lie on one surface when their ranges differ by no more
    than the features' depth jump (``features.depth_jump`` of the nearer range, at least
    ``depth_jump_min_m``: the rule the features' normals use), and the line then gives
    the linear interpolation of the two at the pixel. Where several lines give a range,
    those within a depth jump of the nearest are averaged, each weighted by 1 / its span
    (the two points' distance in steps: the more local, the more weight). With
    ``passes`` > 1 the filled ranges are points for the next pass. ``radius_px`` = 1 is
    the mean of two opposite neighbours, the one-pixel fill. Vectorised: 4 lines x 2
    sides x ``radius_px`` shifted copies of the image (tens of ms at 360 x 360).

    Why not splat each point over its beam's footprint instead: a point drawn into its
    neighbour pixels is a fill from one side, and grows every object's silhouette by the
    splat's radius into the background and the sky; a filled pixel here always has
    points of its surface on both sides.

    Why two sides: a pixel between two points of one surface is a beam the scan stepped
    over, but a pixel with points on one side only may be a true miss (sky over an
    object's top, the floor beyond range), which a dense cloud leaves empty too; filling
    it would grow every silhouette, so nothing is extrapolated past a surface's edge,
    the image's border included. Why not across a jump: a mix of two surfaces is a
    point on neither, and a background pixel beside an object's silhouette has the
    object on one side and the background on the other, so it is only filled from the
    background (along the silhouette), never with the object's range. Why the nearer:
    where lines cross two surfaces the beam could have hit either, and the nearer keeps
    an obstacle's extent. The cost of the radius: a true miss no wider than
    ``radius_px`` pixels between two points of one surface (sky through a slit) is
    filled too.
    """
    if radius_px < 1 or passes < 1:
        raise ValueError(f"radius_px and passes must be >= 1, got {radius_px}, {passes}")
    filled = ranges.copy()
    for _ in range(passes):
        values = _fill_pass(filled, scanner_params, fp, radius_px)
        fill = np.isnan(filled) & np.isfinite(values)
        if not fill.any():
            break
        filled[fill] = values[fill]
    return filled


def _fill_pass(ranges, scanner_params: ScannerParams, fp: FeatureParams, radius: int):
    """Per pixel, the range ``fill_gaps``'s rule gives it (NaN where no line does)."""
    rows, cols = ranges.shape
    echo = np.isfinite(ranges) & ~scanner.miss_mask(np.nan_to_num(ranges), scanner_params)
    padded = np.pad(np.where(echo, ranges, np.nan), radius, constant_values=np.nan)
    interpolated = np.full((len(_LINES), rows, cols), np.nan)
    weights = np.zeros((len(_LINES), rows, cols))
    for k, (di, dj) in enumerate(_LINES):
        (a, da), (b, db) = (_nearest_along(padded, radius, di * s, dj * s) for s in (1, -1))
        span = da + db
        one_surface = np.abs(a - b) <= _jump_limit(np.fmin(a, b), fp)  # NaN: False
        one_surface &= span <= radius + 1  # the gap between them <= radius pixels long
        np.divide(a * db + b * da, span, out=interpolated[k], where=one_surface)
        np.divide(1.0, span, out=weights[k], where=one_surface)
    nearest = np.fmin.reduce(interpolated, axis=0)
    on_nearest = interpolated <= nearest + _jump_limit(nearest, fp)  # NaN: False
    weights = np.where(on_nearest, weights, 0.0)
    total = np.where(on_nearest, interpolated * weights, 0.0).sum(axis=0)
    weight = weights.sum(axis=0)
    out = np.full((rows, cols), np.nan)
    np.divide(total, weight, out=out, where=weight > 0)
    return out


def _nearest_along(padded: np.ndarray, radius: int, di: int, dj: int):
    """Per pixel of the unpadded image: the first non-NaN value of ``padded`` at steps
    (di, dj), 2 (di, dj), ... up to ``radius`` steps, and its step count (0 where none)."""
    rows, cols = padded.shape[0] - 2 * radius, padded.shape[1] - 2 * radius
    value = np.full((rows, cols), np.nan)
    steps = np.zeros((rows, cols))
    for n in range(1, radius + 1):
        i, j = radius + n * di, radius + n * dj
        ahead = padded[i : i + rows, j : j + cols]
        take = np.isnan(value) & ~np.isnan(ahead)
        value[take] = ahead[take]
        steps[take] = n
    return value, steps


def _jump_limit(nearer: np.ndarray, fp: FeatureParams) -> np.ndarray:
    """The largest range difference of two neighbours on one surface, as in the
    features' normals: depth_jump of the nearer range, at least depth_jump_min_m."""
    return np.maximum(nearer * fp.depth_jump, fp.depth_jump_min_m)


def cloud_image(
    points,
    scanner_params: ScannerParams,
    fp: FeatureParams,
    radius_px: int = FILL_RADIUS_PX,
    passes: int = FILL_PASSES,
    height_m: float | None = None,
):
    """(float32 range image, Coverage) of scanner-frame points: projected, gaps filled
    (``fill_gaps`` with ``radius_px`` and ``passes``), the pixels still empty unknown
    where a floor ``height_m`` below would lie within range (``as_range_image``)."""
    ranges = nearest_ranges(points, scanner_params)
    filled = fill_gaps(ranges, scanner_params, fp, radius_px, passes)
    coverage = Coverage(
        sampled_share=float(np.isfinite(ranges).mean()),
        filled_share=float(np.isfinite(filled).mean()),
        empty_pixels=int(np.isnan(filled).sum()),
    )
    return as_range_image(filled, scanner_params, height_m), coverage
