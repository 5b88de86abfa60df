"""The robot's seven hand-coded actions, as pure data and geometry.

Each action holds its wheel commands constant for a fixed duration: an arc of constant
speed and turn rate whose chord points along the action's heading, so the seven actions
drive the robot in seven directions (paper, Sec. IV). With the chord at angle h, the yaw
turns by 2h along the way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from traversa.config import ActionParams


@dataclass(frozen=True)
class Action:
    """One action: constant body speed and yaw rate for ``duration_s``."""

    name: str
    heading_deg: float
    duration_s: float
    speed_mps: float
    yaw_rate_radps: float
    expected_m: float
    """Length of the chord travelled in free space."""
    spin_rad: float = 0.0
    """Non-zero for a turn in place by this angle (+ is left): no displacement, and the
    action succeeds by the yaw it turns, not by its progress (``turn_in_place``)."""

    @property
    def expected_direction(self) -> np.ndarray:
        """Unit vector, in the robot's starting frame, of the free-space displacement."""
        h = math.radians(self.heading_deg)
        return np.array([math.cos(h), math.sin(h)])

    def reference(self, t: float) -> tuple[float, float, float]:
        """Pose (x, y, yaw) reached in free space after ``t`` seconds, in the start frame."""
        t = min(max(t, 0.0), self.duration_s)
        w, v = self.yaw_rate_radps, self.speed_mps
        if abs(w) < 1e-12:
            return v * t, 0.0, 0.0
        yaw = w * t
        return v / w * math.sin(yaw), v / w * (1.0 - math.cos(yaw)), yaw


def make_actions(params: ActionParams) -> list[Action]:
    """The action set: arcs of chord ``displacement_m`` along each heading."""
    actions = []
    for name, heading in zip(params.names, params.headings_deg, strict=True):
        h = math.radians(heading)
        # The arc turning by 2h has its chord at h; arc length = chord * h / sin(h).
        arc = params.displacement_m if h == 0 else params.displacement_m * h / math.sin(h)
        actions.append(
            Action(
                name=name,
                heading_deg=heading,
                duration_s=params.duration_s,
                speed_mps=arc / params.duration_s,
                yaw_rate_radps=2.0 * h / params.duration_s,
                expected_m=params.displacement_m,
            )
        )
    return actions


def turn_in_place(angle_rad: float, duration_s: float) -> Action:
    """A rotation on the spot by ``angle_rad`` in ``duration_s``: the random turn of a robot
    that perceives no afforded action. The seven actions all drive forward, so a robot
    pressed against a box has no action that leaves; a differential drive turns in place."""
    return Action(
        name="turn_in_place",
        heading_deg=0.0,
        duration_s=duration_s,
        speed_mps=0.0,
        yaw_rate_radps=angle_rad / duration_s,
        expected_m=0.0,
        spin_rad=angle_rad,
    )
