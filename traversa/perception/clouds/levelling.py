"""The scanner's pose: a real scan moved into the model's scanner frame, level with the
floor scanner_height_m below, from a known height and tilt or from the floor it sees.

The models were trained on a level scanner at ``robot.scanner_height_m``; a range image
taken higher or tilted puts the floor on other pixels and at other ranges, and every
feature below the horizon moves with it. Rotating the cloud level and shifting it to the
model's height undoes that (the part the scanner could not see stays unseen).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from traversa.config import RobotParams
from traversa.errors import TraversaError
from traversa.perception.tilt import tilt_rotation

#: Only points this far below the scanner (in its own, tilted frame) may be floor: keeps
#: out the walls and objects at the scanner's height, and the sky.
FLOOR_BELOW_M = 0.1
#: A point within this distance of a plane supports it (a SICK's noise is ~1 cm).
FLOOR_INLIER_M = 0.02
#: Planes tilted more than this from the scanner's own vertical are not a floor: a
#: scanner tilted further is not one the models can be helped with anyway.
MAX_TILT_DEG = 30.0
#: Fewer floor points than this is no floor in view.
MIN_FLOOR_POINTS = 200
#: RANSAC: planes through 3 random points, each scored on the same random sample.
RANSAC_PLANES = 256
RANSAC_SCORED_POINTS = 4000
#: Seed of every draw: the same cloud gives the same pose, run after run.
RANSAC_SEED = 16
#: Least-squares refits on the inliers, each with the inliers of the previous fit...
REFITS = 3
#: ... within 3 robust standard deviations (1.4826 MAD) of its residuals, but no less
#: than this: on a clean floor the band narrows and drops the bottoms of objects
#: standing on it, which a fixed 2 cm band averages in (a millimetre of height).
REFIT_MIN_INLIER_M = 0.005


class LevellingError(TraversaError):
    """No floor to level the scan by; the message says what was found instead."""


@dataclass(frozen=True)
class ScannerPose:
    """Where a real scanner sat: its optical centre's height above the floor and its
    tilt, in the sense of ``tilt_rotation`` (pitch + looks down, roll + tips
    the left end up)."""

    height_m: float
    pitch_deg: float = 0.0
    roll_deg: float = 0.0

    def to_dict(self) -> dict:
        return {
            "height_m": round(self.height_m, 6),
            "pitch_deg": round(self.pitch_deg, 6),
            "roll_deg": round(self.roll_deg, 6),
        }


@dataclass(frozen=True)
class FloorFit:
    """The pose read off the floor, and how many points the floor plane holds."""

    pose: ScannerPose
    n_inliers: int


def to_model_frame(points: np.ndarray, pose: ScannerPose, robot: RobotParams) -> np.ndarray:
    """Points of a scanner at ``pose`` in the model's scanner frame: rotated level
    (tilt_rotation maps the tilted frame's vectors to the level one), then raised or
    lowered so the floor lies robot.scanner_height_m below the origin."""
    level = points @ tilt_rotation(pose.pitch_deg, pose.roll_deg).T
    level[:, 2] += pose.height_m - robot.scanner_height_m
    return level


def pose_of_floor(normal: np.ndarray, offset: float) -> ScannerPose:
    """The pose of a scanner that sees the floor plane n . p + d = 0 (n unit, pointing
    up toward the scanner, d > 0): height d, and the tilt whose rotation takes n to the
    vertical, n = (-sin p, cos p sin r, cos p cos r) (the third row of tilt_rotation)."""
    nx, ny, nz = normal
    return ScannerPose(
        height_m=float(offset),
        pitch_deg=math.degrees(math.asin(-np.clip(nx, -1.0, 1.0))),
        roll_deg=math.degrees(math.atan2(ny, nz)),
    )


def fit_floor(points: np.ndarray) -> FloorFit:
    """The floor plane of a scan, robustly: RANSAC over the points below the scanner
    (planes through 3 points, only near-level ones, scored by their inliers on one
    sample), then least-squares refits on the best plane's inliers among all of them.
    Seeded, so deterministic. A LevellingError when there is no floor in view.

    The best-supported level plane is taken for the floor: a table top that fills more
    of the view than the floor below it would be taken for it, and the height read off
    it; scans of the robot's surroundings from its own height see the floor first.
    """
    below = points[points[:, 2] < -FLOOR_BELOW_M]
    if len(below) < MIN_FLOOR_POINTS:
        raise LevellingError(
            f"no floor in view: {len(below)} points lie {FLOOR_BELOW_M} m or more below the"
            f" scanner, the floor fit needs {MIN_FLOOR_POINTS}"
        )
    rng = np.random.default_rng(RANSAC_SEED)
    normals, offsets = _planes_through_triples(
        below[rng.integers(len(below), size=(RANSAC_PLANES, 3))]
    )
    level = normals[:, 2] >= math.cos(math.radians(MAX_TILT_DEG))
    if not level.any():
        raise LevellingError(
            f"no floor in view: no plane through the points below the scanner is within"
            f" {MAX_TILT_DEG:g} deg of level"
        )
    normals, offsets = normals[level], offsets[level]
    sample = below[
        rng.choice(len(below), size=min(len(below), RANSAC_SCORED_POINTS), replace=False)
    ]
    support = (np.abs(sample @ normals.T + offsets) < FLOOR_INLIER_M).sum(axis=0)
    best = int(np.argmax(support))  # the first of equals: deterministic
    normal, offset = normals[best], offsets[best]
    band = FLOOR_INLIER_M
    for _ in range(REFITS):
        distance = np.abs(below @ normal + offset)
        inliers = below[distance < band]
        if len(inliers) < MIN_FLOOR_POINTS:
            raise LevellingError(
                f"no floor in view: the best near-level plane holds {len(inliers)} points,"
                f" the floor fit needs {MIN_FLOOR_POINTS}"
            )
        normal, offset = _least_squares_plane(inliers)
        residuals = inliers @ normal + offset
        spread = 1.4826 * np.median(np.abs(residuals - np.median(residuals)))
        band = float(np.clip(3.0 * spread, REFIT_MIN_INLIER_M, FLOOR_INLIER_M))
    tilt_deg = math.degrees(math.acos(min(1.0, normal[2])))
    if tilt_deg > MAX_TILT_DEG:
        raise LevellingError(
            f"no floor in view: the fitted plane is {tilt_deg:.1f} deg from level"
            f" (at most {MAX_TILT_DEG:g})"
        )
    return FloorFit(pose_of_floor(normal, offset), n_inliers=len(inliers))


def _planes_through_triples(triples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals (k, 3), turned up (n_z >= 0), and offsets (k,) of the planes
    n . p + d = 0 through each (3, 3) triple; degenerate triples get a zero normal, which
    no level test passes."""
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    norms = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, norms, out=np.zeros_like(normals), where=norms > 1e-12)
    normals *= np.where(normals[:, 2:] < 0, -1.0, 1.0)
    return normals, -(normals * triples[:, 0]).sum(axis=1)


def _least_squares_plane(points: np.ndarray) -> tuple[np.ndarray, float]:
    """The plane of least squared orthogonal distances: through the centroid, normal to
    the direction of least spread; turned to face the scanner (the origin, above it)."""
    centroid = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centroid, full_matrices=False)
    normal = vt[2]
    offset = -float(normal @ centroid)
    if offset < 0:
        normal, offset = -normal, -offset
    return normal, offset
