"""Rerun recordings (.rrd) of episodes, written without a viewer, for looking at what happened.

A small layer logs one thing each (scene objects, robot, scan, trajectory) at the stream's
current time; ``record_episode`` composes it into one file per episode, written atomically.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import rerun as rr
from rerun.chunk import RrdReader

from traversa.config import RobotParams
from traversa.perception import scanner
from traversa.storage.atomic import replacing
from traversa.world.robot import Action
from traversa.world.scene import ObjectSpec
from traversa.world.sim import ActionOutcome

APPLICATION_ID = "traversa"
#: Timelines: a global sample counter, and simulated time with the actions laid end to end.
STEP = "step"
SIM_TIME = "sim_time"
#: Entity paths; everything 3-D lives under WORLD, which is z-up.
WORLD = "/world"
OBJECTS = "/world/objects"
ROBOT = "/world/robot"
ROBOT_BODY = "/world/robot/body"
CLOUD = "/world/cloud"
TRAJECTORIES = "/world/trajectories"
RANGE_IMAGE = "/range_image"
LOG = "/log"
PROGRESS = "/progress_m"

#: Clouds are strided down to at most this many points (a 360x360 scan is 129,600).
MAX_CLOUD_POINTS = 20_000
#: Simulated time between one action's end and the next one's reset, so that the two
#: states never share a timestamp on SIM_TIME.
_RESET_GAP_S = 0.25
#: Trajectories float slightly above the floor, so the floor grid does not hide them.
_TRAJECTORY_Z_M = 0.01

_OBJECT_COLOR = (160, 130, 90)
_ROBOT_COLOR = (60, 110, 200)
_SUCCESS_COLOR = (40, 170, 60)
_FAILURE_COLOR = (210, 50, 40)


# -- writing --------------------------------------------------------------------------


@contextmanager
def open_recording(
    path: str | Path, recording_id: str | None = None
) -> Iterator[rr.RecordingStream]:
    """A stream saving to ``path``, which appears only if the ``with`` block completes.

    The data goes to a temporary file next to ``path``, renamed once the stream is closed
    (the footer is written on disconnect), so a crash never leaves a half-written file.
    """
    with replacing(path) as tmp:
        rec = rr.RecordingStream(
            application_id=APPLICATION_ID, recording_id=recording_id or Path(path).stem
        )
        done = False
        try:
            if not rec.is_enabled():
                raise RuntimeError(
                    "rerun logging is disabled (is RERUN=off set?); nothing to record"
                )
            # Wall-clock log times carry no information here, and make files differ run to run.
            rec.set_log_time_enabled(False)
            rec.save(tmp)
            rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
            yield rec
            rec.flush()
            rec.disconnect()
            done = True
        finally:
            if not done:
                rec.disconnect()


def set_time(rec: rr.RecordingStream, step: int, sim_time_s: float) -> None:
    """Put the stream at one sample of both timelines."""
    rec.set_time(STEP, sequence=step)
    rec.set_time(SIM_TIME, duration=sim_time_s)


def object_entity(index: int, spec: ObjectSpec) -> str:
    """Entity path of a scene object: its index keeps names unique, its shape makes them legible."""
    return f"{OBJECTS}/{index}_{spec.shape}"


def _yaw_quaternion(yaw_rad: float) -> np.ndarray:
    return np.array([0.0, 0.0, math.sin(yaw_rad / 2.0), math.cos(yaw_rad / 2.0)])


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of two xyzw quaternions: rotation ``b`` first, then ``a``."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def rest_states(objects: Sequence[ObjectSpec]) -> np.ndarray:
    """(objects, 7): each object's pose as placed, xyz + xyzw, as the simulator builds it.

    Like Bullet, a cylinder's axis is its local z; a lying one is pitched onto its side.
    """
    rows = []
    for o in objects:
        quat = _yaw_quaternion(math.radians(o.yaw_deg))
        z = o.height() / 2.0
        if o.shape in ("cylinder_lying", "bin_lying"):
            quat = _quat_mul(
                quat, np.array([0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4)])
            )
        rows.append([o.x, o.y, z, *quat])
    return np.array(rows, dtype=np.float64).reshape(len(objects), 7)


def _object_shape(spec: ObjectSpec) -> rr.AsComponents:
    half = spec.size / 2.0
    if spec.shape == "box":
        halves = [e / 2.0 for e in spec.box_extents]
        return rr.Boxes3D(half_sizes=[halves], colors=[_OBJECT_COLOR], fill_mode="solid")
    if spec.shape in ("bin_upright", "bin_lying"):  # hollow in the physics; a wireframe here
        return rr.Cylinders3D(lengths=[spec.cylinder_length], radii=[half], colors=[_OBJECT_COLOR])
    if spec.shape == "sphere":
        return rr.Ellipsoids3D(half_sizes=[[half] * 3], colors=[_OBJECT_COLOR], fill_mode="solid")
    if spec.shape in ("cylinder_upright", "cylinder_lying"):
        return rr.Cylinders3D(
            lengths=[spec.cylinder_length], radii=[half], colors=[_OBJECT_COLOR], fill_mode="solid"
        )
    raise ValueError(f"object shape {spec.shape!r} has no rerun geometry")


def log_object_shapes(rec: rr.RecordingStream, objects: Sequence[ObjectSpec]) -> None:
    """Each object's geometry, static and in its own frame; poses come from log_object_poses."""
    for i, spec in enumerate(objects):
        rec.log(object_entity(i, spec), _object_shape(spec), static=True)


