"""The paper's perceptual representation: a range image to 35100 features (Sec. III).

The image is cut into grids of grid_px x grid_px pixels, numbered row-major; each grid
gives min, max and mean range, then a histogram of its surface normals' latitude phi and
one of their longitude theta: 3 + 2 * bins features, grid after grid.

Conventions, in the scanner frame (x forward, y left, z up; see ``traversa.perception.scanner``):

- Distances are over all of a grid's known pixels; a miss counts as max_range_m, its
  value in the image, so an empty grid reads max_range_m three times. Unknown pixels
  (NaN, ``traversa.perception.scanner``) are left out of every feature: a grid's
  histogram shares are shares of its known pixels, and a grid with fewer than
  ``GRID_MIN_KNOWN_SHARE`` of its pixels known is unknown, every one of its features NaN
  (a model then cannot read it: ``traversa.learning.known``).
- A pixel's normal comes from one of two estimators (``features.normals``):

  ``plane`` (the default): the least-squares plane of the pixel's window, fitted as the
  3-D point an affine function of the pixel offsets (u, v) within the window; the normal
  is the cross product of the two fitted tangents, sum(u p) x sum(v p). The window is a
  square of half-width h pixels, h = floor(normal_support_m / (range * pixel angle))
  clipped to [1, normal_max_px]: about normal_support_m at the pixel's range, seen
  face-on, so near surfaces, whose pixels are small and noise large in angle, are fitted
  over as many centimetres as far ones. The window shrinks until it holds no miss and no
  pixel on a depth jump (two 4-neighbouring hits whose ranges differ by more than
  max(depth_jump * nearer range, depth_jump_min_m)); a pixel on a jump, or with a miss
  within one pixel, has no normal, so no normal straddles a silhouette. Unknown pixels
  do not shrink the window: its plane is fitted over the hits it holds (at least
  ``plane_fit.MIN_FIT_POINTS``), so a lost echo inside a surface is no depth jump. The sums come
  from integral images of the points rounded to 10 um: exact integers, the same whatever
  part of the image is read, so a subset's halo is normal_max_px + 1. The pass over the
  pixels is compiled (``traversa.perception.plane_fit``, numba): a window's shrinking and sums are
  a loop per pixel, which numpy can only do as many passes over the whole image.

  ``central``: the cross product of the central differences of the pixel's 3-D points
  along the row and along the column (1-pixel support). It is undefined where the pixel
  or one of its four neighbours is a miss or unknown, or on the image's border; normals across depth
  edges are kept. A centimetre of range noise turns these normals (9 mm pixels at 1 m).

  Either way the normal is turned toward the scanner, and it is undefined, counted in no
  bin, where the cross product vanishes.
- phi = latitude = elevation of the normal above the horizontal plane, in [-90, 90] deg:
  floor +90, a vertical wall 0. The bins are 180 / bins wide and centred on 90, 90 - w,
  ... (18 bins: on -80, -70, ..., 0, ..., 90), so the floor and walls sit mid-bin, robust
  to rounding; the rare normals below the lowest bin (seen from below) count in bin 0.
- theta = longitude = azimuth of the normal's opposite, -n, in [-180, 180): the fan
  angle from which the surface is seen face-on, 0 for a wall squarely ahead, + to the
  left. Bins are 360 / bins wide and centred on -180, -180 + w, ..., 0, ... (bin 0
  wraps around +-180). A normal within half a latitude bin of vertical has no longitude
  and is counted in no theta bin (else the floor would scatter over theta by rounding).
- Histogram values are shares of the grid's pixels (count / grid_px**2), so a grid's
  bins add up to the share of its pixels with a (longitude-bearing) normal.

Bins are found by comparing sin(phi) and a pseudo-angle of theta with precomputed edges:
only exactly rounded arithmetic, so every pixel's bins, hence the features of a subset of
grids (computed on windows padded by the estimator's halo), equal the full computation's
bit for bit.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pandas as pd

from traversa.config import FeatureParams, ScannerParams
from traversa.perception import plane_fit
from traversa.perception.scanner import (
    check_grid_indices,
    check_range_image,
    check_range_image_shape,
    check_range_values,
    miss_mask,
    pixels_of_grids,
    ray_directions,
)

DISTANCE_KINDS = ("min", "max", "mean")
NORMAL_ESTIMATORS = ("plane", "central")
#: Points are rounded to this step (m) before the plane sums, which are then exact integers
#: (10 um: far below range noise, and the sums of a 21 x 21 window of 4 m points fit int32).
_POINT_STEP_M = 1e-5
#: A grid with a smaller share of its pixels known (not NaN) is unknown: 8 of 144 pixels.
#: A cloud decimated to 15% of its points leaves about 22 per grid, every 4th row 36.
GRID_MIN_KNOWN_SHARE = 0.05


def grid_min_known_px(feature_params: FeatureParams) -> int:
    """The fewest known pixels a grid needs to have features."""
    return math.ceil(GRID_MIN_KNOWN_SHARE * feature_params.grid_px**2)


def _hits(ranges: np.ndarray, params: ScannerParams) -> np.ndarray:
    """Pixels holding a range: neither a miss nor unknown."""
    return ~miss_mask(ranges, params) & ~np.isnan(ranges)


def normal_halo_px(feature_params: FeatureParams) -> int:
    """Pixels beyond a grid that its normals read: the central differences' neighbours,
    or the widest plane window and the neighbours that tell its edge pixels."""
    if feature_params.normals == "central":
        return 1
    return feature_params.normal_max_px + 1


@dataclass(frozen=True)
class FeatureLayout:
    """Where each feature lives: grids of the image, features of a grid."""

    grid_px: int
    grid_rows: int
    grid_cols: int
    bins: int

    @property
    def n_grids(self) -> int:
        return self.grid_rows * self.grid_cols

    @property
    def per_grid(self) -> int:
        return len(DISTANCE_KINDS) + 2 * self.bins

    @property
    def n_features(self) -> int:
        return self.n_grids * self.per_grid


def feature_layout(scanner_params: ScannerParams, feature_params: FeatureParams) -> FeatureLayout:
    g = feature_params.grid_px
    rows, cols = scanner_params.rows, scanner_params.cols
    if rows % g or cols % g:
        raise ValueError(f"grid_px={g} does not divide the {rows} x {cols} range image")
    return FeatureLayout(g, rows // g, cols // g, feature_params.bins)


def phi_bin_centres_deg(bins: int) -> np.ndarray:
    """Latitude bin centres, the top one on +90 (the floor's normal)."""
    width = 180.0 / bins
    return 90.0 - width * np.arange(bins - 1, -1, -1)


def theta_bin_centres_deg(bins: int) -> np.ndarray:
    """Longitude bin centres from -180 (bin 0, wrapping around +-180)."""
    return -180.0 + (360.0 / bins) * np.arange(bins)


def _pseudo_angle(x, y):
    """A monotonic stand-in for atan2(y, x) in [-2, 2], from exactly rounded arithmetic."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.copysign(1.0 - x / (np.abs(x) + np.abs(y)), y)


@functools.lru_cache(maxsize=8)
def _bin_edges(bins: int) -> tuple[np.ndarray, np.ndarray, float]:
    """sin(phi) inner edges, theta pseudo-angle edges, and the |sin(phi)| of the poles."""
    phi_edges = np.radians(phi_bin_centres_deg(bins)[:-1] + 90.0 / bins)
    theta_edges = np.radians(theta_bin_centres_deg(bins) + 180.0 / bins)
    sin_phi_edges = np.sin(phi_edges)
    return sin_phi_edges, _pseudo_angle(np.cos(theta_edges), np.sin(theta_edges)), sin_phi_edges[-1]


@functools.lru_cache(maxsize=8)
def _padded_directions(params: ScannerParams, halo: int = 1) -> np.ndarray:
    """(3, rows + 2 halo, cols + 2 halo) beam directions, zero in the frame around."""
    padded = np.zeros((3, params.rows + 2 * halo, params.cols + 2 * halo))
    padded[:, halo:-halo, halo:-halo] = np.moveaxis(ray_directions(params), -1, 0)
    padded.setflags(write=False)
    return padded


def _neighbour(a: np.ndarray, d_row: int, d_col: int) -> np.ndarray:
    """The interior of a window padded by one pixel, shifted by (d_row, d_col)."""
    rows, cols = a.shape[-2:]
    return a[..., 1 + d_row : rows - 1 + d_row, 1 + d_col : cols - 1 + d_col]


def _central_normals(ranges: np.ndarray, dirs: np.ndarray, params: ScannerParams):
    """(normals (3, m), valid) inside a window padded by one pixel: central differences;
    ``valid`` marks the m pixels, in row-major order, that have a normal."""
    hit = _hits(ranges, params)
    points = ranges * dirs
    valid = _neighbour(hit, 0, 0).copy()
    for d_row, d_col in ((0, -1), (0, 1), (-1, 0), (1, 0)):
        valid &= _neighbour(hit, d_row, d_col)
    px, py, pz = _neighbour(points, 0, 0)
    # Central differences along the column (left to right) and the row (top to bottom).
    cx, cy, cz = _neighbour(points, 0, 1) - _neighbour(points, 0, -1)
    rx, ry, rz = _neighbour(points, 1, 0) - _neighbour(points, -1, 0)
    nx, ny, nz = cy * rz - cz * ry, cz * rx - cx * rz, cx * ry - cy * rx
    # The scanner is at the origin: a normal facing it has a negative dot with the point.
    away = nx * px + ny * py + nz * pz > 0
    for n in (nx, ny, nz):
        np.negative(n, out=n, where=away)
    return np.stack([nx[valid], ny[valid], nz[valid]]), valid


@functools.lru_cache(maxsize=8)
def _padded_directions_last(params: ScannerParams, halo: int) -> np.ndarray:
    """``_padded_directions`` as (rows + 2 halo, cols + 2 halo, 3), for the compiled fit."""
    last = np.ascontiguousarray(np.moveaxis(_padded_directions(params, halo), 0, -1))
    last.setflags(write=False)
    return last


def _window_bins(
    ranges: np.ndarray,
    dirs: np.ndarray,
    params: ScannerParams,
    fp: FeatureParams,
    wanted,
    with_normals: bool = True,
):
    """(phi_bin, theta_bin, unit normals), each the window's shape, of its ``wanted`` pixels
    (at least ``normal_halo_px`` inside it): the least-squares tangents of each pixel's
    edge-free window (module docstring), compiled in ``traversa.perception.plane_fit``, run
    on the rows and columns around the wanted hits. ``dirs`` is the window's (R, C, 3)
    beams. A pixel's bins depend only on the pixels within its window. Without
    ``with_normals`` the normals are None (the features need only the bins)."""
    halo = normal_halo_px(fp)
    phi_bin = np.full(ranges.shape, fp.bins, dtype=np.intp)
    theta_bin = np.full(ranges.shape, fp.bins, dtype=np.intp)
    normals = np.full((*ranges.shape, 3), np.nan) if with_normals else None
    unknown = np.isnan(ranges)
    hit = ~miss_mask(ranges, params) & ~unknown
    near = hit & wanted
    hit_rows = np.flatnonzero(near.any(axis=1))
    hit_cols = np.flatnonzero(near.any(axis=0))
    if len(hit_rows) == 0:
        return phi_bin, theta_bin, normals
    crop = (
        slice(hit_rows[0] - halo, hit_rows[-1] + halo + 1),
        slice(hit_cols[0] - halo, hit_cols[-1] + halo + 1),
    )
    sin_phi_edges, theta_edges, pole = _bin_edges(fp.bins)
    phi_bin[crop], theta_bin[crop], crop_normals = plane_fit.window_bins(
        np.ascontiguousarray(ranges[crop], dtype=np.float64),
        np.ascontiguousarray(hit[crop]),
        np.ascontiguousarray(unknown[crop]),
        np.ascontiguousarray(near[crop]),
        np.ascontiguousarray(dirs[crop]),
        halo,
        fp.normal_support_m,
        math.radians(params.fan_deg / params.cols),
        fp.normal_max_px,
        fp.depth_jump,
        fp.depth_jump_min_m,
        1.0 / _POINT_STEP_M,
        sin_phi_edges,
        theta_edges,
        pole,
        fp.bins,
        with_normals,
    )
    if with_normals:
        normals[crop] = crop_normals
    return phi_bin, theta_bin, normals


def _plane_image(image: np.ndarray, params: ScannerParams, fp: FeatureParams):
    """``_window_bins`` of a whole (rows, cols) image, misses framing it, unframed."""
    halo = normal_halo_px(fp)
    padded = np.pad(image, halo, constant_values=params.max_range_m)
    wanted = np.zeros(padded.shape, dtype=bool)
    inside = (slice(halo, -halo), slice(halo, -halo))
    wanted[inside] = True
    out = _window_bins(padded, _padded_directions_last(params, halo), params, fp, wanted)
    return tuple(a[inside] for a in out)


def _normal_bins(ranges: np.ndarray, dirs: np.ndarray, params: ScannerParams, fp: FeatureParams):
    """Latitude and longitude bin (``bins`` = none) of each pixel inside a padded window,
    for the central differences (the plane fit: ``_window_bins``).

    ``ranges`` is (..., h + 2, w + 2) with misses in the frame, ``dirs`` (3, ...) alike;
    returns two (..., h, w) int arrays. Elementwise only, so any window gives a pixel the
    same bins.
    """
    bins = fp.bins
    (nx, ny, nz), valid = _central_normals(ranges, dirs, params)
    norm = np.sqrt(nx * nx + ny * ny + nz * nz)
    some = norm > 0
    sin_phi_edges, theta_edges, pole = _bin_edges(bins)
    sin_phi = nz / np.where(some, norm, 1.0)
    phi = np.searchsorted(sin_phi_edges, sin_phi, side="right")
    theta = np.searchsorted(theta_edges, _pseudo_angle(-nx, -ny), side="right") % bins
    phi[~some] = bins
    theta[~some | (np.abs(sin_phi) >= pole)] = bins
    phi_bin = np.full(valid.shape, bins, dtype=np.intp)
    theta_bin = np.full(valid.shape, bins, dtype=np.intp)
    phi_bin[valid] = phi
    theta_bin[valid] = theta
    return phi_bin, theta_bin


def _image_bins(image: np.ndarray, params: ScannerParams, fp: FeatureParams):
    """The normal bins of a whole (rows, cols) image, misses framing it."""
    if fp.normals == "plane":
        return _plane_image(image, params, fp)[:2]
    halo = normal_halo_px(fp)
    padded = np.pad(image, halo, constant_values=params.max_range_m)
    return _normal_bins(padded, _padded_directions(params, halo), params, fp)


def _blocks(pixels: np.ndarray, layout: FeatureLayout) -> np.ndarray:
    """(rows, cols) pixel values to (grids, grid pixels), grids row-major."""
    g = layout.grid_px
    blocks = pixels.reshape(layout.grid_rows, g, layout.grid_cols, g).swapaxes(1, 2)
    return blocks.reshape(layout.n_grids, g * g)


def _grid_features(ranges, phi_bin, theta_bin, bins: int, min_known_px: int = 1) -> np.ndarray:
    """(grids, 3 + 2 bins) features from per-grid (grids, pixels) arrays, over each
    grid's known pixels; NaN for a grid with fewer than ``min_known_px`` of them. A grid
    without unknown pixels takes the same arithmetic whatever the others hold, so a
    subset's features equal the full image's bit for bit."""
    n_grids, n_pixels = ranges.shape
    out = np.empty((n_grids, len(DISTANCE_KINDS) + 2 * bins), dtype=np.float32)
    unknown = np.isnan(ranges)
    partial = unknown.any(axis=1)
    if partial.any():
        known = n_pixels - unknown.sum(axis=1)
        whole = ~partial
        out[whole, :3] = _distances(ranges[whole])
        seen = partial & (known >= min_known_px)
        values = ranges[seen]
        some = ~np.isnan(values)
        out[seen, 0] = np.nanmin(values, axis=1)
        out[seen, 1] = np.nanmax(values, axis=1)
        out[seen, 2] = np.where(some, values, 0.0).sum(axis=1) / known[seen]
        divisor = known.astype(np.float64)[:, None]
    else:
        out[:, :3] = _distances(ranges)
        divisor, seen = n_pixels, None
    offsets = (np.arange(n_grids) * (bins + 1))[:, None]
    for k, binned in enumerate((phi_bin, theta_bin)):
        counts = np.bincount((binned + offsets).ravel(), minlength=n_grids * (bins + 1))
        lo = len(DISTANCE_KINDS) + k * bins
        with np.errstate(invalid="ignore", divide="ignore"):
            out[:, lo : lo + bins] = counts.reshape(n_grids, bins + 1)[:, :bins] / divisor
    if seen is not None:
        out[partial & ~seen] = np.nan
    return out


def _distances(ranges: np.ndarray) -> np.ndarray:
    """(grids, 3) min, max and mean range of grids without unknown pixels."""
    return np.stack([ranges.min(axis=1), ranges.max(axis=1), ranges.mean(axis=1)], axis=1)


def compute_features(
    range_image,
    scanner_params: ScannerParams,
    feature_params: FeatureParams,
    grids=None,
) -> np.ndarray:
    """The float32 feature vector of a range image, or of just ``grids`` (grid indices,
    their features concatenated in that order, equal to the full vector's there).

    A subset reads only the grids' pixels and the ring of ``normal_halo_px`` around them
    (``pixels_for_grids``), so the rest of the image may be left at max_range_m. A caller
    that computes the same grids again and again (a model's) holds a :class:`GridSubset`.

    Parameters
    ----------
    range_image : array_like of shape (rows, cols)
        Ranges in metres, misses at ``scanner_params.max_range_m`` (``scanner.scan``).
    scanner_params : ScannerParams
        The scanner that took the image (its geometry gives each pixel's ray).
    feature_params : FeatureParams
        Grid size and histogram bins.
    grids : sequence of int, optional
        Grid indices: compute only their features, in this order.

    Returns
    -------
    numpy.ndarray
        float32 features: per grid, min, max and mean distance, then the latitude and
        longitude histograms of its surface normals.

    Raises
    ------
    ValueError
        An image of the wrong shape or values, or grid indices out of range.
    """
    if grids is not None:
        return GridSubset(grids, scanner_params, feature_params).compute(range_image)
    layout = feature_layout(scanner_params, feature_params)
    image = check_range_image(range_image, scanner_params)
    phi_bin, theta_bin = _image_bins(image, scanner_params, feature_params)
    ranges, phi_bin, theta_bin = [_blocks(a, layout) for a in (image, phi_bin, theta_bin)]
    ranges = np.ascontiguousarray(ranges)
    min_known = grid_min_known_px(feature_params)
    return _grid_features(ranges, phi_bin, theta_bin, layout.bins, min_known).ravel()


class GridSubset:
    """The features of a fixed set of grids, planned once.

    Where the grids' pixels and halo lie, the windows that hold them and the beams there
    depend on the grids only, so a model's relevant-only perception, which computes the
    same grids at every request, builds them once; ``compute`` then reads the image, fits
    the planes and counts. Equal to the full computation's features of those grids, bit
    for bit.
    """

    def __init__(self, grids, scanner_params: ScannerParams, feature_params: FeatureParams):
        self.scanner_params = scanner_params
        self.feature_params = feature_params
        self.layout = layout = feature_layout(scanner_params, feature_params)
        self.index = index = check_grid_indices(grids, layout.n_grids)
        self._halo = normal_halo_px(feature_params)
        self._windows: list[tuple[_PlaneWindow, np.ndarray]] = []
        if len(index) == 0 or feature_params.normals != "plane":
            return
        # One window per run of consecutive grid rows: a gap between the runs of a
        # model's grids (the horizon's, say) is then never fitted.
        grid_row = index // layout.grid_cols
        rows = np.unique(grid_row)
        starts = np.flatnonzero(np.diff(rows, prepend=rows[0] - 2) > 1)
        for run in np.split(rows, starts[1:]):
            positions = np.flatnonzero(np.isin(grid_row, run))
            window = _PlaneWindow(index[positions], layout, scanner_params, feature_params)
            self._windows.append((window, positions))

    def compute(self, range_image) -> np.ndarray:
        """The grids' features, in the order of ``grids``, from an image holding at least
        their pixels and halo (``pixels_for_grids``)."""
        sp, fp, g = self.scanner_params, self.feature_params, self.layout.grid_px
        image = check_range_image_shape(range_image, sp)
        n = len(self.index)
        if fp.normals == "plane":
            ranges = np.empty((n, g * g))
            phi_bin = np.empty((n, g * g), dtype=np.intp)
            theta_bin = np.empty((n, g * g), dtype=np.intp)
            for window, positions in self._windows:
                ranges[positions], phi_bin[positions], theta_bin[positions] = window.bins(image)
        else:
            ranges, phi_bin, theta_bin = self._central(image)
        return _grid_features(ranges, phi_bin, theta_bin, fp.bins, grid_min_known_px(fp)).ravel()

    def _central(self, image: np.ndarray):
        """Per grid its (n, pixels) ranges and central-difference bins: every grid's padded
        window at once."""
        sp, fp, g, halo = self.scanner_params, self.feature_params, self.layout.grid_px, self._halo
        index = self.index
        flat_image = image.ravel()
        every = _all_windows(sp, g, halo)
        flat = every.flat[index]
        read = flat_image.take(flat)
        try:  # only the pixels read (a frame entry clips to one of them)
            check_range_values(read, sp)
        except ValueError:  # windows overlap: count each bad pixel once
            check_range_values(flat_image.take(np.unique(flat)), sp)
        windows = read.astype(np.float64)
        windows[every.frame[index]] = sp.max_range_m
        phi_bin, theta_bin = _normal_bins(windows, every.dirs[:, index], sp, fp)
        inner = np.ascontiguousarray(windows[:, halo:-halo, halo:-halo])
        return [a.reshape(len(index), g * g) for a in (inner, phi_bin, theta_bin)]


class _PlaneWindow:
    """One window over some grids' bounding box and their halo, holding only the pixels
    those grids read (the rest misses): the plane sums of a wanted pixel's window read no
    other pixel, and neighbouring grids share the window."""

    def __init__(self, index, layout: FeatureLayout, sp: ScannerParams, fp: FeatureParams):
        self.sp, self.fp = sp, fp
        g, halo = layout.grid_px, normal_halo_px(fp)
        grid_row, grid_col = np.divmod(index, layout.grid_cols)
        top, left = grid_row.min() * g, grid_col.min() * g
        bottom, right = (grid_row.max() + 1) * g, (grid_col.max() + 1) * g
        wanted, read = _grid_masks(index, layout, halo)
        # The window in the coordinates of the image padded by the halo: [top, bottom + 2 halo).
        self.box = (
            slice(max(top - halo, 0), min(bottom + halo, sp.rows)),
            slice(max(left - halo, 0), min(right + halo, sp.cols)),
        )
        self.read = read[self.box]
        self.shape = (bottom - top + 2 * halo, right - left + 2 * halo)
        self.at = (
            slice(self.box[0].start - top + halo, self.box[0].stop - top + halo),
            slice(self.box[1].start - left + halo, self.box[1].stop - left + halo),
        )
        self.inner = np.zeros(self.shape, dtype=bool)
        self.inner[halo:-halo, halo:-halo] = wanted[top:bottom, left:right]
        padded_dirs = _padded_directions_last(sp, halo)
        self.dirs = np.ascontiguousarray(
            padded_dirs[top : bottom + 2 * halo, left : right + 2 * halo]
        )
        # Each grid's pixels, as flat indices into the window.
        at_rows = (halo + grid_row * g - top)[:, None, None] + np.arange(g)[:, None]
        at_cols = (halo + grid_col * g - left)[:, None, None] + np.arange(g)[None, :]
        self.gather = (at_rows * self.shape[1] + at_cols).reshape(len(index), g * g)

    def bins(self, image: np.ndarray):
        """(ranges, phi bins, theta bins) of the window's grids, (grids, pixels) each."""
        values = image[self.box]
        check_range_values(values[self.read], self.sp)
        window = np.full(self.shape, self.sp.max_range_m)
        window[self.at] = np.where(self.read, values, self.sp.max_range_m)
        phi_bin, theta_bin, _ = _window_bins(
            window, self.dirs, self.sp, self.fp, self.inner, with_normals=False
        )
        return [a.ravel()[self.gather] for a in (window, phi_bin, theta_bin)]


def _grid_masks(index: np.ndarray, layout: FeatureLayout, halo: int):
    """(rows, cols) masks of the grids' pixels and of those within ``halo`` of them
    (the pixels ``pixels_for_grids`` lists); ``halo`` < grid_px."""
    g = layout.grid_px
    chosen = np.zeros(layout.n_grids, dtype=bool)
    chosen[index] = True
    chosen = chosen.reshape(layout.grid_rows, layout.grid_cols)
    rows, cols = np.arange(layout.grid_rows * g), np.arange(layout.grid_cols * g)
    own_r, own_c = rows // g, cols // g
    wanted = chosen[own_r][:, own_c]
    # A pixel's box of +-halo meets, on each axis, its own grid and those of its two ends.
    low_r, high_r = np.maximum(rows - halo, 0) // g, np.minimum(rows + halo, rows[-1]) // g
    low_c, high_c = np.maximum(cols - halo, 0) // g, np.minimum(cols + halo, cols[-1]) // g
    by_row = chosen[low_r] | chosen[own_r] | chosen[high_r]
    return wanted, by_row[:, low_c] | by_row[:, own_c] | by_row[:, high_c]


class _Windows(NamedTuple):
    """Where every grid's window (the grid and its frame of ``normal_halo_px``) lies in the
    image."""

    flat: np.ndarray
    """(grids, g + 2 halo, g + 2 halo) flat pixel index of each window entry (clipped at the edges)."""
    frame: np.ndarray
    """Entries outside the image: read as max_range_m, as the full computation's padding."""
    dirs: np.ndarray
    """(3, grids, g + 2 halo, g + 2 halo) beam directions of the entries (zero outside the image)."""


@functools.lru_cache(maxsize=8)
def _all_windows(params: ScannerParams, g: int, halo: int) -> _Windows:
    """Every grid's window, built once: a subset of grids is then a row selection, cheap
    whatever the subset (a decision computes the grids its requests have not yet)."""
    grid_rows, grid_cols = params.rows // g, params.cols // g
    index = np.arange(grid_rows * grid_cols)
    span = np.arange(-halo, g + halo)
    rows = ((index // grid_cols) * g)[:, None, None] + span[:, None]
    cols = ((index % grid_cols) * g)[:, None, None] + span[None, :]
    frame = (rows < 0) | (rows >= params.rows) | (cols < 0) | (cols >= params.cols)
    flat = np.clip(rows, 0, params.rows - 1) * params.cols + np.clip(cols, 0, params.cols - 1)
    dirs = _padded_directions(params, halo)[:, rows + halo, cols + halo]
    windows = _Windows(flat, frame, dirs)
    for array in windows:
        array.setflags(write=False)
    return windows


def pixels_for_grids(grids, scanner_params: ScannerParams, feature_params: FeatureParams):
    """Flat pixel indices that ``compute_features(..., grids=grids)`` reads: the ones to scan."""
    halo = normal_halo_px(feature_params)
    return pixels_of_grids(grids, scanner_params, feature_params.grid_px, halo_px=halo)


def feature_indices_of_grids(grids, scanner_params: ScannerParams, feature_params: FeatureParams):
    """Indices into the full vector of the grids' features, in ``compute_features`` order."""
    layout = feature_layout(scanner_params, feature_params)
    index = check_grid_indices(grids, layout.n_grids)
    return (index[:, None] * layout.per_grid + np.arange(layout.per_grid)).ravel()


def grids_of_features(
    feature_indices, scanner_params: ScannerParams, feature_params: FeatureParams
):
    """The grid index of each feature index."""
    layout = feature_layout(scanner_params, feature_params)
    return check_grid_indices(feature_indices, layout.n_features) // layout.per_grid


def feature_index_table(scanner_params: ScannerParams, feature_params: FeatureParams):
    """One row per feature: feature, name, grid, grid_row, grid_col, kind (min, max, mean,
    phi, theta), bin (-1 for distances) and bin_centre_deg (NaN for distances)."""
    layout = feature_layout(scanner_params, feature_params)
    bins = layout.bins
    kinds = np.array(list(DISTANCE_KINDS) + ["phi"] * bins + ["theta"] * bins)
    bin_in_kind = np.concatenate(
        [np.full(len(DISTANCE_KINDS), -1), np.arange(bins), np.arange(bins)]
    )
    centres = np.concatenate(
        [
            np.full(len(DISTANCE_KINDS), np.nan),
            phi_bin_centres_deg(bins),
            theta_bin_centres_deg(bins),
        ]
    )
    feature = np.arange(layout.n_features)
    grid, slot = np.divmod(feature, layout.per_grid)
    grid_row, grid_col = np.divmod(grid, layout.grid_cols)
    table = pd.DataFrame(
        {
            "feature": feature,
            "grid": grid,
            "grid_row": grid_row,
            "grid_col": grid_col,
            "kind": kinds[slot],
            "bin": bin_in_kind[slot],
            "bin_centre_deg": centres[slot],
        }
    )
    slot_names = [
        f"{kind}{b:02d}" if b >= 0 else kind for kind, b in zip(kinds, bin_in_kind, strict=True)
    ]
    names = [
        f"r{r:02d}c{c:02d}_{slot}"
        for r in range(layout.grid_rows)
        for c in range(layout.grid_cols)
        for slot in slot_names
    ]
    table.insert(1, "name", names)
    return table


def normal_bin_maps(range_image, scanner_params: ScannerParams, feature_params: FeatureParams):
    """Per-pixel latitude and longitude bins, (rows, cols) each, ``bins`` where a pixel has
    none: the "normals" phase of the paper's Fig. 2, from the same code the features use."""
    image = check_range_image(range_image, scanner_params)
    return _image_bins(image, scanner_params, feature_params)
