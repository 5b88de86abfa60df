"""The "reality" profile: the training world perturbed the way a real Kurt3D differs from
its simulation (Sec. V-D's substitute, since there is no real robot here).

Sensing: range noise and lost echoes of the SICK LMS200, a pitch and roll offset of the
servo-tilted scanner per scan. Physics: each object's mass and friction off by tens of
percent, and the robot's start pose off by centimetres and degrees. Every draw comes
from a passed-in Generator; a profile of zeros changes nothing, bit for bit.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from traversa.config import RealityParams, ScannerParams, WorldParams
from traversa.perception import scanner
from traversa.perception.tilt import tilt_rotation
from traversa.world.scene import ObjectSpec

__all__ = [
    "OFF",
    "TiltedScanner",
    "displace",
    "draw_dynamics",
    "draw_pose_error",
    "draw_tilt",
    "same_physics",
    "scan",
]

#: The profile switched off: the training world.
OFF = RealityParams(
    range_noise_std_m=0.0,
    dropout_share=0.0,
    pixel_dropout_share=0.0,
    tilt_std_deg=0.0,
    downscale=1,
    mass_spread=0.0,
    friction_spread=0.0,
    pose_std_m=0.0,
    pose_std_deg=0.0,
)


# -- sensing ----------------------------------------------------------------------------


def draw_tilt(profile: RealityParams, rng: np.random.Generator) -> tuple[float, float]:
    """(pitch_deg, roll_deg) offset of one scan; (0, 0) and no draw when switched off."""
    if profile.tilt_std_deg == 0:
        return 0.0, 0.0
    pitch, roll = rng.standard_normal(2) * profile.tilt_std_deg
    return float(pitch), float(roll)


class TiltedScanner:
    """A world seen through a scanner whose frame is rotated by ``tilt`` (scanner frame):
    what ``scanner.scan`` needs of a world (``scanner_pose``, ``cast_rays``), nothing more."""

    def __init__(self, world, tilt: np.ndarray):
        self.world = world
        self.tilt = np.asarray(tilt, dtype=np.float64)

    def scanner_pose(self) -> tuple[np.ndarray, np.ndarray]:
        origin, rotation = self.world.scanner_pose()
        return origin, rotation @ self.tilt

    def cast_rays(self, starts: np.ndarray, ends: np.ndarray, near=None) -> np.ndarray:
        return self.world.cast_rays(starts, ends, near=near)


def scan(
    world,
    scanner_params: ScannerParams,
    profile: RealityParams,
    rng: np.random.Generator,
    tilt_deg: tuple[float, float] | None = None,
) -> np.ndarray:
    """One range image (rows, cols) float32 as the perturbed scanner reads it.

    In order: the scanner frame tilted (``tilt_deg``, else drawn); the scan read at
    ``downscale`` times the image's resolution with the range noise of ``scanner.scan``
    at ``range_noise_std_m`` (hit readings, clipped to the range; in quadrature with the
    scanner's own ``noise_std_m``); each hit reading's echo lost with probability
    ``dropout_share`` (it reads max range, as a SICK reports no echo); then each pixel
    the mean of its valid readings (max range if none); then each hit pixel of the image
    lost with probability ``pixel_dropout_share`` (a lost echo at the final resolution,
    which no averaging hides). Last, the robot reads its scan as the package's range
    images are read: a max-range pixel where the floor lies within range (from the
    scanner's height above it) is a lost echo, unknown (NaN: ``scanner.mark_unknown``).
    Off components draw nothing and touch nothing: the profile switched off is
    ``scanner.scan`` exactly.
    """
    pitch, roll = draw_tilt(profile, rng) if tilt_deg is None else tilt_deg
    seen = (
        world if (pitch, roll) == (0.0, 0.0) else TiltedScanner(world, tilt_rotation(pitch, roll))
    )
    k = profile.downscale
    read = scanner_params
    if k > 1:
        read = dataclasses.replace(read, rows=read.rows * k, cols=read.cols * k, supersample=1)
    if profile.range_noise_std_m > 0:
        std = math.hypot(scanner_params.noise_std_m, profile.range_noise_std_m)
        read = dataclasses.replace(read, noise_std_m=std)
    image = scanner.scan(seen, read, rng=rng)
    if profile.dropout_share > 0:
        lost = rng.random(image.shape) < profile.dropout_share
        lost &= ~scanner.miss_mask(image, read)
        image[lost] = np.float32(read.max_range_m)
    if k > 1:
        image = _downscale(image, k, read)
    if profile.pixel_dropout_share > 0:
        lost = rng.random(image.shape) < profile.pixel_dropout_share
        lost &= ~scanner.miss_mask(image, scanner_params)
        image[lost] = np.float32(scanner_params.max_range_m)
    if profile.dropout_share > 0 or profile.pixel_dropout_share > 0:
        height = float(world.scanner_pose()[0][2])
        image = scanner.mark_unknown(image, scanner_params, height)
    return image


def same_physics(a: RealityParams, b: RealityParams, scanner_params: ScannerParams) -> bool:
    """Whether one Generator gives the same physics under profiles ``a`` and ``b``: they
    differ in range noise at most, and :func:`scan` draws as many values under each
    (noise drawn under both or under neither), so every draw after the scan (the
    actions' pose errors) is the same, and so is every outcome."""

    def drawn(p: RealityParams) -> bool:
        return math.hypot(scanner_params.noise_std_m, p.range_noise_std_m) > 0

    quiet = dataclasses.replace(a, range_noise_std_m=0.0)
    return quiet == dataclasses.replace(b, range_noise_std_m=0.0) and drawn(a) == drawn(b)


def _downscale(image: np.ndarray, k: int, params: ScannerParams) -> np.ndarray:
    """Each k x k block's mean over its valid (non-miss) readings; max range if none."""
    rows, cols = image.shape[0] // k, image.shape[1] // k
    blocks = image.astype(np.float64).reshape(rows, k, cols, k)
    valid = ~scanner.miss_mask(blocks, params)
    count = valid.sum(axis=(1, 3))
    total = np.where(valid, blocks, 0.0).sum(axis=(1, 3))
    out = np.full((rows, cols), params.max_range_m)
    np.divide(total, count, out=out, where=count > 0)
    return out.astype(np.float32)


# -- physics ----------------------------------------------------------------------------


def draw_dynamics(
    objects: list[ObjectSpec],
    profile: RealityParams,
    world_params: WorldParams,
    rng: np.random.Generator,
) -> list[ObjectSpec]:
    """The objects with their mass and friction off by U(1 - spread, 1 + spread), each
    object its own factors (of its own nominal values, else the world's); unchanged
    objects (not copies with the same values) when both spreads are zero."""
    if profile.mass_spread == 0 and profile.friction_spread == 0:
        return list(objects)
    out = []
    for o in objects:
        mass_factor, friction_factor = rng.uniform(-1.0, 1.0, 2)
        changes = {}
        if profile.mass_spread > 0:
            nominal = world_params.object_mass_kg if o.mass_kg is None else o.mass_kg
            changes["mass_kg"] = nominal * (1.0 + profile.mass_spread * float(mass_factor))
        if profile.friction_spread > 0:
            nominal = world_params.object_friction if o.friction is None else o.friction
            changes["friction"] = nominal * (1.0 + profile.friction_spread * float(friction_factor))
        out.append(dataclasses.replace(o, **changes))
    return out


def draw_pose_error(profile: RealityParams, rng: np.random.Generator) -> tuple[float, float, float]:
    """(dx_m, dy_m, dyaw_deg): where the robot really starts, in the frame it was meant
    to start in; zeros and no draw when switched off."""
    if profile.pose_std_m == 0 and profile.pose_std_deg == 0:
        return 0.0, 0.0, 0.0
    dx, dy, dyaw = rng.standard_normal(3)
    return (
        float(dx) * profile.pose_std_m,
        float(dy) * profile.pose_std_m,
        float(dyaw) * profile.pose_std_deg,
    )


def displace(objects: list[ObjectSpec], pose_error: tuple[float, float, float]) -> list[ObjectSpec]:
    """The scene in the frame of a robot that starts at ``pose_error`` instead of the
    origin: the world always builds the robot at the origin, so the objects move by the
    inverse transform. A zero error returns the objects unchanged."""
    dx, dy, dyaw_deg = pose_error
    if (dx, dy, dyaw_deg) == (0.0, 0.0, 0.0):
        return list(objects)
    c, s = math.cos(math.radians(dyaw_deg)), math.sin(math.radians(dyaw_deg))
    out = []
    for o in objects:
        rx, ry = o.x - dx, o.y - dy
        out.append(
            dataclasses.replace(
                o, x=c * rx + s * ry, y=-s * rx + c * ry, yaw_deg=o.yaw_deg - dyaw_deg
            )
        )
    return out