def log_object_poses(
    rec: rr.RecordingStream, objects: Sequence[ObjectSpec], states: np.ndarray
) -> None:
    """Every object's pose at the current time; ``states`` is (objects, 7), xyz + xyzw."""
    states = np.asarray(states, dtype=np.float64)
    if states.shape != (len(objects), 7):
        raise ValueError(f"object states: expected shape ({len(objects)}, 7), got {states.shape}")
    for i, (spec, state) in enumerate(zip(objects, states, strict=True)):
        rec.log(
            object_entity(i, spec),
            rr.Transform3D(translation=state[:3], quaternion=rr.Quaternion(xyzw=state[3:])),
        )


def log_robot_shape(rec: rr.RecordingStream, robot: RobotParams) -> None:
    """The robot as a chassis box and a scanner head box, static in the robot's floor frame."""
    chassis_top = robot.ground_clearance_m + robot.body_height_m
    head_h = robot.height_m - chassis_top
    # The head's footprint is for display only; the simulator's collision head may differ.
    head_half = [0.2 * robot.length_m, 0.3 * robot.width_m, head_h / 2.0]
    rec.log(
        ROBOT_BODY,
        rr.Boxes3D(
            half_sizes=[
                [robot.length_m / 2, robot.width_m / 2, robot.body_height_m / 2],
                head_half,
            ],
            centers=[
                [0.0, 0.0, robot.ground_clearance_m + robot.body_height_m / 2],
                [robot.scanner_forward_m, 0.0, chassis_top + head_h / 2],
            ],
            colors=[_ROBOT_COLOR],
            fill_mode="solid",
        ),
        static=True,
    )


def log_robot_pose(rec: rr.RecordingStream, pose: Sequence[float]) -> None:
    """The robot's (x, y, yaw) on the floor at the current time."""
    x, y, yaw = (float(v) for v in pose)
    rec.log(
        ROBOT,
        rr.Transform3D(
            translation=[x, y, 0.0], quaternion=rr.Quaternion(xyzw=_yaw_quaternion(yaw))
        ),
    )


def _check_range_image(range_image) -> np.ndarray:
    image = np.asarray(range_image)
    if image.ndim != 2 or image.size == 0:
        raise ValueError(
            f"range image: expected a non-empty 2-D array (rows, cols) of ranges in metres, "
            f"got shape {image.shape}"
        )
    return image.astype(np.float32, copy=False)


