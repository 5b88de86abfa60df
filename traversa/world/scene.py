"""Scenes as data: the objects around the robot, and their JSON file format.

The robot always starts at the origin facing +x; a scene lists objects in that frame
(metres, degrees). ``size`` is a box's edge or a sphere's or cylinder's diameter.

Beyond the training shapes, scenes may hold objects never seen in training (Sec. V-D's
office objects): trash bins (open-top hollow cylinders, upright or lying) and boxes of
three extents. Their extra fields are opt-in: an object without them reads and writes
exactly the keys it always had.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from traversa.config import SHAPES, RobotParams
from traversa.errors import TraversaError, clip, read_document

#: Shapes that scenes may hold but the training sampler never draws: a trash bin is an
#: open-top hollow cylinder of outer diameter ``size`` and height ``length``, with a
#: wall and a bottom ``BIN_WALL_M`` thick.
NOVEL_SHAPES = ("bin_upright", "bin_lying")
ALL_SHAPES = SHAPES + NOVEL_SHAPES
#: Wall and bottom thickness of a trash bin (a thin plastic or sheet-metal bin).
BIN_WALL_M = 0.01
_CYLINDRICAL = ("cylinder_upright", "cylinder_lying", "bin_upright", "bin_lying")
_LYING = ("cylinder_lying", "bin_lying")
#: Optional fields, written only when set, so old scenes keep their exact JSON.
_OPTIONAL = ("length", "extents", "mass_kg", "friction")


class SceneError(TraversaError):
    """A scene that cannot be built; the message names the object and field."""


@dataclass(frozen=True)
class ObjectSpec:
    """One object resting on the floor.

    ``yaw_deg`` turns the object about the vertical; for a lying cylinder it is the
    direction of its axis from +x (0: the robot driving forward pushes it along its axis,
    90: across it, so it can roll). ``length`` is a cylinder's or bin's length (default:
    ``size``). Opt-in: ``extents`` (x, y, z) makes a box of three edges (``size`` is then
    their maximum); ``mass_kg`` and ``friction`` override the world's shared material.
    """

    shape: str
    size: float
    x: float
    y: float
    yaw_deg: float = 0.0
    length: float | None = None
    extents: tuple[float, float, float] | None = None
    mass_kg: float | None = None
    friction: float | None = None

    @property
    def cylinder_length(self) -> float:
        return self.size if self.length is None else self.length

    @property
    def box_extents(self) -> tuple[float, float, float]:
        """A box's edges along its own x, y, z (a cube's are all ``size``)."""
        return self.extents if self.extents is not None else (self.size,) * 3

    def footprint_radius(self) -> float:
        """Radius of a circle on the floor that contains the object's footprint."""
        if self.shape == "box":
            ex, ey, _ = self.box_extents
            return math.hypot(ex, ey) / 2.0
        if self.shape in _LYING:
            return math.hypot(self.size, self.cylinder_length) / 2.0
        return self.size / 2.0

    def height(self) -> float:
        if self.shape in ("cylinder_upright", "bin_upright"):
            return self.cylinder_length
        if self.shape == "box":
            return self.box_extents[2]
        return self.size

    def to_dict(self) -> dict:
        d = asdict(self)
        for key in _OPTIONAL:
            if d[key] is None:
                del d[key]
        if "extents" in d:
            d["extents"] = list(d["extents"])
        return d


@dataclass(frozen=True)
class WallSpec:
    """A static wall: an axis-aligned box standing on the floor, centred at (x, y)."""

    x: float
    y: float
    half_x_m: float
    half_y_m: float
    height_m: float


def robot_clearance(o: ObjectSpec, robot: RobotParams) -> float:
    """Distance from the object's footprint circle to the footprint rectangle of the robot
    at the origin facing +x."""
    dx = max(abs(o.x) - robot.length_m / 2, 0.0)
    dy = max(abs(o.y) - robot.width_m / 2, 0.0)
    return math.hypot(dx, dy) - o.footprint_radius()


def place_apart(
    draw: Callable[[], ObjectSpec],
    n: int,
    gap_m: float,
    robot: RobotParams,
    tries: int,
) -> list[ObjectSpec] | None:
    """``n`` objects from ``draw``, each drawn again (up to ``tries`` times) until its
    footprint circle is ``gap_m`` clear of the robot's and of those already placed; None
    when one cannot be placed, so the caller draws the whole scene again."""
    placed: list[ObjectSpec] = []
    for _ in range(n):
        for _ in range(tries):
            o = draw()
            if robot_clearance(o, robot) < gap_m:
                continue
            if all(
                math.hypot(o.x - p.x, o.y - p.y)
                >= o.footprint_radius() + p.footprint_radius() + gap_m
                for p in placed
            ):
                placed.append(o)
                break
        else:
            return None
    return placed


