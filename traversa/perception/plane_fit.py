"""The plane-fit normals' bins, compiled (numba): one pass over a window's pixels.

What ``features`` describes as the ``plane`` estimator, pixel by pixel: the edge-free
window of each pixel found by shrinking it while its integral-image edge count is not
zero, the least-squares tangents from integral images of the points rounded to 10 um
(int64 here: the sums are exact integers, as int32 modulo 2**32 would give them), their
cross product turned toward the scanner, and its latitude and longitude bins, found by
counting bin edges as ``numpy.searchsorted`` does. Every floating-point operation is the
one numpy would do, in the same order and without fused multiply-adds, so the bins equal
those of the array formulation bit for bit, and any window gives a pixel the same bins.

Unknown pixels (NaN: a lost echo, a pixel no point of a cloud landed in) are no edge:
the window keeps its size and fits the plane over the hits it holds. Its sums then come
with the count of hits and the sums of their columns and rows, and the tangents are the
centred moments, n sum(u p) - sum(u) sum(p), which are n times the full window's where
nothing is unknown. Two hits on either side of one unknown pixel are tested for a depth
jump as if they were neighbours, so a lost echo on a silhouette does not join its two
surfaces. A window with no unknown pixel takes the full window's arithmetic, so images
without unknown pixels give the same bits as before.
"""

from __future__ import annotations

import numpy as np

from traversa.blas import numba  # with a cache folder it can write

#: The fewest hits a window with unknown pixels fits a plane to.
MIN_FIT_POINTS = 6


@numba.njit(cache=True, error_model="numpy")
def _integral(values):
    """Inclusive integral image of (channels, rows, cols) int64 values, in place."""
    channels, rows, cols = values.shape
    for k in range(channels):
        for i in range(rows):
            running = 0
            for j in range(cols):
                running += values[k, i, j]
                values[k, i, j] = running + (values[k, i - 1, j] if i > 0 else 0)
    return values


@numba.njit(cache=True, error_model="numpy")
def _box(table, k, i, j, h):
    """Sum of channel k over [i - h, i + h] x [j - h, j + h] (one pixel inside)."""
    return (
        table[k, i + h, j + h]
        - table[k, i - h - 1, j + h]
        - table[k, i + h, j - h - 1]
        + table[k, i - h - 1, j - h - 1]
    )


@numba.njit(cache=True, error_model="numpy")
def _count_le(edges, x):
    """``np.searchsorted(edges, x, side="right")``: edges <= x, for sorted edges."""
    n = 0
    for e in edges:
        if e <= x:
            n += 1
    return n