def _check_points(points) -> np.ndarray:
    points = np.asarray(points)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"point cloud: expected shape (N, 3) in world frame, got {points.shape}")
    return points.astype(np.float32, copy=False)


def downsample(points: np.ndarray, max_points: int = MAX_CLOUD_POINTS) -> np.ndarray:
    """Every k-th finite point, with the smallest k that keeps at most ``max_points``."""
    points = points[np.isfinite(points).all(axis=1)]
    stride = max(1, math.ceil(len(points) / max_points))
    return points[::stride]


def log_scan(
    rec: rr.RecordingStream,
    range_image: np.ndarray,
    points_world: np.ndarray,
    max_points: int = MAX_CLOUD_POINTS,
) -> None:
    """One scan at the current time: the range image (metres) and its cloud (world frame)."""
    image = _check_range_image(range_image)
    cloud = downsample(_check_points(points_world), max_points)
    rec.log(RANGE_IMAGE, rr.DepthImage(image, meter=1.0))
    rec.log(CLOUD, rr.Points3D(cloud, radii=0.01))


def log_trajectory(rec: rr.RecordingStream, name: str, poses: np.ndarray, success: bool) -> None:
    """The floor path of one run, rows (x, y, ...), coloured by its outcome."""
    poses = np.asarray(poses, dtype=np.float32)
    strip = np.column_stack([poses[:, 0], poses[:, 1], np.full(len(poses), _TRAJECTORY_Z_M)])
    rec.log(
        f"{TRAJECTORIES}/{name}",
        rr.LineStrips3D(
            [strip], colors=[_SUCCESS_COLOR if success else _FAILURE_COLOR], radii=0.01
        ),
    )


def _progress(action: Action, start: Sequence[float], xy: np.ndarray) -> np.ndarray:
    """Displacement along the action's expected chord, in its start frame (as the simulator)."""
    x0, y0, yaw0 = start
    c, s = math.cos(yaw0), math.sin(yaw0)
    dx, dy = xy[:, 0] - x0, xy[:, 1] - y0
    d = action.expected_direction
    return (c * dx + s * dy) * d[0] + (-s * dx + c * dy) * d[1]


def _outcome_text(action: Action, outcome: ActionOutcome, success: bool) -> str:
    verdict = "success" if success else "failure"
    text = (
        f"{action.name}: {verdict}, progress {outcome.progress_m:.3f} m "
        f"of {action.expected_m:.3f} m expected, {outcome.steps} steps"
    )
    if outcome.touched:
        text += f", touched objects {list(outcome.touched)}"
    if len(outcome.object_shift_m):
        text += f", largest object shift {float(np.max(outcome.object_shift_m)):.3f} m"
    return text


