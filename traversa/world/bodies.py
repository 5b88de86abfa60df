"""The bodies of the physics world, built in a Bullet client: the robot (one rigid body),
the scene's objects (boxes, spheres, cylinders, open bins) and a room's static walls. Only
``world.sim`` calls these with its client, whose attributes are pybullet's (its
constants too): pybullet is imported there alone."""

from __future__ import annotations

import math

from traversa.config import RobotParams, WorldParams
from traversa.world.rotations import yaw_quaternion
from traversa.world.scene import BIN_WALL_M, ObjectSpec, WallSpec

#: Collision group of the robot (``World`` casts its rays with a mask that excludes it).
ROBOT_GROUP = 4
#: Wall segments of a trash bin's compound shape: with the bottom, pybullet's limit of 16
#: children per compound (MAX_COMPOUND_COLLISION_SHAPES; more are silently dropped).
_BIN_SEGMENTS = 15


def build_robot(b, r: RobotParams) -> int:
    """One rigid body: the chassis box, the scanner head on it, four caster spheres.

    The whole robot is frictionless: its drive force, not floor friction, moves and
    holds it, and its smooth shell slides along what it touches. One rigid body (not a
    multibody of fixed links) makes a step 20% cheaper.
    """
    caster_r = r.ground_clearance_m / 2.0 if r.ground_clearance_m > 0 else 0.005
    head_h = r.height_m - r.ground_clearance_m - r.body_height_m
    base_z = r.ground_clearance_m + r.body_height_m / 2
    corners = [
        (sx * (r.length_m / 2 - caster_r), sy * (r.width_m / 2 - caster_r))
        for sx in (1, -1)
        for sy in (1, -1)
    ]
    shape = b.createCollisionShapeArray(
        shapeTypes=[b.GEOM_BOX, b.GEOM_BOX] + [b.GEOM_SPHERE] * 4,
        halfExtents=[
            [r.length_m / 2, r.width_m / 2, r.body_height_m / 2],
            [0.07, 0.09, head_h / 2],
        ]
        + [[0.0, 0.0, 0.0]] * 4,
        radii=[0.0, 0.0] + [caster_r] * 4,
        collisionFramePositions=[
            [0.0, 0.0, 0.0],
            [r.scanner_forward_m, 0.0, r.body_height_m / 2 + head_h / 2],
        ]
        + [[cx, cy, caster_r - base_z] for cx, cy in corners],
    )
    robot_id = b.createMultiBody(
        baseMass=r.mass_kg, baseCollisionShapeIndex=shape, basePosition=[0, 0, base_z]
    )
    b.changeDynamics(robot_id, -1, lateralFriction=0.0, rollingFriction=0.0, spinningFriction=0.0)
    b.setCollisionFilterGroupMask(robot_id, -1, ROBOT_GROUP, 0xFFFF)
    return robot_id


