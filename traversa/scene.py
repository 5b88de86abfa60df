"""Scenes as data: the objects around the robot, and their JSON file format.

The robot always starts at the origin facing +x; a scene lists objects in that frame
(metres, degrees). ``size`` is a box's edge or a sphere's or cylinder's diameter.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

from traversa.config import SHAPES


class SceneError(ValueError):
    """A scene that cannot be built; the message names the object and field."""


@dataclass(frozen=True)
class ObjectSpec:
    """One object resting on the floor.

    ``yaw_deg`` turns the object about the vertical; for a lying cylinder it is the
    direction of its axis from +x (0: the robot driving forward pushes it along its axis,
    90: across it, so it can roll). ``length`` is a cylinder's length (default: ``size``).
    """

    shape: str
    size: float
    x: float
    y: float
    yaw_deg: float = 0.0
    length: float | None = None

    @property
    def cylinder_length(self) -> float:
        return self.size if self.length is None else self.length

    def footprint_radius(self) -> float:
        """Radius of a circle on the floor that contains the object's footprint."""
        if self.shape == "box":
            return self.size / math.sqrt(2.0)
        if self.shape == "cylinder_lying":
            return math.hypot(self.size, self.cylinder_length) / 2.0
        return self.size / 2.0

    def height(self) -> float:
        if self.shape == "cylinder_upright":
            return self.cylinder_length
        return self.size

    def to_dict(self) -> dict:
        d = asdict(self)
        if d["length"] is None:
            del d["length"]
        return d


@dataclass(frozen=True)
class WallSpec:
    """A static wall: an axis-aligned box standing on the floor, centred at (x, y)."""

    x: float
    y: float
    half_x_m: float
    half_y_m: float
    height_m: float


def _number(obj: dict, key: str, where: str, *, positive: bool = False) -> float:
    if key not in obj:
        raise SceneError(f"{where}: missing key {key!r}")
    value = obj[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise SceneError(f"{where}.{key}: expected a finite number, got {value!r}")
    if positive and value <= 0:
        raise SceneError(f"{where}.{key}: must be > 0, got {value!r}")
    return float(value)


_OBJECT_KEYS = {"shape", "size", "x", "y", "yaw_deg", "length"}


def object_from_dict(obj: dict, where: str) -> ObjectSpec:
    """Parse and check one object of a scene file."""
    if not isinstance(obj, dict):
        raise SceneError(f"{where}: expected an object, got {obj!r}")
    unknown = sorted(set(obj) - _OBJECT_KEYS)
    if unknown:
        raise SceneError(f"{where}: unknown key {unknown[0]!r}; known: {sorted(_OBJECT_KEYS)}")
    shape = obj.get("shape")
    if shape not in SHAPES:
        raise SceneError(f"{where}.shape: {shape!r} is not one of {list(SHAPES)}")
    size = _number(obj, "size", where, positive=True)
    if size > 5.0:
        raise SceneError(f"{where}.size: {size} m is larger than 5 m")
    length = None
    if "length" in obj:
        length = _number(obj, "length", where, positive=True)
        if shape not in ("cylinder_upright", "cylinder_lying"):
            raise SceneError(f"{where}.length: only cylinders have a length")
    yaw = _number(obj, "yaw_deg", where) if "yaw_deg" in obj else 0.0
    return ObjectSpec(
        shape=shape,
        size=size,
        x=_number(obj, "x", where),
        y=_number(obj, "y", where),
        yaw_deg=yaw,
        length=length,
    )


def scene_from_dict(data: dict, where: str = "scene") -> list[ObjectSpec]:
    """Parse a scene mapping ``{"objects": [...]}``; every problem names its place."""
    if not isinstance(data, dict):
        raise SceneError(f"{where}: expected a JSON object with key 'objects'")
    unknown = sorted(set(data) - {"objects"})
    if unknown:
        raise SceneError(f"{where}: unknown key {unknown[0]!r}; a scene has only 'objects'")
    objects = data.get("objects")
    if not isinstance(objects, list):
        raise SceneError(f"{where}.objects: expected a list of objects")
    return [object_from_dict(o, f"{where}.objects[{i}]") for i, o in enumerate(objects)]


def load_scene(path: str | Path) -> list[ObjectSpec]:
    """Read a scene file; a malformed file is a SceneError naming the file and place."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise SceneError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise SceneError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    return scene_from_dict(data, where=str(path))


def scene_to_dict(objects: list[ObjectSpec]) -> dict:
    return {"objects": [o.to_dict() for o in objects]}
