"""Exact ray casting against the world's primitives (floor, boxes, spheres, cylinders).

Pure numpy, 15-25x faster than Bullet's ``rayTestBatch`` for a full scan; same
contract: the hit fraction along start -> end per ray, 1.0 when nothing is hit.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

#: Slack of the float32 cone cull, in cosine units: far above its rounding (~1e-6), so it
#: only ever skips rays that cannot come near the primitive's bounding sphere.
_CONE_SLACK = 1e-4
#: Relative inflation of bounding radii for the float64 segment cull.
_RADIUS_SLACK = 1e-6
#: Up to this many (ray, primitive) pairs of a kind, their exact tests run as one batch
#: (``_Pairs``): fewer numpy calls. Beyond, one primitive at a time: no gathering of its
#: parameters per pair. The same numbers either way, only the time differs.
_BATCH_PAIRS = 8192


@dataclass(frozen=True)
class Primitive:
    """A solid in world coordinates: ``kind`` is "box" (``dims``: 3 half extents),
    "sphere" (``dims``: radius) or "cylinder" (``dims``: radius, half height; its axis
    is the local z axis, as in Bullet). ``rotation`` maps local to world coordinates."""

    kind: str
    centre: np.ndarray
    rotation: np.ndarray
    dims: tuple[float, ...]

    @functools.cached_property
    def _bounding_radius(self) -> float:
        """``bounding_radius``, computed once (a scene held still is cast many times)."""
        return self.bounding_radius()

    @property
    def radius_sq(self) -> float:
        """dims[0] squared (a sphere's radius), as Python squares a float."""
        return self.dims[0] ** 2

    def bounding_radius(self) -> float:
        if self.kind == "box":
            return float(np.linalg.norm(self.dims))
        if self.kind == "sphere":
            return float(self.dims[0])
        if self.kind == "cylinder":
            return float(np.hypot(self.dims[0], self.dims[1]))
        raise ValueError(f"unknown primitive kind {self.kind!r}")


def quaternion_matrix(q) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w), Bullet's order."""
    x, y, z, w = (float(v) for v in q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def cast(
    starts: np.ndarray,
    ends: np.ndarray,
    primitives: list[Primitive],
    floor: bool = True,
    near: NearRays | None = None,
) -> np.ndarray:
    """Hit fraction (N,) of each ray start -> end: the nearest hit among the floor plane
    z = 0 (crossed downwards) and the primitives; 1.0 for no hit. A ray starting inside a
    primitive does not see it, as in Bullet.

    Each ray's result is elementwise arithmetic on that ray alone, so it is bitwise the
    same whatever else is in the batch: the culls (a float32 cone test per primitive for
    a shared origin, else a float64 segment-to-sphere distance) have a wide slack and only
    skip rays the exact test would call a miss anyway. ``near``, for rays from a shared
    origin, replaces the cone test with the caller's knowledge of how its rays are laid
    out (a scanner's image, ``scanner.scan``): it must return a superset of the rays that
    come within a bounding sphere, and then changes no result, only the time.
    """
    ends = np.asarray(ends, dtype=np.float64)
    starts = np.asarray(starts, dtype=np.float64)
    if ends.ndim != 2 or ends.shape[1] != 3:
        raise ValueError(f"ray ends must have shape (N, 3), got {ends.shape}")
    starts = np.broadcast_to(starts, ends.shape)
    n = len(ends)
    out = np.ones(n)
    if n == 0:
        return out
    ox, oy, oz = starts[:, 0], starts[:, 1], starts[:, 2]
    d = [ends[:, k] - starts[:, k] for k in range(3)]
    if floor:
        ez = ends[:, 2]
        down = (oz > 0.0) & (ez < 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(down, oz / (oz - ez), 1.0)
    if not primitives:
        return out
    shared = starts.strides[0] == 0 or bool((starts == starts[0]).all())
    if shared and near is not None:
        candidates = _near_candidates(starts[0], d, primitives, near)
    elif shared:
        candidates = _cone_candidates(starts[0], d, primitives)
    else:
        candidates = _segment_candidates(starts, d, primitives)
    origin = [ox, oy, oz]
    for kind, exact in _EXACT.items():
        chosen = [
            (prim, idx)
            for prim, idx in zip(primitives, candidates, strict=True)
            if prim.kind == kind and idx is not None and len(idx)
        ]
        if sum(len(idx) for _, idx in chosen) <= _BATCH_PAIRS:
            batches = [(_Pairs.of(chosen), None)] if chosen else []
        else:
            batches = [(prim, idx) for prim, idx in chosen]
        for prim, idx in batches:
            rays = prim.rays if idx is None else idx
            o = [c[:1] if shared else c[rays] for c in origin]
            t = exact(prim, o, [c[rays] for c in d])
            if idx is None:  # pairs: a ray may come once per primitive
                np.minimum.at(out, rays, t)
            else:
                out[rays] = np.minimum(out[rays], t)
    return out


class NearRays(Protocol):
    """For rays from a shared origin, and bounding spheres (``centres`` (P, 3) in world
    coordinates, ``radii`` (P,)) that do not hold the origin: per sphere, indices of the
    rays whose direction may pass within it. At least every ray that does; more only
    costs time."""

    def __call__(self, centres: np.ndarray, radii: np.ndarray) -> list[np.ndarray]: ...


def _bounding_spheres(origin: np.ndarray, d: list[np.ndarray], primitives: list[Primitive]):
    """Per primitive: its bounding sphere's centre and inflated radius, and whether no ray
    can reach the sphere (``far``) or the shared origin is (about) inside it (``inside``)."""
    length_sq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    reach = math.sqrt(float(length_sq.max())) * (1.0 + 1e-5) if len(length_sq) else 0.0
    centres = np.array([prim.centre for prim in primitives], dtype=np.float64).reshape(-1, 3)
    radii = np.array([prim._bounding_radius for prim in primitives]) * (1.0 + _RADIUS_SLACK)
    radii += 1e-9
    offset = centres - origin
    distance = np.sqrt((offset * offset).sum(axis=1))
    far = distance - radii > reach
    inside = ~far & (distance <= radii * 1.01)
    return centres, radii, far, inside


def _near_candidates(origin, d, primitives: list[Primitive], near: NearRays):
    """Per primitive, the rays ``near`` says may reach it (or None: none can)."""
    centres, radii, far, inside = _bounding_spheres(origin, d, primitives)
    result: list[np.ndarray | None] = [None] * len(primitives)
    for i in np.flatnonzero(inside):
        result[i] = np.arange(len(d[0]))
    some = np.flatnonzero(~far & ~inside)
    if some.size:
        for i, rays in zip(some, near(centres[some], radii[some]), strict=True):
            result[i] = rays
    return result


def _cone_candidates(origin: np.ndarray, d: list[np.ndarray], primitives: list[Primitive]):
    """Per primitive, indices of the rays from the shared ``origin`` whose direction lies
    in the cone around its bounding sphere (or None: no ray can reach it)."""
    u = np.empty((3, len(d[0])), dtype=np.float32)
    for k in range(3):
        u[k] = d[k]
    length = np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    with np.errstate(invalid="ignore", divide="ignore"):
        u *= 1.0 / length
    result: list[np.ndarray | None] = [None] * len(primitives)
    centres, radii, far, inside = _bounding_spheres(origin, d, primitives)
    for i in np.flatnonzero(inside):
        result[i] = np.arange(len(d[0]))
    cones, axes = [], []
    for i in np.flatnonzero(~far & ~inside):
        to_centre = centres[i] - origin
        distance = float(np.linalg.norm(to_centre))
        cones.append((i, np.sqrt(1.0 - (radii[i] / distance) ** 2) - _CONE_SLACK))
        axes.append(to_centre / distance)
    if axes:
        dots = np.asarray(axes, dtype=np.float32) @ u
        for row, (i, cos_half) in enumerate(cones):
            result[i] = np.flatnonzero(dots[row] >= cos_half)
    return result


def _segment_candidates(starts: np.ndarray, d: list[np.ndarray], primitives: list[Primitive]):
    """Per primitive, indices of the rays whose segment comes within its bounding sphere."""
    dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    result = []
    for prim in primitives:
        oc = [prim.centre[k] - starts[:, k] for k in range(3)]
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.clip((oc[0] * d[0] + oc[1] * d[1] + oc[2] * d[2]) / dd, 0.0, 1.0)
        s = np.nan_to_num(s)
        gap = [oc[k] - s * d[k] for k in range(3)]
        radius = prim.bounding_radius() * (1.0 + 1e-4) + 1e-9
        near = gap[0] * gap[0] + gap[1] * gap[1] + gap[2] * gap[2] <= radius * radius
        result.append(np.flatnonzero(near))
    return result


class _PerPair:
    """A per-primitive table read out per (ray, primitive) pair: ``[k]`` (or ``[r, k]``)
    is entry k (or r, k) of each pair's primitive. The exact tests below read a batch of
    pairs as they read one primitive, and compute each pair's hit with the same
    operations on the same numbers."""

    def __init__(self, table: np.ndarray, which: np.ndarray):
        self.table, self.which = table, which

    def __getitem__(self, key):
        key = key if isinstance(key, tuple) else (key,)
        return self.table[(slice(None), *key)][self.which]


@dataclass(frozen=True)
class _Pairs:
    """(ray, primitive) pairs of primitives of one kind, read like one ``Primitive``."""

    rays: np.ndarray
    centre: _PerPair
    rotation: _PerPair
    dims: _PerPair
    radius_sq: np.ndarray

    @classmethod
    def of(cls, chosen: list[tuple[Primitive, np.ndarray]]) -> _Pairs:
        which = np.repeat(np.arange(len(chosen)), [len(idx) for _, idx in chosen])
        prims = [prim for prim, _ in chosen]
        return cls(
            rays=np.concatenate([idx for _, idx in chosen]),
            centre=_PerPair(np.array([p.centre for p in prims], dtype=np.float64), which),
            rotation=_PerPair(np.array([p.rotation for p in prims], dtype=np.float64), which),
            dims=_PerPair(np.array([p.dims for p in prims], dtype=np.float64), which),
            radius_sq=np.array([p.radius_sq for p in prims])[which],
        )


def _to_local(prim: Primitive | _Pairs, o, d):
    """Ray origins and directions in the primitive's frame, component by component."""
    r = prim.rotation
    rel = [o[k] - prim.centre[k] for k in range(3)]
    lo = [rel[0] * r[0, k] + rel[1] * r[1, k] + rel[2] * r[2, k] for k in range(3)]
    ld = [d[0] * r[0, k] + d[1] * r[1, k] + d[2] * r[2, k] for k in range(3)]
    return lo, ld


def _first_hit(t_in: np.ndarray, t_out: np.ndarray) -> np.ndarray:
    """Fraction of the entry into a convex solid spanning [t_in, t_out] along the ray;
    1.0 if it is missed, behind, beyond the end, or contains the ray's start."""
    hit = (t_in <= t_out) & (t_in >= 0.0) & (t_in <= 1.0)
    return np.where(hit, t_in, 1.0)


def _quadratic_span(a, b, c):
    """[t0, t1] where a t^2 + 2 b t + c <= 0 (a >= 0), empty (t0 > t1) if nowhere.
    Roots in the cancellation-free form q / a, c / q."""
    disc = b * b - a * c
    root = np.sqrt(np.maximum(disc, 0.0))
    q = -(b + np.copysign(root, b))
    with np.errstate(invalid="ignore", divide="ignore"):
        r1, r2 = q / a, c / q
    t0, t1 = np.fmin(r1, r2), np.fmax(r1, r2)
    # a == 0: the ray is parallel to the axis, inside the infinite cylinder everywhere or nowhere.
    flat = a == 0.0
    t0 = np.where(flat, np.where(c <= 0.0, -np.inf, np.inf), t0)
    t1 = np.where(flat, np.where(c <= 0.0, np.inf, -np.inf), t1)
    miss = (disc < 0.0) & ~flat
    return np.where(miss, np.inf, t0), np.where(miss, -np.inf, t1)


def _slab(o, d, half):
    """[t0, t1] where |o + t d| <= half; fmin/fmax drop the NaN of 0 * inf."""
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = 1.0 / d
        a, b = (-half - o) * inv, (half - o) * inv
    return np.fmin(a, b), np.fmax(a, b)


def _box(prim: Primitive | _Pairs, o, d) -> np.ndarray:
    lo, ld = _to_local(prim, o, d)
    t_in, t_out = _slab(lo[0], ld[0], prim.dims[0])
    for k in (1, 2):
        a, b = _slab(lo[k], ld[k], prim.dims[k])
        t_in, t_out = np.fmax(t_in, a), np.fmin(t_out, b)
    return _first_hit(t_in, t_out)


def _sphere(prim: Primitive | _Pairs, o, d) -> np.ndarray:
    rel = [o[k] - prim.centre[k] for k in range(3)]
    a = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    b = rel[0] * d[0] + rel[1] * d[1] + rel[2] * d[2]
    c = rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2] - prim.radius_sq
    return _first_hit(*_quadratic_span(a, b, c))


def _cylinder(prim: Primitive | _Pairs, o, d) -> np.ndarray:
    lo, ld = _to_local(prim, o, d)
    radius, half_height = prim.dims[0], prim.dims[1]
    a = ld[0] * ld[0] + ld[1] * ld[1]
    b = lo[0] * ld[0] + lo[1] * ld[1]
    c = lo[0] * lo[0] + lo[1] * lo[1] - radius * radius
    t_in, t_out = _quadratic_span(a, b, c)
    z_in, z_out = _slab(lo[2], ld[2], half_height)
    return _first_hit(np.fmax(t_in, z_in), np.fmin(t_out, z_out))


_EXACT = {"box": _box, "sphere": _sphere, "cylinder": _cylinder}
