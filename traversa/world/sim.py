"""The physics world: the only module that talks to pybullet.

A ``World`` owns one DIRECT-mode Bullet client, so several worlds can live in one
process. The robot is a chassis on frictionless casters, driven by force-limited
tracking of its action's arc: whatever stops it (or not) is decided by Bullet's
contact dynamics, never by what kind of object it touched.
"""

from __future__ import annotations

import contextlib
import gc
import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from traversa.config import RobotParams, WorldParams
from traversa.world import bodies, raycast
from traversa.world.bodies import ROBOT_GROUP
from traversa.world.robot import Action
from traversa.world.scene import ObjectSpec, WallSpec


@contextlib.contextmanager
def _silenced_c_output():
    """Bullet's C code prints its build time and ``argv[0]=`` straight to the process's
    stdout and stderr, which would corrupt ``--json`` output: send them to /dev/null."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)


with _silenced_c_output():
    import pybullet  # noqa: E402
    from pybullet_utils import bullet_client  # noqa: E402

#: pybullet silently drops rays at its batch limit of 16384 (bullet3 issue 4215).
RAY_BATCH = 16383
#: Rays are cast with a mask that excludes the robot's collision group.
_RAY_MASK = 0xFFFF & ~ROBOT_GROUP
#: Contacts are sampled every this many steps during an action.
_CONTACT_EVERY = 8
#: Gains of the drive's arc tracking (1/s) and its velocity loop time constant (s).
_POSITION_GAIN = 4.0
_YAW_GAIN = 4.0
_VELOCITY_TAU = 0.05
_MAX_YAW_RATE = 3.0


@dataclass
class ActionOutcome:
    """What really happened when the robot ran one action from the scene's start state."""

    success: bool
    """The robot was not forced to stop: its progress reached the success fraction."""
    progress_m: float
    """Displacement along the action's expected direction."""
    end_pose: tuple[float, float, float]
    touched: tuple[int, ...]
    """Indices of the scene objects the robot touched."""
    object_shift_m: np.ndarray
    """How far each object's centre moved on the floor."""
    steps: int
    trajectory: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    """Rows (t, x, y, yaw) of the robot, when recorded."""
    object_trajectory: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 7)))
    """(samples, objects, 7): position and quaternion of each object, when recorded."""
    touched_wall: bool = False
    """The robot touched a wall (a static body of ``reset(..., walls)``)."""


def _yaw_of(quat) -> float:
    """Heading (rotation about z) of an xyzw quaternion."""
    x, y, z, w = quat
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


#: ``World._held_scene`` before the scene is read inside ``World.still``.
_NOT_READ = object()


def _drop_renderer(client) -> None:
    """Unload pybullet's built-in software renderer (``getCameraImage``'s TinyRenderer) from
    ``client``: it turns every new body's shapes into a render mesh (a convex hull each),
    half the cost of a rebuild, and nothing here renders. The physics is untouched
    (tests/world/test_sim.py); a static plugin once unloaded cannot be loaded again."""
    client.unloadPlugin(client.loadPlugin("tinyRendererPlugin"))