@numba.njit(cache=True, error_model="numpy")
def window_bins(
    r,
    hit,
    unknown,
    wanted,
    dirs,
    halo,
    support_m,
    pixel_rad,
    max_px,
    depth_jump,
    depth_jump_min_m,
    inverse_step,
    sin_phi_edges,
    theta_edges,
    pole,
    bins,
    with_normals,
):
    """Latitude and longitude bins, and unit normals, of the ``wanted`` pixels of a window.

    ``r`` (R, C) ranges, ``hit`` (R, C) hits (neither misses nor unknown), ``unknown``
    (R, C) unknown pixels, ``wanted`` (R, C) the pixels to bin
    (at least ``halo`` inside), ``dirs`` (R, C, 3) beam directions. Returns two (R, C)
    int64 arrays, ``bins`` where a pixel has no normal (or is not wanted), and the
    (R, C, 3) unit normals, NaN there (a (1, 1, 3) placeholder without ``with_normals``:
    the features need only the bins).
    """
    rows, cols = r.shape
    phi_bin = np.full((rows, cols), bins, dtype=np.int64)
    theta_bin = np.full((rows, cols), bins, dtype=np.int64)
    normals = np.full((rows, cols, 3) if with_normals else (1, 1, 3), np.nan)
    any_unknown = False
    for i in range(rows):
        for j in range(cols):
            if unknown[i, j]:
                any_unknown = True
    # Edge pixels: misses, and hits on a depth jump to a 4-neighbouring hit (or to the hit
    # beyond one unknown pixel). Channels 10-12, with unknown pixels only: hits, their
    # columns and their rows.
    values = np.zeros((13 if any_unknown else 10, rows, cols), dtype=np.int64)
    for i in range(rows):
        for j in range(cols):
            if not hit[i, j] and not unknown[i, j]:
                values[9, i, j] = 1
    for i in range(rows):
        for j in range(cols):
            for di, dj in ((1, 0), (0, 1), (2, 0), (0, 2)):
                a_i, a_j = i + di, j + dj
                if a_i >= rows or a_j >= cols or not (hit[i, j] and hit[a_i, a_j]):
                    continue
                if (di == 2 or dj == 2) and not unknown[i + di // 2, j + dj // 2]:
                    continue
                a, b = r[i, j], r[a_i, a_j]
                limit = min(a, b) * depth_jump
                limit = max(limit, depth_jump_min_m)
                if abs(a - b) > limit:
                    values[9, i, j] = 1
                    values[9, a_i, a_j] = 1
    edge = values[9].copy()
    # Moments: the points rounded to integers q, q times the column, q times the row.
    # A miss is an edge pixel, which no window sums over, so its moments stay zero.
    for k in range(3):
        for i in range(rows):
            for j in range(cols):
                if not hit[i, j]:
                    continue
                q = np.int64(np.rint((r[i, j] * dirs[i, j, k]) * inverse_step))
                values[k, i, j] = q
                values[3 + k, i, j] = q * j
                values[6 + k, i, j] = q * i
    if any_unknown:
        for i in range(rows):
            for j in range(cols):
                if hit[i, j]:
                    values[10, i, j] = 1
                    values[11, i, j] = j
                    values[12, i, j] = i
    table = _integral(values)
    for i in range(halo, rows - halo):
        for j in range(halo, cols - halo):
            if not wanted[i, j] or edge[i, j] or not hit[i, j]:
                continue
            h = np.floor(support_m / (r[i, j] * pixel_rad))
            half = int(min(max(h, 1.0), float(max_px)))
            while half >= 1 and _box(table, 9, i, j, half) > 0:
                half -= 1
            if half < 1:
                continue
            s0 = _box(table, 0, i, j, half)
            s1 = _box(table, 1, i, j, half)
            s2 = _box(table, 2, i, j, half)
            n = (2 * half + 1) * (2 * half + 1)
            if any_unknown:
                n = _box(table, 10, i, j, half)
            if n == (2 * half + 1) * (2 * half + 1):
                cx = float(_box(table, 3, i, j, half) - j * s0)
                cy = float(_box(table, 4, i, j, half) - j * s1)
                cz = float(_box(table, 5, i, j, half) - j * s2)
                rx = float(_box(table, 6, i, j, half) - i * s0)
                ry = float(_box(table, 7, i, j, half) - i * s1)
                rz = float(_box(table, 8, i, j, half) - i * s2)
            else:
                if n < MIN_FIT_POINTS:
                    continue
                sj = _box(table, 11, i, j, half)
                si = _box(table, 12, i, j, half)
                cx = float(n * _box(table, 3, i, j, half) - sj * s0)
                cy = float(n * _box(table, 4, i, j, half) - sj * s1)
                cz = float(n * _box(table, 5, i, j, half) - sj * s2)
                rx = float(n * _box(table, 6, i, j, half) - si * s0)
                ry = float(n * _box(table, 7, i, j, half) - si * s1)
                rz = float(n * _box(table, 8, i, j, half) - si * s2)
            nx = cy * rz - cz * ry
            ny = cz * rx - cx * rz
            nz = cx * ry - cy * rx
            px = r[i, j] * dirs[i, j, 0]
            py = r[i, j] * dirs[i, j, 1]
            pz = r[i, j] * dirs[i, j, 2]
            if nx * px + ny * py + nz * pz > 0:
                nx, ny, nz = -nx, -ny, -nz
            norm = np.sqrt(nx * nx + ny * ny + nz * nz)
            if not norm > 0:
                continue
            if with_normals:
                normals[i, j, 0] = nx / norm
                normals[i, j, 1] = ny / norm
                normals[i, j, 2] = nz / norm
            sin_phi = nz / norm
            phi_bin[i, j] = _count_le(sin_phi_edges, sin_phi)
            if abs(sin_phi) >= pole:
                continue
            x, y = -nx, -ny
            pseudo = np.copysign(1.0 - x / (abs(x) + abs(y)), y)
            theta_bin[i, j] = _count_le(theta_edges, pseudo) % bins
    return phi_bin, theta_bin, normals
