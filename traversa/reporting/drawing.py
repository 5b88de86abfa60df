"""Objects and the robot drawn from above, for every figure of a scene (01, 04, 05, 06)."""

from __future__ import annotations

import math

from matplotlib import patches, transforms

from traversa.config import RobotParams
from traversa.reporting.style import (
    SHAPE_COLOURS,
)
from traversa.world.scene import ObjectSpec


def draw_object(ax, o: ObjectSpec, alpha: float = 0.85) -> None:
    """The object's footprint on the floor, top-down."""
    colour = SHAPE_COLOURS[o.shape]
    if o.shape in ("sphere", "cylinder_upright"):
        ax.add_patch(patches.Circle((o.x, o.y), o.size / 2, color=colour, alpha=alpha))
        return
    if o.shape == "bin_upright":  # an open top: a ring
        ring = patches.Circle((o.x, o.y), o.size / 2, fill=False, color=colour, lw=1.5)
        ax.add_patch(ring)
        return
    if o.shape == "box":
        w, h = o.box_extents[:2]
    else:
        w, h = o.cylinder_length, o.size
    rect = patches.Rectangle((-w / 2, -h / 2), w, h, color=colour, alpha=alpha)
    rect.set_transform(
        transforms.Affine2D().rotate_deg(o.yaw_deg).translate(o.x, o.y) + ax.transData
    )
    ax.add_patch(rect)


def draw_robot(ax, robot: RobotParams, pose=(0.0, 0.0, 0.0), colour="0.25", alpha=0.9) -> None:
    x, y, yaw = pose
    rect = patches.Rectangle(
        (-robot.length_m / 2, -robot.width_m / 2),
        robot.length_m,
        robot.width_m,
        facecolor=colour,
        alpha=alpha,
    )
    rect.set_transform(transforms.Affine2D().rotate(yaw).translate(x, y) + ax.transData)
    ax.add_patch(rect)
    ax.arrow(x, y, 0.2 * math.cos(yaw), 0.2 * math.sin(yaw), width=0.015, color="white")
