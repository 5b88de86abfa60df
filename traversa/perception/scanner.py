"""The pitching 3D laser of Kurt3D: a range image cast through ``World.cast_rays``.

Plain numpy geometry (ray directions, pixels of grids, points of a range image) plus two
functions, ``scan`` and ``scan_noise_levels``, that touch the simulator, and only through
the ``World`` facade.

Frame and angles (scanner frame: x forward, y left, z up, origin at the optical centre).
Row i has pitch ``p_i = pitch_deg * (1 - (2 i + 1) / rows)`` (pixel centres, from
+pitch_deg at row 0, looking up, to -pitch_deg at the last row, looking down); column j has
fan angle ``a_j = fan_deg / 2 * (1 - (2 j + 1) / cols)`` (from the robot's left, +, to its
right, -). The 2D scanner's fan is rotated about the scanner's y axis by the pitch, so the
beam of pixel (i, j) points along ``(cos a cos p, sin a, cos a sin p)``: the fan's two ends
lie on the pitch axis, and the image looks fish-eye, as in the paper's Fig. 1.

Three kinds of pixel, one convention in every range image of the package:

- a *hit*: a range in [0, max_range_m);
- a *miss*: max_range_m, the beam returned nothing within range. Only possible where
  the beam could pass max_range_m without meeting the floor: at or above the depression
  where a level floor lies beyond range (``floor_reach``);
- *unknown*: NaN, nothing is known of the beam: a lost echo, a pixel no point of a cloud
  landed in, outside a sensor's field of view. Unknown is never free space: the features
  leave it out (``traversa.perception.features``) and a model whose relevant grids are
  too little known answers "cannot tell" (``traversa.learning.known``).

A scanner that reports a lost echo as max range (a SICK does) gives a "miss" where the
floor must have answered: ``mark_unknown`` turns those readings into NaN.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from traversa.config import ScannerParams

#: Ranges within this share of max_range_m of it are misses (float32 rounding of the range).
_MISS_TOLERANCE = 1e-6
#: A beam meets a level floor within range when the floor lies nearer than this share of
#: max_range_m along it: a margin for a scanner tilted by a degree or so (0.9 x 4 m: the
#: floor reached at 6.7 deg of depression instead of 6.0 from 0.42 m).
FLOOR_REACH_SHARE = 0.9


def _centre_angles_deg(n: int, half_span_deg: float) -> np.ndarray:
    """Centres of n equal intervals over [+half, -half], the first at the + end."""
    return half_span_deg * (1.0 - (2.0 * np.arange(n) + 1.0) / n)


def pixel_angles_deg(params: ScannerParams, supersample: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Pitch per row (rows * supersample,) and fan angle per column (cols * supersample,)."""
    return (
        _centre_angles_deg(params.rows * supersample, params.pitch_deg),
        _centre_angles_deg(params.cols * supersample, params.fan_deg / 2.0),
    )


def _directions(pitch_deg: np.ndarray, fan_deg: np.ndarray) -> np.ndarray:
    p = np.radians(pitch_deg)[:, None]
    a = np.radians(fan_deg)[None, :]
    cos_a = np.cos(a)
    return np.stack(np.broadcast_arrays(cos_a * np.cos(p), np.sin(a), cos_a * np.sin(p)), axis=-1)


def _read_only(array: np.ndarray) -> np.ndarray:
    """Cached arrays are shared by every caller: make accidental edits fail loudly."""
    array.setflags(write=False)
    return array


@functools.lru_cache(maxsize=8)
def ray_directions(params: ScannerParams) -> np.ndarray:
    """(rows, cols, 3) unit beam directions at the pixel centres, in the scanner frame."""
    return _read_only(_directions(*pixel_angles_deg(params)))


@functools.lru_cache(maxsize=8)
def _subray_directions(params: ScannerParams) -> np.ndarray:
    """(rows * cols, s * s, 3): the pixel-centre directions of the image at s times the
    resolution, grouped by the pixel they fall in (s = 1: the pixel's own beam)."""
    s = params.supersample
    fine = _directions(*pixel_angles_deg(params, s))
    grouped = fine.reshape(params.rows, s, params.cols, s, 3).transpose(0, 2, 1, 3, 4)
    return _read_only(np.ascontiguousarray(grouped).reshape(params.rows * params.cols, s * s, 3))