def record_episode(
    path: str | Path,
    objects: Sequence[ObjectSpec],
    range_image: np.ndarray,
    points_world: np.ndarray,
    actions: Sequence[Action],
    outcomes: Sequence[ActionOutcome],
    robot_params: RobotParams,
    success: Sequence[bool] | None = None,
    *,
    start_pose: Sequence[float] = (0.0, 0.0, 0.0),
    initial_states: np.ndarray | None = None,
    recording_id: str | None = None,
    max_points: int = MAX_CLOUD_POINTS,
) -> Path:
    """Write one episode: the scene and its scan at step 0, then each action in turn.

    Every action starts from the same state, so each action's segment of the timelines
    begins with the robot and objects reset to ``start_pose`` and ``initial_states``
    (default: as placed), follows the outcome's recorded samples, and ends with a text
    line on the outcome. Outcomes need ``run_action(..., record_every=N)`` with N > 0.
    ``success`` overrides the outcomes' own verdicts (e.g. labels under another rule).
    """
    image = _check_range_image(range_image)
    points = _check_points(points_world)
    if len(actions) != len(outcomes):
        raise ValueError(f"got {len(actions)} actions but {len(outcomes)} outcomes")
    if success is not None and len(success) != len(actions):
        raise ValueError(f"got {len(success)} success labels for {len(actions)} actions")
    start = tuple(float(v) for v in start_pose)
    if len(start) != 3:
        raise ValueError(f"start pose: expected (x, y, yaw), got {start_pose!r}")
    states0 = rest_states(objects) if initial_states is None else np.asarray(initial_states)
    if states0.shape != (len(objects), 7):
        raise ValueError(f"initial states: expected ({len(objects)}, 7), got {states0.shape}")
    for action, outcome in zip(actions, outcomes, strict=True):
        n = len(outcome.trajectory)
        if n == 0 or outcome.trajectory.shape[1] != 4:
            raise ValueError(
                f"outcome of {action.name!r} has no (t, x, y, yaw) trajectory: "
                "run the action with record_every > 0"
            )
        if outcome.object_trajectory.shape != (n, len(objects), 7):
            raise ValueError(
                f"outcome of {action.name!r}: object trajectory has shape "
                f"{outcome.object_trajectory.shape}, expected ({n}, {len(objects)}, 7)"
            )

    path = Path(path)
    with open_recording(path, recording_id) as rec:
        log_object_shapes(rec, objects)
        log_robot_shape(rec, robot_params)
        set_time(rec, 0, 0.0)
        log_scan(rec, image, points, max_points)
        log_object_poses(rec, objects, states0)
        log_robot_pose(rec, start)
        rec.log(
            LOG,
            rr.TextLog(
                f"scene: {len(objects)} objects, scan {image.shape[0]}x{image.shape[1]}",
                level=rr.TextLogLevel.INFO,
            ),
        )

        step, t0 = 0, _RESET_GAP_S
        for k, (action, outcome) in enumerate(zip(actions, outcomes, strict=True)):
            label = bool(outcome.success if success is None else success[k])
            step += 1
            set_time(rec, step, t0)
            log_object_poses(rec, objects, states0)
            log_robot_pose(rec, start)
            rec.log(f"{PROGRESS}/{action.name}", rr.Scalars(0.0))
            rec.log(
                LOG,
                rr.TextLog(
                    f"{action.name}: start, heading {action.heading_deg:+.0f} deg, "
                    f"expected {action.expected_m:.3f} m",
                    level=rr.TextLogLevel.INFO,
                ),
            )
            traj = outcome.trajectory
            progress = _progress(action, start, traj[:, 1:3])
            for row, states, p in zip(traj, outcome.object_trajectory, progress, strict=True):
                step += 1
                set_time(rec, step, t0 + float(row[0]))
                log_object_poses(rec, objects, states)
                log_robot_pose(rec, row[1:4])
                rec.log(f"{PROGRESS}/{action.name}", rr.Scalars(float(p)))
            # Samples fall every N steps; the run may stop in between, so close the path
            # with the true end pose.
            end_xy = [outcome.end_pose[0], outcome.end_pose[1]]
            path_xy = np.vstack([[start[0], start[1]], traj[:, 1:3], end_xy])
            log_trajectory(rec, action.name, path_xy, label)
            level = rr.TextLogLevel.INFO if label else rr.TextLogLevel.WARN
            rec.log(LOG, rr.TextLog(_outcome_text(action, outcome, label), level=level))
            t0 += max(action.duration_s, float(traj[-1, 0])) + _RESET_GAP_S
    return path


