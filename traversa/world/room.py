"""The walled room of Sec. V-B: four static walls around the robot's start and objects of
the four types scattered over the floor, drawn from a seeded generator.

The robot starts at the origin facing +x (as in every ``World``); the room is centred there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from traversa.config import RobotParams, RoomParams
from traversa.errors import TraversaError
from traversa.world.scene import ObjectSpec, WallSpec, place_apart

#: Draws allowed per object before the whole room is drawn again, and rooms before giving up.
_PLACEMENT_TRIES = 500
_ROOM_TRIES = 50


class RoomError(TraversaError):
    """A room that cannot be drawn with the given parameters (too many or too big objects)."""


@dataclass(frozen=True)
class Room:
    """One room: its walls and the objects as placed (before the robot moves any)."""

    objects: list[ObjectSpec]
    walls: list[WallSpec]
    size_m: float


#: Walls are built of blocks at most this long: a block's bounding sphere is small, so
#: the ray caster's cone cull skips it for most rays (one 6 m box is tested by every ray).
WALL_BLOCK_M = 1.0


def _blocks(lo: float, hi: float) -> list[tuple[float, float]]:
    """(centre, half length) of equal blocks of at most WALL_BLOCK_M covering [lo, hi]."""
    n = math.ceil((hi - lo) / WALL_BLOCK_M)
    length = (hi - lo) / n
    return [(lo + length * (i + 0.5), length / 2) for i in range(n)]


def room_walls(params: RoomParams) -> list[WallSpec]:
    """Four walls whose inner faces bound the square [-size/2, size/2]^2, each a row of
    blocks: the two along y run past the corners, the two along x fit between them."""
    half, t, h = params.size_m / 2, params.wall_thickness_m, params.wall_height_m
    outer = half + t / 2
    walls = []
    for c, b in _blocks(-half - t, half + t):
        walls += [WallSpec(sx * outer, c, t / 2, b, h) for sx in (1, -1)]
    for c, b in _blocks(-half, half):
        walls += [WallSpec(c, sy * outer, b, t / 2, h) for sy in (1, -1)]
    return walls


def _sample_object(rng: np.random.Generator, params: RoomParams) -> ObjectSpec:
    """Shape, size, yaw and position uniform; the centre anywhere the footprint fits."""
    shape = params.shapes[rng.integers(len(params.shapes))]
    size = round(float(rng.uniform(params.size_min_m, params.size_max_m)), 4)
    yaw = round(float(rng.uniform(0.0, 180.0)), 2)
    probe = ObjectSpec(shape=str(shape), size=size, x=0.0, y=0.0, yaw_deg=yaw)
    reach = params.size_m / 2 - probe.footprint_radius() - params.gap_m
    x, y = (round(float(v), 4) for v in rng.uniform(-reach, reach, size=2))
    return ObjectSpec(shape=str(shape), size=size, x=x, y=y, yaw_deg=yaw)


def sample_room(seed: np.random.SeedSequence | int, params: RoomParams, robot: RobotParams) -> Room:
    """``n_objects`` objects inside the walls, their footprint circles ``gap_m`` apart
    from each other, from the walls and from the robot's start footprint."""
    rng = np.random.default_rng(seed)
    for _ in range(_ROOM_TRIES):
        placed = place_apart(
            lambda: _sample_object(rng, params),
            params.n_objects,
            params.gap_m,
            robot,
            _PLACEMENT_TRIES,
        )
        if placed is not None:
            return Room(objects=placed, walls=room_walls(params), size_m=params.size_m)
    raise RoomError(
        f"room: cannot place {params.n_objects} objects of up to {params.size_max_m} m "
        f"in a {params.size_m} m room; use fewer or smaller objects or a larger room"
    )


def room_seeds(seed: int, n_rooms: int) -> list[tuple[np.random.SeedSequence, ...]]:
    """Per room, (layout seed, run seed): every controller of a room gets the same run
    seed, so the same random turns are drawn from the same stream."""
    return [tuple(child.spawn(2)) for child in np.random.SeedSequence(seed).spawn(n_rooms)]


def objects_at(objects: list[ObjectSpec], states: np.ndarray) -> list[ObjectSpec]:
    """The objects moved to ``states`` ((objects, 7): xyz + xyzw), for top-down drawing:
    the footprint's centre and heading (a lying cylinder's axis, else the local x axis)."""
    moved = []
    for o, state in zip(objects, np.asarray(states), strict=True):
        x, y, z, w = state[3:]
        if o.shape == "cylinder_lying":  # Bullet's cylinder axis: the local z axis
            ax, ay = 2 * (x * z + y * w), 2 * (y * z - x * w)
        else:
            ax, ay = 1 - 2 * (y * y + z * z), 2 * (x * y + z * w)
        yaw = math.degrees(math.atan2(ay, ax)) if math.hypot(ax, ay) > 1e-9 else o.yaw_deg
        moved.append(ObjectSpec(o.shape, o.size, float(state[0]), float(state[1]), yaw, o.length))
    return moved