def _pixel_indices(pixels, params: ScannerParams) -> np.ndarray:
    """Flat pixel indices from flat indices or a boolean mask, checked against the image."""
    n = params.rows * params.cols
    pixels = np.asarray(pixels)
    if pixels.dtype == bool:
        if pixels.shape not in ((params.rows, params.cols), (n,)):
            raise ValueError(
                f"pixel mask has shape {pixels.shape}, expected {(params.rows, params.cols)}"
                f" or {(n,)}"
            )
        return np.flatnonzero(pixels)
    return _check_indices(
        pixels,
        n,
        "pixel",
        f"for a {params.rows} x {params.cols} image ",
        "pixels must be integer indices or a boolean mask",
    )


def scan(world, params: ScannerParams, pixels=None, rng: np.random.Generator | None = None):
    """Range image (rows, cols) float32 in metres, misses read max_range_m.

    With ``pixels`` (flat indices, or a boolean mask), only those pixels' ranges, 1-D in
    the given order, bit-identical to the full image's values there: each ray is cast
    alone, whatever else is in the batch. With supersample s, a pixel is the mean of its
    s x s sub-rays' hit fractions, a missing sub-ray counting as max_range_m (the paper's
    downscaling of the image): a pixel is a miss only if all its sub-rays miss.
    Noise (noise_std_m > 0, needs ``rng``) is added to hit pixels after averaging, clipped
    to [0, max_range_m]; it is drawn for the whole image from ``rng`` on every call and
    then indexed, so equal rng states give equal noise at a pixel, subset or not.

    Parameters
    ----------
    world : object with ``scanner_pose()`` and ``cast_rays(starts, ends)``
        What the rays hit: a ``traversa.world.sim.World``, or any object with that
        interface (the scanner knows no simulator).
    params : ScannerParams
        The scanner: rows, columns, spans, range, supersampling, noise.
    pixels : array of int or bool, optional
        Flat pixel indices, or a (rows, cols) mask: scan only these.
    rng : numpy.random.Generator, optional
        Draws the range noise; required when ``params.noise_std_m > 0``.

    Returns
    -------
    numpy.ndarray
        float32 ranges in metres: (rows, cols), or 1-D in the order of ``pixels``.

    Raises
    ------
    ValueError
        Noise without an ``rng``, or pixel indices out of the image.
    """
    if params.noise_std_m > 0 and rng is None:
        raise ValueError(f"noise_std_m is {params.noise_std_m}: scan needs an rng to draw it")
    index = None if pixels is None else _pixel_indices(pixels, params)
    return _noisy_ranges(
        _hit_fractions(world, params, index), params, params.noise_std_m, rng, index
    )


def scan_noise_levels(world, params: ScannerParams, draws) -> list[np.ndarray]:
    """One range image per ``(noise_std_m, rng)`` of ``draws``, from one cast of the rays:
    each bit for bit ``scan(world, params with that noise_std_m, rng=rng)`` (rng may be
    None at noise 0). For rescanning one scene at several noise levels."""
    fraction = _hit_fractions(world, params, None)
    images = []
    for noise_std_m, rng in draws:
        if noise_std_m > 0 and rng is None:
            raise ValueError(f"noise_std_m is {noise_std_m}: a noisy image needs an rng")
        images.append(_noisy_ranges(fraction, params, noise_std_m, rng, None))
    return images