def record_placements(
    path: str | Path,
    results: Sequence,
    clouds: Sequence[np.ndarray],
    actions: Sequence[Action],
    robot_params: RobotParams,
    *,
    ray_m: float = 0.6,
    max_points: int = MAX_CLOUD_POINTS,
) -> Path:
    """Sim-to-real placements (``sim_to_real.PlacementResult``), one per step: the objects
    as scanned, the scan, an arrow per action the models afford (green if the physics
    agrees, red if not; eliminated actions as short grey arrows, red if the physics
    afforded them), each action's run coloured by its outcome, and a text line of all."""
    if len(results) != len(clouds):
        raise ValueError(f"got {len(results)} placements but {len(clouds)} clouds")
    with open_recording(path) as rec:
        log_robot_shape(rec, robot_params)
        for k, (result, cloud) in enumerate(zip(results, clouds, strict=True)):
            set_time(rec, k, float(k))
            rec.log(OBJECTS, rr.Clear(recursive=True))
            rec.log(TRAJECTORIES, rr.Clear(recursive=True))
            for i, spec in enumerate(result.scan_objects):
                rec.log(object_entity(i, spec), _object_shape(spec))
            log_object_poses(rec, result.scan_objects, rest_states(result.scan_objects))
            log_robot_pose(rec, (0.0, 0.0, 0.0))
            log_scan(rec, result.image, cloud, max_points)
            vectors, colours, lines = [], [], []
            for a, predicted, truth, value in zip(
                actions, result.predicted, result.truth, result.decisions, strict=True
            ):
                h = math.radians(a.heading_deg)
                length = ray_m if predicted else 0.3 * ray_m
                vectors.append([length * math.cos(h), length * math.sin(h), 0.0])
                if predicted == truth:
                    colours.append(_SUCCESS_COLOR if predicted else (150, 150, 150))
                else:
                    colours.append(_FAILURE_COLOR)
                lines.append(
                    f"{a.name}: model {'affords' if predicted else 'eliminates'} "
                    f"({value:+.2f}), physics {'success' if truth else 'failure'}"
                )
            rec.log(
                f"{WORLD}/predictions",
                rr.Arrows3D(
                    origins=[[0.0, 0.0, _TRAJECTORY_Z_M]] * len(vectors),
                    vectors=vectors,
                    colors=colours,
                    labels=[a.name for a in actions],
                ),
            )
            for a, outcome in zip(actions, result.outcomes, strict=True):
                if len(outcome.trajectory):
                    poses = np.vstack([[0.0, 0.0], outcome.trajectory[:, 1:3]])
                    log_trajectory(rec, a.name, poses, outcome.success)
            p = result.placement
            rec.log(
                LOG,
                rr.TextLog(
                    f"{result.world} world, {p.kind} at {p.distance_m:.2f} m, "
                    f"{p.bearing_deg:+.0f} deg, tilt {result.tilt_deg[0]:+.2f}/"
                    f"{result.tilt_deg[1]:+.2f} deg: " + "; ".join(lines),
                    level=rr.TextLogLevel.INFO,
                ),
            )
    return Path(path)


# -- reading back -----------------------------------------------------------------------


def _chunks(path: str | Path):
    return RrdReader(path).stream()


def read_entity_paths(path: str | Path) -> dict[str, int]:
    """Rows per entity path in a recording (reads every chunk, so it also checks the file)."""
    rows: dict[str, int] = {}
    for chunk in _chunks(path):
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    return rows


def read_column(path: str | Path, entity: str, component: str) -> list:
    """One component's values on one entity, in STEP order (static rows first).

    ``component`` is the column name rerun stores, e.g. "Transform3D:translation". Each
    row's value is the list of that row's instances.
    """
    rows = []
    for chunk in _chunks(path):
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        if component not in batch.schema.names:
            continue
        values = batch.column(component).to_pylist()
        steps = batch.column(STEP).to_pylist() if STEP in batch.schema.names else [-1] * len(values)
        rows.extend(zip(steps, values, strict=True))
    rows.sort(key=lambda r: r[0])
    return [value for _, value in rows]


# -- wandering ------------------------------------------------------------------------

WALLS = "/world/walls"
DECISION = "/decision"
#: A wander's scans are logged small: every k-th pixel of the range image, few points.
WANDER_IMAGE_STRIDE = 4
WANDER_CLOUD_POINTS = 3000
_WALL_COLOR = (120, 120, 120)


def log_walls(rec: rr.RecordingStream, walls) -> None:
    """The room's static walls (``scene.WallSpec``), once."""
    if not walls:
        return
    rec.log(
        WALLS,
        rr.Boxes3D(
            half_sizes=[[w.half_x_m, w.half_y_m, w.height_m / 2] for w in walls],
            centers=[[w.x, w.y, w.height_m / 2] for w in walls],
            colors=[_WALL_COLOR],
            fill_mode="solid",
        ),
        static=True,
    )


