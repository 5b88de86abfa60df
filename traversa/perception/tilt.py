"""The scanner's tilt as a rotation: how a scanner pitched and rolled on its mount sees
(the reality profile's tilted scans, a real scanner's pose undone by levelling)."""

from __future__ import annotations

import math

import numpy as np


def tilt_rotation(pitch_deg: float, roll_deg: float) -> np.ndarray:
    """Rotation (3, 3) of the scanner's frame about its own y (pitch, + looks down, as
    the scanner's y axis points left) and then x (roll, + tips the left end up)."""
    p, r = math.radians(pitch_deg), math.radians(roll_deg)
    cp, sp, cr, sr = math.cos(p), math.sin(p), math.cos(r), math.sin(r)
    pitch = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    roll = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return pitch @ roll