def _hit_fractions(world, params: ScannerParams, index) -> np.ndarray:
    """Per pixel (or per pixel of ``index``), the mean hit fraction of its sub-rays."""
    subrays = _subray_directions(params)
    if index is not None:
        subrays = subrays[index]
    origin, rotation = world.scanner_pose()
    d = subrays.reshape(-1, 3)
    # Rotate and scale component by component: elementwise arithmetic rounds each ray
    # alike whatever the batch, so a subset matches the full scan bit for bit.
    ends = np.stack(
        [
            origin[k]
            + params.max_range_m
            * (rotation[k, 0] * d[:, 0] + rotation[k, 1] * d[:, 1] + rotation[k, 2] * d[:, 2])
            for k in range(3)
        ],
        axis=1,
    )
    starts = np.broadcast_to(origin, ends.shape)
    near = ImageCull(params, origin, rotation, index)
    fractions = world.cast_rays(starts, ends, near=near).reshape(len(subrays), -1)
    fraction = fractions[:, 0].copy()
    for k in range(1, fractions.shape[1]):
        fraction += fractions[:, k]
    fraction /= fractions.shape[1]
    return fraction


def _noisy_ranges(fraction, params: ScannerParams, noise_std_m: float, rng, index) -> np.ndarray:
    """The float32 ranges of ``fraction`` (float64, left as it is) with ``noise_std_m``
    of Gaussian noise drawn from ``rng`` on the hit pixels."""
    ranges = fraction * params.max_range_m
    if noise_std_m > 0:
        noise = rng.standard_normal(params.rows * params.cols) * noise_std_m
        if index is not None:
            noise = noise[index]
        hit = fraction < 1.0
        ranges[hit] = np.clip(ranges[hit] + noise[hit], 0.0, params.max_range_m)
    ranges = ranges.astype(np.float32)
    return ranges.reshape(params.rows, params.cols) if index is None else ranges


#: Pixels added on each side of an object's angular box: covers a sub-ray's offset from
#: its pixel's centre (half a pixel) and every rounding, many times over.
_CULL_MARGIN_PX = 1


class ImageCull:
    """Which rays of a scan may reach each of some bounding spheres, read off the image's
    layout (``raycast.NearRays``). Beams of row i share the pitch p_i and those of column
    j the fan angle a_j, and a ray within angle alpha of a sphere's centre direction
    differs from it by at most alpha in a (a latitude about the scanner's y axis) and by
    at most asin(sin alpha / cos a_c) in p (a longitude): a box of rows and columns,
    whose rays are found by binary search row by row, instead of a cone test of every
    ray against every sphere.
    """

    def __init__(self, params: ScannerParams, origin, rotation, index=None):
        self.params = params
        self.origin = np.asarray(origin, dtype=np.float64)
        self.rotation = np.asarray(rotation, dtype=np.float64)
        if index is None:
            self.pixels, self.order = np.arange(params.rows * params.cols), None
        else:
            index = np.asarray(index, dtype=np.intp)
            ascending = bool(np.all(index[1:] > index[:-1]))
            self.order = None if ascending else np.argsort(index, kind="stable")
            self.pixels = index if ascending else index[self.order]
        self.subrays = params.supersample**2

    @staticmethod
    def _spans(low, high, half_deg: float, n: int):
        """Inclusive pixel ranges (first, last) whose centres, at half_deg (1 - (2k + 1) / n)
        falling with k, cover the angles [low, high] (radians), widened by the margin and
        clipped; first > last where a range misses the image."""
        half = math.radians(half_deg)
        first = np.floor((n * (1.0 - high / half) - 1.0) / 2.0) - _CULL_MARGIN_PX
        last = np.ceil((n * (1.0 - low / half) - 1.0) / 2.0) + _CULL_MARGIN_PX
        first, last = np.maximum(first, 0), np.minimum(last, n - 1)
        return first.astype(np.intp), last.astype(np.intp)

    def _boxes(self, centres, radii):
        """Per sphere, its box of rows and columns: (row_first, row_last, col_first,
        col_last), empty (first > last) where it misses the image."""
        p = self.params
        c = (np.asarray(centres, dtype=np.float64).reshape(-1, 3) - self.origin) @ self.rotation
        distance = np.sqrt((c * c).sum(axis=1))
        alpha = np.arcsin(np.minimum(1.0, np.asarray(radii) / distance)) + 1e-6
        latitude = np.arcsin(np.clip(c[:, 1] / distance, -1.0, 1.0))
        col_first, col_last = self._spans(latitude - alpha, latitude + alpha, p.fan_deg / 2, p.cols)
        # Where the cap holds a pole of the fan (|a| reaches 90 deg), every pitch.
        capped = np.abs(latitude) + alpha < math.pi / 2 - 1e-6
        with np.errstate(invalid="ignore", divide="ignore"):
            beta = np.arcsin(np.minimum(1.0, np.sin(alpha) / np.cos(latitude))) + 1e-6
        beta = np.where(capped, beta, np.inf)
        longitude = np.arctan2(c[:, 2], c[:, 0])
        row_first, row_last = self._spans(longitude - beta, longitude + beta, p.pitch_deg, p.rows)
        return row_first, row_last, col_first, col_last

    def __call__(self, centres, radii) -> list[np.ndarray]:
        cols = self.params.cols
        row_first, row_last, col_first, col_last = self._boxes(centres, radii)
        n_rows = np.where(col_first <= col_last, np.maximum(row_last - row_first + 1, 0), 0)
        # Every (sphere, row) of the boxes, then the run of our pixels in that row's columns.
        sphere = np.repeat(np.arange(len(n_rows)), n_rows)
        row = row_first[sphere] + _ranks_in_runs(n_rows)
        lo = np.searchsorted(self.pixels, row * cols + col_first[sphere])
        hi = np.searchsorted(self.pixels, row * cols + col_last[sphere] + 1)
        rays = np.repeat(lo, hi - lo) + _ranks_in_runs(hi - lo)
        if self.order is not None:
            rays = self.order[rays]
        if self.subrays > 1:
            rays = (rays[:, None] * self.subrays + np.arange(self.subrays)).ravel()
        per_sphere = np.bincount(sphere, weights=hi - lo, minlength=len(n_rows))
        ends = np.cumsum(per_sphere.astype(np.intp) * self.subrays).tolist()
        return [rays[a:b] for a, b in zip([0, *ends[:-1]], ends, strict=True)]