def build_object(b, w: WorldParams, o: ObjectSpec) -> int:
    yaw = math.radians(o.yaw_deg)
    quat = yaw_quaternion(yaw)
    inertia = None
    if o.shape == "box" and o.extents is not None:
        shape = b.createCollisionShape(b.GEOM_BOX, halfExtents=[e / 2 for e in o.extents])
        z = o.extents[2] / 2
    elif o.shape == "box":
        shape = b.createCollisionShape(b.GEOM_BOX, halfExtents=[o.size / 2] * 3)
        z = o.size / 2
    elif o.shape in ("bin_upright", "bin_lying"):
        shape, inertia = _bin_shape(b, o)
        z = o.cylinder_length / 2 if o.shape == "bin_upright" else o.size / 2
        if o.shape == "bin_lying":
            quat = b.multiplyTransforms(
                [0, 0, 0], quat, [0, 0, 0], b.getQuaternionFromEuler([0, math.pi / 2, 0])
            )[1]
    elif o.shape == "sphere":
        shape = b.createCollisionShape(b.GEOM_SPHERE, radius=o.size / 2)
        z = o.size / 2
    elif o.shape == "cylinder_upright":
        shape = b.createCollisionShape(b.GEOM_CYLINDER, radius=o.size / 2, height=o.cylinder_length)
        z = o.cylinder_length / 2
    else:  # cylinder_lying: Bullet's cylinder axis is z; lay it along x, then yaw.
        shape = b.createCollisionShape(b.GEOM_CYLINDER, radius=o.size / 2, height=o.cylinder_length)
        z = o.size / 2
        quat = b.multiplyTransforms(
            [0, 0, 0], quat, [0, 0, 0], b.getQuaternionFromEuler([0, math.pi / 2, 0])
        )[1]
    mass = w.object_mass_kg if o.mass_kg is None else o.mass_kg
    body = b.createMultiBody(
        baseMass=mass,
        baseCollisionShapeIndex=shape,
        basePosition=[o.x, o.y, z],
        baseOrientation=quat,
    )
    if inertia is not None:
        b.changeDynamics(body, -1, localInertiaDiagonal=[mass * i for i in inertia])
    b.changeDynamics(
        body,
        -1,
        lateralFriction=w.object_friction if o.friction is None else o.friction,
        rollingFriction=w.object_rolling_friction,
        spinningFriction=w.object_rolling_friction,
        restitution=0.0,
        # Placed exactly at rest, an object starts asleep, as Bullet puts resting
        # bodies to sleep; a touch wakes it. Ten awake objects make a step 5x dearer.
        activationState=b.ACTIVATION_STATE_ENABLE_SLEEPING | b.ACTIVATION_STATE_SLEEP,
    )
    return body


def _bin_shape(b, o: ObjectSpec) -> tuple[int, tuple[float, float, float]]:
    """An open-top hollow cylinder as one compound: ``_BIN_SEGMENTS`` thin wall boxes
    on a ring and a bottom disc, axis along local z, centred at the body's origin.

    Bullet gives a compound the inertia of its bounding box; a bin's is a thin tube's
    (plus the disc), so the per-kilogram inertia diagonal is returned to be set.
    """
    r, h, t = o.size / 2, o.cylinder_length, BIN_WALL_M
    n = _BIN_SEGMENTS
    # Segments touch at their outer corners: a polygon circumscribing the outer circle.
    half_width = r * math.tan(math.pi / n)
    angles = [2 * math.pi * k / n for k in range(n)]
    mid = r - t / 2
    shape = b.createCollisionShapeArray(
        shapeTypes=[b.GEOM_BOX] * n + [b.GEOM_CYLINDER],
        halfExtents=[[t / 2, half_width, h / 2]] * n + [[0.0, 0.0, 0.0]],
        radii=[0.0] * n + [r - t],
        lengths=[0.0] * n + [t],
        collisionFramePositions=[[mid * math.cos(a), mid * math.sin(a), 0.0] for a in angles]
        + [[0.0, 0.0, -h / 2 + t / 2]],
        collisionFrameOrientations=[yaw_quaternion(a) for a in angles] + [(0.0, 0.0, 0.0, 1.0)],
    )
    # Per kg: the tube's I_axis = r^2, I_across = r^2 / 2 + h^2 / 12 (bottom neglected).
    across = r * r / 2 + h * h / 12
    return shape, (across, across, r * r)


def build_wall(b, w: WorldParams, wall: WallSpec) -> int:
    """A static (mass 0) box standing on the floor: it never moves; the robot's contact
    with it is reported as ``touched_wall``, not among the touched objects."""
    shape = b.createCollisionShape(
        b.GEOM_BOX, halfExtents=[wall.half_x_m, wall.half_y_m, wall.height_m / 2]
    )
    body = b.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=shape,
        basePosition=[wall.x, wall.y, wall.height_m / 2],
    )
    b.changeDynamics(body, -1, lateralFriction=w.object_friction, restitution=0.0)
    return body