class World:
    """A floor, the robot at the origin facing +x, and the scene's objects."""

    def __init__(self, world: WorldParams, robot: RobotParams):
        self.params = world
        self.robot_params = robot
        with _silenced_c_output():
            self._bullet = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)
        _drop_renderer(self._bullet)
        self.object_ids: list[int] = []
        self.wall_ids: list[int] = []
        self.robot_id = -1
        self.time_s = 0.0
        self._held = 0
        self._held_scene = _NOT_READ
        self._shapes: tuple[int, tuple | None] | None = None

    # -- building -----------------------------------------------------------------

    def reset(self, objects: list[ObjectSpec], walls: Sequence[WallSpec] = ()) -> None:
        """Rebuild the world from scratch: bitwise repeatable, unlike restoreState.

        ``walls`` (opt-in, default none) are static boxes built after the objects, so the
        objects' body ids, and so every episode, are the same with or without them.
        """
        self._build(objects, walls)
        for _ in range(self.params.settle_steps):
            self._bullet.stepSimulation()

    def _build(self, objects: list[ObjectSpec], walls: Sequence[WallSpec]) -> None:
        """The floor, the robot, the objects and the walls as given, before any step."""
        self._check_not_held("reset")
        self._shapes = None
        b = self._bullet
        b.resetSimulation()
        b.setGravity(0, 0, -self.params.gravity_mps2)
        b.setPhysicsEngineParameter(
            fixedTimeStep=self.params.time_step_s,
            numSolverIterations=self.params.solver_iterations,
            deterministicOverlappingPairs=1,
        )
        self.time_s = 0.0
        floor_shape = b.createCollisionShape(pybullet.GEOM_PLANE)
        self.floor_id = b.createMultiBody(0, floor_shape)
        b.changeDynamics(self.floor_id, -1, lateralFriction=self.params.floor_friction)
        r = self.robot_params
        self.robot_id = bodies.build_robot(b, r)
        self._robot_mass = r.mass_kg
        self._robot_yaw_inertia = r.mass_kg * (r.length_m**2 + r.width_m**2) / 12.0
        self.object_ids = [bodies.build_object(b, self.params, o) for o in objects]
        self.wall_ids = [bodies.build_wall(b, self.params, w) for w in walls]

    def overlaps(
        self, objects: list[ObjectSpec], walls: Sequence[WallSpec] = (), tolerance_m: float = 0.002
    ) -> list[str]:
        """What interpenetrates as given, before Bullet pushes it apart: one description
        per pair (robot, objects, walls) deeper than ``tolerance_m``. Such a scene cannot
        exist, and its outcomes would be the ejection's, so entry points refuse it. The
        world is left rebuilt as given; call :meth:`reset` before acting."""
        self._build(objects, walls)
        named = [("the robot", self.robot_id)]
        named += [
            (f"objects[{i}] ({o.shape})", bid)
            for i, (o, bid) in enumerate(zip(objects, self.object_ids, strict=True))
        ]
        named += [(f"walls[{i}]", bid) for i, bid in enumerate(self.wall_ids)]
        found = []
        for i, (name_a, a) in enumerate(named):
            for name_b, c in named[i + 1 :]:
                if name_a.startswith("walls") and name_b.startswith("walls"):
                    continue  # a room's wall blocks meet by design
                points = self._bullet.getClosestPoints(a, c, distance=0.0)
                depth = -min((p[8] for p in points), default=0.0)
                if depth > tolerance_m:
                    found.append(f"{name_a} and {name_b} overlap by {depth * 100:.1f} cm")
        return found

    # -- look-ahead ---------------------------------------------------------------

    def save_state(self) -> int:
        """Bullet's in-memory snapshot of the whole simulation (for a look-ahead that is
        then undone). Deterministic, but not bitwise equal to a rebuild (about 4e-7 m
        after contacts) and it does not restore sleeping: never used for the dataset."""
        return self._bullet.saveState()

    def restore_state(self, state_id: int, time_s: float) -> None:
        """Back to ``save_state``'s snapshot; ``time_s`` is the clock to restore with it."""
        self._check_not_held("restore_state")
        self._bullet.restoreState(stateId=state_id)
        self.time_s = time_s

    def remove_state(self, state_id: int) -> None:
        self._bullet.removeState(state_id)

    # -- sensing ------------------------------------------------------------------

    def robot_pose(self) -> tuple[float, float, float]:
        """(x, y, yaw) of the robot's centre on the floor."""
        pos, quat = self._bullet.getBasePositionAndOrientation(self.robot_id)
        return pos[0], pos[1], _yaw_of(quat)

    def scanner_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Scanner origin (3,) and rotation (3, 3) in world coordinates.

        The scanner frame: x forward, y left, z up, at the scanner's optical centre; it
        follows the robot's yaw only (roll and pitch of the chassis stay ~0 on a flat floor).
        """
        x, y, yaw = self.robot_pose()
        r = self.robot_params
        c, s = math.cos(yaw), math.sin(yaw)
        origin = np.array(
            [x + c * r.scanner_forward_m, y + s * r.scanner_forward_m, r.scanner_height_m]
        )
        rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return origin, rotation

    def cast_rays(
        self, starts: np.ndarray, ends: np.ndarray, near: raycast.NearRays | None = None
    ) -> np.ndarray:
        """Hit fraction along each ray (1.0: nothing hit); the robot itself is invisible.

        Cast analytically by ``traversa.world.raycast`` against the shapes Bullet really holds
        (read back with getCollisionShapeData, posed by getBasePositionAndOrientation):
        a 360 x 360 scan of 10 objects takes about 10 ms instead of 130-350 ms in
        ``rayTestBatch`` (its per-ray, per-object GJK). The caster is exact; Bullet's GJK
        stops within 1 mm of a shape, so it reads up to 1 mm / cos(incidence) short:
        about 98.4% of pixels agree to 1 mm, 99.9% lie on the same surface, the rest on
        silhouettes (tests/world/test_raycast.py). If any body is not a primitive the caster
        knows (a mesh, a compound, a body with links), every ray goes to Bullet, so one
        scan never mixes the two sources. ``near``: see ``raycast.cast`` (a speed hint
        only; Bullet needs none).
        """
        scene = self._analytic_scene()
        if scene is None:
            return self.cast_rays_bullet(starts, ends)
        floor, primitives = scene
        return raycast.cast(starts, ends, primitives, floor=floor, near=near)

    @contextlib.contextmanager
    def still(self):
        """Inside, nothing moves: the bodies' shapes and poses are read once for every
        ``cast_rays`` (a decision's requests cast several times at one state; the read
        costs as much as a small cast), and acting or resetting raises. Nests."""
        self._held += 1
        try:
            yield self
        finally:
            self._held -= 1
            if not self._held:
                self._held_scene = _NOT_READ

    def _check_not_held(self, what: str) -> None:
        if self._held:
            raise RuntimeError(f"World.{what} inside World.still(): the world must not move there")

    @property
    def bullet(self):
        """The pybullet client, for diagnostics that read the world beyond these methods
        (``benchmarks/diagnose_stuck.py``); the package itself goes through World."""
        return self._bullet

    def primitives(self) -> list[raycast.Primitive] | None:
        """The exact ray-casting primitives of every body but the robot (None if some
        body's shape is unknown to ``traversa.world.raycast``)."""
        scene = self._analytic_scene()
        return None if scene is None else scene[1]

    def _analytic_scene(self) -> tuple[bool, list[raycast.Primitive]] | None:
        """(has floor, primitives) of every body but the robot, or None if some body's
        shape is unknown to ``traversa.world.raycast``; read once while held ``still``."""
        if not self._held:
            return self._read_analytic_scene()
        if self._held_scene is _NOT_READ:
            self._held_scene = self._read_analytic_scene()
        return self._held_scene

    def _read_analytic_scene(self) -> tuple[bool, list[raycast.Primitive]] | None:
        # pybullet's functions called directly, as in run_action: the client wrapper's
        # lookup per call would cost as much as the reads.
        cid = self._bullet._client
        n_bodies = pybullet.getNumBodies(physicsClientId=cid)
        if self._shapes is None or self._shapes[0] != n_bodies:
            self._shapes = (n_bodies, self._read_shapes(cid, n_bodies))
        shapes = self._shapes[1]
        if shapes is None:
            return None
        floor, bodies = shapes
        get_pose, matrix = pybullet.getBasePositionAndOrientation, raycast.quaternion_matrix
        primitives = []
        for body, kind, size, fixed in bodies:
            if fixed is not None:
                primitives.append(fixed)
                continue
            position, orientation = get_pose(body, physicsClientId=cid)
            primitives.append(
                raycast.Primitive(kind, np.array(position), matrix(orientation), size)
            )
        return floor, primitives

    def _read_shapes(self, cid: int, n_bodies: int):
        """(has floor, [(body, kind, dims, fixed)]) of every body but the robot, or None if
        some shape is unknown to ``traversa.world.raycast``. Shapes never change once built, so
        they are read once per set of bodies (``reset`` forgets them), and so are the
        static bodies' (mass 0: the walls) whole primitives, ``fixed``: Bullet never moves
        them and no World method does. Other bodies' poses are read at every read."""
        floor, bodies = False, []
        for i in range(n_bodies):
            body = pybullet.getBodyUniqueId(i, physicsClientId=cid)
            if body == self.robot_id:
                continue
            shapes = pybullet.getCollisionShapeData(body, -1, physicsClientId=cid)
            if pybullet.getNumJoints(body, physicsClientId=cid) != 0 or len(shapes) != 1:
                return None
            _, _, geometry, dims, _, local_pos, local_orn = shapes[0]
            if tuple(local_pos) != (0.0, 0.0, 0.0) or tuple(local_orn) != (0.0, 0.0, 0.0, 1.0):
                return None
            if geometry == pybullet.GEOM_PLANE:
                position, orientation = pybullet.getBasePositionAndOrientation(
                    body, physicsClientId=cid
                )
                if tuple(dims) != (0.0, 0.0, 1.0) or position != (0.0, 0.0, 0.0):
                    return None
                if orientation != (0.0, 0.0, 0.0, 1.0):
                    return None
                floor = True
                continue
            if geometry == pybullet.GEOM_BOX:
                kind, size = "box", (dims[0] / 2, dims[1] / 2, dims[2] / 2)
            elif geometry == pybullet.GEOM_SPHERE:
                kind, size = "sphere", (dims[0],)
            elif geometry == pybullet.GEOM_CYLINDER:
                kind, size = "cylinder", (dims[1], dims[0] / 2)  # dims: height, radius
            else:
                return None
            fixed = None
            if pybullet.getDynamicsInfo(body, -1, physicsClientId=cid)[0] == 0.0:
                position, orientation = pybullet.getBasePositionAndOrientation(
                    body, physicsClientId=cid
                )
                rotation = raycast.quaternion_matrix(orientation)
                fixed = raycast.Primitive(kind, np.array(position), rotation, size)
            bodies.append((body, kind, size, fixed))
        return floor, bodies

    def cast_rays_bullet(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """``cast_rays`` through Bullet's rayTestBatch: the reference, and the fallback
        for shapes the analytic caster does not know."""
        starts = np.ascontiguousarray(starts, dtype=np.float64)
        ends = np.ascontiguousarray(ends, dtype=np.float64)
        n = len(starts)
        out = np.ones(n)
        was_enabled = gc.isenabled()
        gc.disable()  # building the result tuples is cheaper without collector passes
        try:
            for lo in range(0, n, RAY_BATCH):
                hi = min(lo + RAY_BATCH, n)
                hits = self._bullet.rayTestBatch(
                    starts[lo:hi], ends[lo:hi], collisionFilterMask=_RAY_MASK
                )
                if len(hits) != hi - lo:
                    raise RuntimeError(
                        f"pybullet returned {len(hits)} ray results for {hi - lo} rays"
                    )
                out[lo:hi] = [h[2] if h[0] >= 0 else 1.0 for h in hits]
        finally:
            if was_enabled:
                gc.enable()
        return out

    def object_states(self) -> np.ndarray:
        """(objects, 7): position and quaternion of each object."""
        b = self._bullet
        rows = [sum(b.getBasePositionAndOrientation(i), ()) for i in self.object_ids]
        return np.array(rows, dtype=np.float64).reshape(len(self.object_ids), 7)

    def _touching(self) -> set[int]:
        found = set()
        for contact in self._bullet.getContactPoints(bodyA=self.robot_id):
            other = contact[2]
            if other != self.floor_id:
                found.add(other)
        return found

    # -- acting -------------------------------------------------------------------

    def run_action(
        self, action: Action, success_fraction: float = 1.0, record_every: int = 0
    ) -> ActionOutcome:
        """Drive the action's arc with force-limited tracking, from the current state.

        The run ends after ``duration_s``, or as soon as the outcome is settled: once the
        progress reaches ``success_fraction`` of the expected chord (success), or once it
        cannot reach it any more even at top speed (failure).
        """
        self._check_not_held("run_action")
        r, dt = self.robot_params, self.params.time_step_s
        # pybullet's functions called directly: the client wrapper's attribute lookup
        # would cost a fifth of the step time.
        cid, robot = self._bullet._client, self.robot_id
        get_pose, get_velocity = pybullet.getBasePositionAndOrientation, pybullet.getBaseVelocity
        apply_force, apply_torque = pybullet.applyExternalForce, pybullet.applyExternalTorque
        step_simulation, frame = pybullet.stepSimulation, pybullet.WORLD_FRAME
        x0, y0, yaw0 = self.robot_pose()
        c0, s0 = math.cos(yaw0), math.sin(yaw0)
        # Plain floats and locals in the step loop: numpy scalars and attribute lookups
        # there cost more than the arithmetic (same IEEE operations, same bits).
        dir_x, dir_y = (float(v) for v in action.expected_direction)
        speed_ff, yaw_rate_ff, reference = action.speed_mps, action.yaw_rate_radps, action.reference
        max_speed, max_force = r.max_speed_mps, r.max_drive_force_n
        max_lateral, max_torque = r.max_lateral_force_n, r.max_drive_torque_nm
        cos, sin, hypot = math.cos, math.sin, math.hypot
        time_s = self.time_s
        goal = success_fraction * action.expected_m
        spin = action.spin_rad
        spin_goal, turned, yaw_before = success_fraction * abs(spin), 0.0, yaw0
        start_objects = self.object_states()
        n_steps = int(round(action.duration_s / dt))
        m, inertia = self._robot_mass, self._robot_yaw_inertia
        id_to_index = {body: i for i, body in enumerate(self.object_ids)}
        touched: set[int] = set()
        walls, touched_wall = set(self.wall_ids), False
        samples, object_samples = [], []
        progress = 0.0
        step = 0
        pos, quat = get_pose(robot, physicsClientId=cid)
        lin, ang = get_velocity(robot, physicsClientId=cid)
        for step in range(1, n_steps + 1):
            t = step * dt
            xr, yr, yawr = reference(t)
            # Reference in world frame, and its feed-forward velocity.
            ref_x, ref_y = x0 + c0 * xr - s0 * yr, y0 + s0 * xr + c0 * yr
            ref_yaw = yaw0 + yawr
            yaw = _yaw_of(quat)
            ff_x, ff_y = speed_ff * cos(ref_yaw), speed_ff * sin(ref_yaw)
            vx = ff_x + _POSITION_GAIN * (ref_x - pos[0])
            vy = ff_y + _POSITION_GAIN * (ref_y - pos[1])
            speed = hypot(vx, vy)
            if speed > max_speed:
                vx, vy = vx * max_speed / speed, vy * max_speed / speed
            w_cmd = yaw_rate_ff + _YAW_GAIN * _wrap(ref_yaw - yaw)
            w_cmd = max(-_MAX_YAW_RATE, min(_MAX_YAW_RATE, w_cmd))
            fx, fy = m * (vx - lin[0]) / _VELOCITY_TAU, m * (vy - lin[1]) / _VELOCITY_TAU
            cy, sy = cos(yaw), sin(yaw)
            f_long = max(-max_force, min(max_force, cy * fx + sy * fy))
            f_lat = max(-max_lateral, min(max_lateral, -sy * fx + cy * fy))
            force = (cy * f_long - sy * f_lat, sy * f_long + cy * f_lat, 0.0)
            torque = inertia * (w_cmd - ang[2]) / _VELOCITY_TAU
            torque = max(-max_torque, min(max_torque, torque))
            apply_force(robot, -1, force, pos, frame, physicsClientId=cid)
            apply_torque(robot, -1, (0.0, 0.0, torque), frame, physicsClientId=cid)
            step_simulation(physicsClientId=cid)
            time_s += dt
            pos, quat = get_pose(robot, physicsClientId=cid)
            lin, ang = get_velocity(robot, physicsClientId=cid)
            if step % _CONTACT_EVERY == 0 or step == n_steps:
                touching = self._touching()
                touched |= {id_to_index[i] for i in touching if i in id_to_index}
                if walls and not walls.isdisjoint(touching):
                    touched_wall = True
            dx, dy = pos[0] - x0, pos[1] - y0
            # Progress in the start frame, along the expected chord.
            progress = (c0 * dx + s0 * dy) * dir_x + (-s0 * dx + c0 * dy) * dir_y
            remaining = (n_steps - step) * dt
            if spin:
                # A turn in place: progress is the yaw turned towards the spin's sign.
                yaw_now = _yaw_of(quat)
                turned += _wrap(yaw_now - yaw_before)
                yaw_before = yaw_now
                toward = turned if spin > 0 else -turned
                settled = toward >= spin_goal or toward + _MAX_YAW_RATE * remaining < spin_goal
            else:
                settled = progress >= goal or progress + 1.1 * max_speed * remaining < goal
            if record_every and (step % record_every == 0 or step == 1 or settled):
                samples.append((t, pos[0], pos[1], _yaw_of(quat)))
                object_samples.append(self.object_states())
            if settled:
                break
        self.time_s = time_s
        shift = np.linalg.norm(self.object_states()[:, :2] - start_objects[:, :2], axis=1)
        if spin:
            success = (turned if spin > 0 else -turned) >= spin_goal
        else:
            success = progress >= goal
        return ActionOutcome(
            success=bool(success),
            progress_m=float(progress),
            end_pose=self.robot_pose(),
            touched=tuple(sorted(touched)),
            object_shift_m=shift,
            steps=step,
            trajectory=np.array(samples).reshape(-1, 4),
            object_trajectory=np.array(object_samples).reshape(
                len(samples), len(self.object_ids), 7
            ),
            touched_wall=touched_wall,
        )

    def close(self) -> None:
        if self._bullet is not None:
            self._bullet.disconnect()
            self._bullet = None

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