def _ranks_in_runs(lengths: np.ndarray) -> np.ndarray:
    """0, 1, .., lengths[0] - 1, 0, 1, .., lengths[1] - 1, ...: each entry's place in its run."""
    total = int(lengths.sum())
    starts = np.cumsum(lengths) - lengths
    return np.arange(total) - np.repeat(starts, lengths)


def miss_mask(ranges: np.ndarray, params: ScannerParams) -> np.ndarray:
    """True where a range is a miss (reads max_range_m, up to float32 rounding); False
    where it is unknown (NaN)."""
    return ranges >= params.max_range_m * (1.0 - _MISS_TOLERANCE)


def unknown_mask(ranges: np.ndarray) -> np.ndarray:
    """True where a pixel is unknown (NaN)."""
    return np.isnan(ranges)


@functools.lru_cache(maxsize=8)
def floor_reach(params: ScannerParams, height_m: float) -> np.ndarray:
    """(rows, cols) bool: the pixels whose beam, from a level scanner ``height_m`` above a
    level floor, meets it within ``FLOOR_REACH_SHARE`` of max range. Such a beam cannot
    miss: a reading of max range there is a lost echo."""
    if not (math.isfinite(height_m) and height_m > 0):
        raise ValueError(f"scanner height must be a positive number of metres, got {height_m}")
    down = -ray_directions(params)[..., 2]
    with np.errstate(divide="ignore"):
        floor_range = np.where(down > 0, height_m / np.maximum(down, 1e-12), np.inf)
    return _read_only(floor_range < FLOOR_REACH_SHARE * params.max_range_m)


def mark_unknown(ranges: np.ndarray, params: ScannerParams, height_m: float) -> np.ndarray:
    """A copy of a range image whose misses where the floor lies within range
    (``floor_reach``) read NaN, unknown: what a scanner that reports no echo as max range
    means by them. An image without such misses is returned as it is (no copy)."""
    lost = miss_mask(ranges, params) & floor_reach(params, height_m)
    if not lost.any():
        return ranges
    out = np.array(ranges, dtype=np.result_type(ranges, np.float32), copy=True)
    out[lost] = np.nan
    return out