class WanderRecorder:
    """An observer for ``control.wander`` writing to an open stream: before each action
    a full scan (downsampled: every WANDER_IMAGE_STRIDE-th pixel, WANDER_CLOUD_POINTS
    points), the decision (requests, decision values, executed action); then the robot's
    and the objects' recorded samples, and the outcome. The extra scan casts rays only;
    it changes neither the world nor any random stream, so the run is the same."""

    def __init__(self, rec: rr.RecordingStream, objects, walls, robot_params, scanner_params):
        self.rec, self.objects = rec, list(objects)
        self.scanner_params = scanner_params
        self._sample = 0
        self._logged = np.full((len(self.objects), 7), np.inf)
        log_object_shapes(rec, self.objects)
        log_walls(rec, walls)
        log_robot_shape(rec, robot_params)

    def _points_world(self, world, image) -> np.ndarray:
        origin, rotation = world.scanner_pose()
        points = scanner.scan_points(image, self.scanner_params)
        return points @ rotation.T + origin

    def _log_moved(self, states: np.ndarray) -> None:
        """Poses of the objects that moved since last logged: most never move, and 40
        objects' poses at every sample would make the file several times larger."""
        moved = np.flatnonzero(np.abs(states - self._logged).max(axis=1) > 1e-4)
        for i in moved:
            self.rec.log(
                object_entity(int(i), self.objects[i]),
                rr.Transform3D(
                    translation=states[i, :3], quaternion=rr.Quaternion(xyzw=states[i, 3:])
                ),
            )
        self._logged[moved] = states[moved]

    def before_action(self, world, step: int, decision) -> None:
        rec = self.rec
        set_time(rec, self._sample, world.time_s)
        image = scanner.scan(world, self.scanner_params)
        s = WANDER_IMAGE_STRIDE
        cloud = downsample(self._points_world(world, image).astype(np.float32), WANDER_CLOUD_POINTS)
        rec.log(RANGE_IMAGE, rr.DepthImage(image[::s, ::s], meter=1.0))
        rec.log(CLOUD, rr.Points3D(cloud, radii=0.01))
        log_robot_pose(rec, world.robot_pose())
        self._log_moved(world.object_states())
        asked = ", ".join(
            f"{n} {v:+.2f}" for n, v in zip(decision.requested, decision.values, strict=True)
        )
        verdict = "random turn" if decision.random_turn else "afforded"
        rec.log(
            DECISION,
            rr.TextLog(
                f"step {step}: asked [{asked}] -> {decision.executed} ({verdict}), "
                f"{decision.rays} rays, {decision.time_s * 1e3:.1f} ms",
                level=rr.TextLogLevel.WARN if decision.random_turn else rr.TextLogLevel.INFO,
            ),
        )
        for name, value in zip(decision.requested, decision.values, strict=True):
            rec.log(f"{DECISION}/value/{name}", rr.Scalars(float(value)))

    def after_action(self, world, step: int, decision, outcome) -> None:
        rec, t0 = self.rec, world.time_s - outcome.steps * world.params.time_step_s
        for row, states in zip(outcome.trajectory, outcome.object_trajectory, strict=True):
            self._sample += 1
            set_time(rec, self._sample, t0 + float(row[0]))
            log_robot_pose(rec, row[1:4])
            self._log_moved(states)
        self._sample += 1
        set_time(rec, self._sample, world.time_s)
        log_robot_pose(rec, world.robot_pose())
        verdict = "success" if outcome.success else "stopped"
        text = f"step {step}: {decision.executed} {verdict}, progress {outcome.progress_m:.3f} m"
        if outcome.touched:
            text += f", touched {list(outcome.touched)}"
        level = rr.TextLogLevel.INFO if outcome.success else rr.TextLogLevel.WARN
        rec.log(LOG, rr.TextLog(text, level=level))
