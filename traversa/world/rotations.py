"""Rotations about the vertical, as the simulator and the recordings orient bodies."""

from __future__ import annotations

import math


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """The xyzw quaternion of a rotation by ``yaw`` radians about z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))