def check_range_image(range_image, params: ScannerParams) -> np.ndarray:
    """The range image as float64, or a ValueError naming what is wrong with it."""
    image = check_range_image_shape(range_image, params).astype(np.float64, copy=False)
    check_range_values(image, params)
    return image


def check_range_image_shape(range_image, params: ScannerParams) -> np.ndarray:
    """The range image as an array of real numbers of the scanner's shape (its values
    unchecked: see ``check_range_values``), or a ValueError naming what is wrong."""
    image = np.asarray(range_image)
    expected = (params.rows, params.cols)
    if image.shape != expected:
        raise ValueError(f"range image has shape {image.shape}, expected {expected}")
    if not (np.issubdtype(image.dtype, np.floating) or np.issubdtype(image.dtype, np.integer)):
        raise ValueError(f"range image has dtype {image.dtype}, expected real numbers")
    return image


def check_range_values(image: np.ndarray, params: ScannerParams) -> None:
    """A ValueError counting the infinite, negative or beyond-range values of some (or
    all) of a range image's pixels. NaN is allowed: an unknown pixel."""
    limit = params.max_range_m * (1.0 + _MISS_TOLERANCE)
    for count, what in (
        (np.isinf(image).sum(), "infinite pixels"),
        ((image < 0).sum(), "negative pixels"),
        ((image > limit).sum(), f"pixels beyond max_range_m={params.max_range_m}"),
    ):
        if count:
            raise ValueError(f"range image has {count} {what}")


def scan_points(range_image, params: ScannerParams) -> np.ndarray:
    """(N, 3) points in the scanner frame of the hit pixels (not misses, not unknown), in
    row-major order."""
    image = check_range_image(range_image, params)
    hit = ~miss_mask(image, params) & ~np.isnan(image)
    return image[hit][:, None] * ray_directions(params)[hit]


def pixels_of_grids(grid_indices, params: ScannerParams, grid_px: int, halo_px: int = 0):
    """Sorted unique flat pixel indices of the given grids (row-major grid numbering),
    widened by ``halo_px`` pixels on each side (clipped at the image's edges): the
    pixels to cast when only some grids' features are needed."""
    if params.rows % grid_px or params.cols % grid_px:
        raise ValueError(
            f"grid_px={grid_px} does not divide the {params.rows} x {params.cols} image"
        )
    if halo_px < 0:
        raise ValueError(f"halo_px must be >= 0, got {halo_px}")
    grid_rows, grid_cols = params.rows // grid_px, params.cols // grid_px
    grids = check_grid_indices(grid_indices, grid_rows * grid_cols)
    span = np.arange(-halo_px, grid_px + halo_px)
    rows = (grids // grid_cols)[:, None] * grid_px + span
    cols = (grids % grid_cols)[:, None] * grid_px + span
    rows = np.clip(rows, 0, params.rows - 1)
    cols = np.clip(cols, 0, params.cols - 1)
    flat = rows[:, :, None] * params.cols + cols[:, None, :]
    return np.unique(flat)


def check_grid_indices(grid_indices, n_grids: int) -> np.ndarray:
    """Grid indices as a 1-D intp array, or a ValueError naming the bad one."""
    return _check_indices(grid_indices, n_grids, "grid", "", "grid indices must be integers")


def _check_indices(values, n: int, noun: str, where: str, type_message: str) -> np.ndarray:
    """1-D intp indices into ``n`` items, or a one-line ValueError naming the bad one."""
    values = np.asarray(values)
    if values.size == 0:
        return np.zeros(0, dtype=np.intp)
    if not np.issubdtype(values.dtype, np.integer):
        raise ValueError(f"{type_message}, got {values.dtype}")
    if values.ndim != 1:
        raise ValueError(f"{noun} indices must be 1-D, got shape {values.shape}")
    bad = (values < 0) | (values >= n)
    if bad.any():
        raise ValueError(f"{noun} index {values[bad][0]} is out of range {where}(0..{n - 1})")
    return values.astype(np.intp, copy=False)