def _number(obj: dict, key: str, where: str, *, positive: bool = False) -> float:
    if key not in obj:
        raise SceneError(f"{where}: missing key {key!r}")
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise SceneError(f"{where}.{key}: expected a finite number, got {clip(value)}")
    if positive and value <= 0:
        raise SceneError(f"{where}.{key}: must be > 0, got {clip(value)}")
    return float(value)


_OBJECT_KEYS = {"shape", "size", "x", "y", "yaw_deg", *_OPTIONAL}


def _extents(obj: dict, where: str) -> tuple[float, float, float]:
    value = obj["extents"]
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise SceneError(f"{where}.extents: expected a list of 3 numbers, got {clip(value)}")
    out = []
    for k, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise SceneError(f"{where}.extents[{k}]: expected a finite number, got {clip(v)}")
        if not 0 < v <= 5.0:
            raise SceneError(f"{where}.extents[{k}]: must be in (0, 5] m, got {clip(v)}")
        out.append(float(v))
    return tuple(out)


def object_from_dict(obj: dict, where: str) -> ObjectSpec:
    """Parse and check one object of a scene file."""
    if not isinstance(obj, dict):
        raise SceneError(f"{where}: expected an object, got {clip(obj)}")
    unknown = sorted(set(obj) - _OBJECT_KEYS)
    if unknown:
        raise SceneError(f"{where}: unknown key {clip(unknown[0])}; known: {sorted(_OBJECT_KEYS)}")
    shape = obj.get("shape")
    if shape not in ALL_SHAPES:
        raise SceneError(f"{where}.shape: {clip(shape)} is not one of {list(ALL_SHAPES)}")
    extents = None
    if "extents" in obj:
        if shape != "box":
            raise SceneError(f"{where}.extents: only boxes have extents")
        extents = _extents(obj, where)
        if "size" in obj and _number(obj, "size", where) != max(extents):
            raise SceneError(f"{where}.size: a box with extents has size max(extents) or none")
        size = max(extents)
    else:
        size = _number(obj, "size", where, positive=True)
    if size > 5.0:
        raise SceneError(f"{where}.size: {size} m is larger than 5 m")
    length = None
    if "length" in obj:
        length = _number(obj, "length", where, positive=True)
        if shape not in _CYLINDRICAL:
            raise SceneError(f"{where}.length: only cylinders and bins have a length")
    if shape in NOVEL_SHAPES and (size <= 4 * BIN_WALL_M or (length or size) <= 2 * BIN_WALL_M):
        raise SceneError(f"{where}.size: a bin must be wider than {4 * BIN_WALL_M} m")
    mass = None
    if "mass_kg" in obj:
        mass = _number(obj, "mass_kg", where, positive=True)
        if mass > 1000.0:
            raise SceneError(f"{where}.mass_kg: {mass} kg is more than 1000 kg")
    friction = None
    if "friction" in obj:
        friction = _number(obj, "friction", where)
        if not 0.0 <= friction <= 10.0:
            raise SceneError(f"{where}.friction: must be in [0, 10], got {friction!r}")
    yaw = _number(obj, "yaw_deg", where) if "yaw_deg" in obj else 0.0
    return ObjectSpec(
        shape=shape,
        size=size,
        x=_number(obj, "x", where),
        y=_number(obj, "y", where),
        yaw_deg=yaw,
        length=length,
        extents=extents,
        mass_kg=mass,
        friction=friction,
    )


def scene_from_dict(data: dict, where: str = "scene") -> list[ObjectSpec]:
    """Parse a scene mapping ``{"objects": [...]}``; every problem names its place."""
    if not isinstance(data, dict):
        raise SceneError(f"{where}: expected a JSON object with key 'objects'")
    unknown = sorted(set(data) - {"objects"})
    if unknown:
        raise SceneError(f"{where}: unknown key {clip(unknown[0])}; a scene has only 'objects'")
    objects = data.get("objects")
    if not isinstance(objects, list):
        raise SceneError(f"{where}.objects: expected a list of objects")
    return [object_from_dict(o, f"{where}.objects[{i}]") for i, o in enumerate(objects)]


def load_scene(path: str | Path) -> list[ObjectSpec]:
    """Read a scene file; a malformed file is a SceneError naming the file and place."""
    return scene_from_dict(read_document(path, SceneError), where=str(path))


def scene_to_dict(objects: list[ObjectSpec]) -> dict:
    return {"objects": [o.to_dict() for o in objects]}
