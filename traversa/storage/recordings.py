"""Rerun recordings (.rrd) of episodes, written without a viewer, for looking at what happened.

A small layer logs one thing each (scene objects, robot, scan, trajectory) at the stream's
current time; ``record_episode`` (notebook 01), ``WanderRecorder`` (04) and
``record_placements`` (06) compose it into one file each. Every file opens ready: it
carries its blueprint (a large 3D view, the range image on a fixed 0 to max-range colour
scale with no-return pixels as no data, one plot of a value per action with a zero line,
the text log; the layout fixed, not left to the viewer's heuristics), one colour per
action (``ACTION_COLORS``) shared by plots, paths and arrows, and is compacted (few, large
chunks) after it is written. Files are written atomically; they are not byte-for-byte
reproducible (rerun stamps chunk and row ids, and the recording's start time).
"""

from __future__ import annotations

import math
import tempfile
import types
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import OptimizationProfile, RrdReader

from traversa.config import RobotParams
from traversa.perception import scanner
from traversa.storage.atomic import replacing
from traversa.world.robot import Action
from traversa.world.scene import ObjectSpec
from traversa.world.sim import ActionOutcome

APPLICATION_ID = "traversa"
#: Timelines, each named for what it counts: simulated time (an episode's actions laid end
#: to end, or a wander's clock), the controller's decisions (its ``step``, as in the
#: wandering log), the sim-to-real placements.
SIM_TIME = "sim_time"
DECISION = "decision"
PLACEMENT = "placement"
#: Entity paths; everything 3-D lives under WORLD, which is z-up.
WORLD = "/world"
OBJECTS = "/world/objects"
ROBOT = "/world/robot"
ROBOT_BODY = "/world/robot/body"
CLOUD = "/world/cloud"
TRAJECTORIES = "/world/trajectories"
PREDICTIONS = "/world/predictions"
RANGE_IMAGE = "/range_image"
LOG = "/log"
PROGRESS = "/progress_m"
VALUES = "/values"
#: The series under a plot's origin drawn as the zero line.
ZERO = "zero"

#: Clouds are strided down to at most this many points (a 360x360 scan is 129,600).
MAX_CLOUD_POINTS = 20_000
#: The range image's colour scale ends here unless a caller passes its scanner's range:
#: the paper's (and params.yaml's) 4 m. Pixels at the scanner's range are no-returns.
DEFAULT_MAX_RANGE_M = 4.0
#: Simulated time between one action's end and the next one's reset, so that the two
#: states never share a timestamp on SIM_TIME.
_RESET_GAP_S = 0.25
#: Trajectories float slightly above the floor, so the floor grid does not hide them.
_TRAJECTORY_Z_M = 0.01
#: Arrows start this far outside the robot's footprint, so the body never hides them.
_ARROW_CLEARANCE_M = 0.05
_ARROW_Z_M = 0.03

#: Okabe & Ito's colour-blind-safe palette, without its black (invisible on the viewer's
#: dark background).
OKABE_ITO = {
    "orange": (230, 159, 0),
    "sky_blue": (86, 180, 233),
    "bluish_green": (0, 158, 115),
    "yellow": (240, 228, 66),
    "blue": (0, 114, 178),
    "vermillion": (213, 94, 0),
    "reddish_purple": (204, 121, 167),
}
#: One colour per action, for its value plot, its paths and its arrows: warm to the
#: left, cool to the right.
ACTION_COLORS = {
    "left_60": OKABE_ITO["vermillion"],
    "left_40": OKABE_ITO["orange"],
    "left_20": OKABE_ITO["yellow"],
    "forward": OKABE_ITO["bluish_green"],
    "right_20": OKABE_ITO["sky_blue"],
    "right_40": OKABE_ITO["blue"],
    "right_60": OKABE_ITO["reddish_purple"],
}
_PALETTE = list(OKABE_ITO.values())
_OBJECT_COLOR = (160, 130, 90)
_ROBOT_COLOR = (215, 215, 215)
_CLOUD_COLOR = (150, 150, 150)
_CLOUD_RADIUS = rr.Radius.ui_points(1.5)
_ZERO_COLOR = (128, 128, 128)
#: Paths of runs the physics let through are drawn thicker than those it stopped.
_SUCCESS_RADIUS_M = 0.012
_FAILURE_RADIUS_M = 0.005
#: The range image's colour map (perceptually uniform and colour-blind-safe).
_RANGE_COLORMAP = "viridis"


def action_color(name: str, index: int = 0) -> tuple[int, int, int]:
    """The colour of action ``name`` (an action outside ACTION_COLORS gets the palette's
    ``index``-th colour: pass its place in the action list)."""
    return ACTION_COLORS.get(name, _PALETTE[index % len(_PALETTE)])


# -- writing --------------------------------------------------------------------------


def make_blueprint(
    *,
    values: str,
    values_name: str,
    timeline: str,
    eye: tuple[Sequence[float], Sequence[float]],
) -> rrb.Blueprint:
    """The layout every recording opens with: the 3D world on three fifths of the width
    (its eye at ``eye`` = (position, look target), z up); beside it the range image, the
    plot of the series under ``values`` and the text log; the time panel on ``timeline``.
    ``auto_layout`` and ``auto_views`` are off, so the viewer adds and rearranges nothing."""
    position, target = eye
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                name="world (z up, m)",
                origin=WORLD,
                eye_controls=rrb.EyeControls3D(
                    position=position, look_target=target, eye_up=(0.0, 0.0, 1.0)
                ),
            ),
            rrb.Vertical(
                rrb.Spatial2DView(name="range image (m)", origin=RANGE_IMAGE),
                rrb.TimeSeriesView(
                    name=values_name, origin=values, plot_legend=rrb.PlotLegend(visible=True)
                ),
                rrb.TextLogView(name="log", origin=LOG),
                row_shares=[2.0, 2.0, 1.5],
            ),
            column_shares=[3.0, 2.0],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="expanded", timeline=timeline),
        auto_layout=False,
        auto_views=False,
    )


#: Chunk thresholds of the compaction after writing: rerun's object-store profile, the one
#: ``rerun rrd stats`` checks files against.
COMPACTION = OptimizationProfile.OBJECT_STORE


def _write_compacted(
    raw: Path, target: Path, application_id: str, recording_id: str, blueprint
) -> None:
    """``raw``'s recording, compacted (COMPACTION), with ``blueprint``, written to ``target``.

    The SDK's own optimiser (``LazyChunkStream.collect(optimize=...)``, what ``rerun rrd
    optimize`` runs) merges the stream's many small chunks; a fresh stream then saves them
    as they are, after the blueprint (sent active and default, so the viewer shows it
    even where it remembers another layout for the application)."""
    store = RrdReader(raw).stream().drop(content="/__properties/**").collect(optimize=COMPACTION)
    out = rr.RecordingStream(application_id=application_id, recording_id=recording_id)
    try:
        out.set_log_time_enabled(False)
        out.save(target)
        if blueprint is not None:
            out.send_blueprint(blueprint, make_active=True, make_default=True)
        out.send_chunks(store)
        out.flush()
    finally:
        out.disconnect()


@contextmanager
def open_recording(
    path: str | Path,
    recording_id: str | None = None,
    *,
    blueprint: rrb.Blueprint | None = None,
    application_id: str = APPLICATION_ID,
) -> Iterator[rr.RecordingStream]:
    """A stream saving to ``path``, which appears only if the ``with`` block completes.

    The data goes to a scratch file first; once the block completes it is compacted and
    written with ``blueprint`` to a temporary file next to ``path``, renamed onto it, so
    a crash never leaves a half-written file.
    """
    recording_id = recording_id or Path(path).stem
    with (
        tempfile.TemporaryDirectory(prefix="traversa-rrd-") as scratch,
        replacing(path) as tmp,
    ):
        raw = Path(scratch) / "raw.rrd"
        rec = rr.RecordingStream(application_id=application_id, recording_id=recording_id)
        done = False
        try:
            if not rec.is_enabled():
                raise RuntimeError(
                    "rerun logging is disabled (is RERUN=off set?); nothing to record"
                )
            # Wall-clock log times carry no information here.
            rec.set_log_time_enabled(False)
            rec.save(raw)
            rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
            yield rec
            rec.flush()
            rec.disconnect()
            done = True
        finally:
            if not done:
                rec.disconnect()
        _write_compacted(raw, tmp, application_id, recording_id, blueprint)


def set_time(rec: rr.RecordingStream, sim_time_s: float, **sequences: int) -> None:
    """Put the stream at one instant of SIM_TIME and of the sequence timelines named in
    ``sequences`` (e.g. ``decision=3``); the row is on no other timeline."""
    rec.reset_time()
    rec.set_time(SIM_TIME, duration=sim_time_s)
    for name, value in sequences.items():
        rec.set_time(name, sequence=int(value))


def object_entity(index: int, spec: ObjectSpec, root: str = OBJECTS) -> str:
    """Entity path of a scene object: its index keeps names unique, its shape makes them legible."""
    return f"{root}/{index}_{spec.shape}"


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


def log_object_shapes(
    rec: rr.RecordingStream,
    objects: Sequence[ObjectSpec],
    root: str = OBJECTS,
    *,
    static: bool = True,
) -> None:
    """Each object's geometry in its own frame (static by default); poses come from
    log_object_poses."""
    for i, spec in enumerate(objects):
        rec.log(object_entity(i, spec, root), _object_shape(spec), static=static)


def log_object_poses(
    rec: rr.RecordingStream,
    objects: Sequence[ObjectSpec],
    states: np.ndarray,
    root: str = OBJECTS,
) -> None:
    """Every object's pose at the current time; ``states`` is (objects, 7), xyz + xyzw."""
    states = np.asarray(states, dtype=np.float64)
    if states.shape != (len(objects), 7):
        raise ValueError(f"object states: expected shape ({len(objects)}, 7), got {states.shape}")
    for i, (spec, state) in enumerate(zip(objects, states, strict=True)):
        rec.log(
            object_entity(i, spec, root),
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


def range_image_for_display(image: np.ndarray, max_range_m: float) -> np.ndarray:
    """float32 ranges in metres with the no-returns (``scanner.miss_mask``: pixels at the
    scanner's range) as NaN, which the viewer shows as no data, not as a return at 4 m."""
    image = np.array(image, dtype=np.float32)
    image[scanner.miss_mask(image, types.SimpleNamespace(max_range_m=max_range_m))] = np.nan
    return image


def log_range_image(
    rec: rr.RecordingStream, range_image: np.ndarray, max_range_m: float = DEFAULT_MAX_RANGE_M
) -> None:
    """The range image at the current time, in metres, no-returns as NaN, coloured on a
    fixed 0 to ``max_range_m`` scale (the same colour is the same range in every scan)."""
    rec.log(
        RANGE_IMAGE,
        rr.DepthImage(
            range_image_for_display(range_image, max_range_m),
            meter=1.0,
            colormap=_RANGE_COLORMAP,
            depth_range=(0.0, float(max_range_m)),
        ),
    )


def log_cloud(rec: rr.RecordingStream, points_world: np.ndarray) -> None:
    """A point cloud (world frame) in small grey points, so that it does not bury the
    objects' geometry."""
    rec.log(CLOUD, rr.Points3D(points_world, radii=_CLOUD_RADIUS, colors=[_CLOUD_COLOR]))


def log_scan(
    rec: rr.RecordingStream,
    range_image: np.ndarray,
    points_world: np.ndarray,
    max_points: int = MAX_CLOUD_POINTS,
    max_range_m: float = DEFAULT_MAX_RANGE_M,
) -> None:
    """One scan at the current time: the range image (metres) and its cloud (world frame)."""
    image = _check_range_image(range_image)
    log_range_image(rec, image, max_range_m)
    log_cloud(rec, downsample(_check_points(points_world), max_points))


def log_trajectory(
    rec: rr.RecordingStream,
    name: str,
    poses: np.ndarray,
    success: bool,
    *,
    root: str = TRAJECTORIES,
    color: Sequence[int] | None = None,
) -> None:
    """The floor path of one run of action ``name``, rows (x, y, ...), in the action's
    colour, labelled with its outcome and drawn thick if it succeeded, thin if stopped."""
    poses = np.asarray(poses, dtype=np.float32)
    strip = np.column_stack([poses[:, 0], poses[:, 1], np.full(len(poses), _TRAJECTORY_Z_M)])
    rec.log(
        f"{root}/{name}",
        rr.LineStrips3D(
            [strip],
            colors=[color if color is not None else action_color(name)],
            radii=_SUCCESS_RADIUS_M if success else _FAILURE_RADIUS_M,
            labels=[f"{name}: {'success' if success else 'stopped'}"],
        ),
    )


def log_value_styles(
    rec: rr.RecordingStream,
    origin: str,
    names: Sequence[str],
    *,
    lines: bool = True,
    points: bool = True,
) -> None:
    """Static plot styles of the series ``origin``/name (one colour per action) and of
    the zero line ``origin``/ZERO. Points as well as lines: a value logged between two
    gaps is a lone point, which a line alone does not draw."""
    for i, name in enumerate(names):
        color = [action_color(name, i)]
        if lines:
            rec.log(f"{origin}/{name}", rr.SeriesLines(colors=color, names=[name]), static=True)
        if points:
            rec.log(
                f"{origin}/{name}",
                rr.SeriesPoints(colors=color, names=[name], marker_sizes=[3.0]),
                static=True,
            )
    rec.log(
        f"{origin}/{ZERO}",
        rr.SeriesLines(colors=[_ZERO_COLOR], names=["0"], widths=[1.0]),
        static=True,
    )


def _arrows(
    robot: RobotParams,
    headings_deg: Sequence[float],
    lengths_m: Sequence[float],
) -> tuple[list[list[float]], list[list[float]]]:
    """Origins and vectors of arrows along the headings (robot frame), each starting just
    outside the robot's footprint so that the body hides none of them."""
    start = math.hypot(robot.length_m / 2, robot.width_m / 2) + _ARROW_CLEARANCE_M
    origins, vectors = [], []
    for heading, length in zip(headings_deg, lengths_m, strict=True):
        c, s = math.cos(math.radians(heading)), math.sin(math.radians(heading))
        origins.append([start * c, start * s, _ARROW_Z_M])
        vectors.append([length * c, length * s, 0.0])
    return origins, vectors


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


#: Where the 3D views of an episode and of a placement look from: behind and above the
#: robot at the origin, at the scene ahead.
_SCENE_EYE = ((-1.6, -1.3, 1.7), (1.0, 0.0, 0.0))


def episode_blueprint() -> rrb.Blueprint:
    """Notebook 01's layout: the scene, the range image, each action's progress, the log."""
    return make_blueprint(
        values=PROGRESS,
        values_name="progress along each action's chord (m)",
        timeline=SIM_TIME,
        eye=_SCENE_EYE,
    )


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
    max_range_m: float = DEFAULT_MAX_RANGE_M,
) -> Path:
    """Write one episode: the scene and its scan at time 0, then each action in turn.

    Every action starts from the same state, so each action's segment of SIM_TIME
    begins with the robot and objects reset to ``start_pose`` and ``initial_states``
    (default: as placed), follows the outcome's recorded samples, and ends with its path
    (in the action's colour, thick if it succeeded) and a text line on the outcome.
    Outcomes need ``run_action(..., record_every=N)`` with N > 0. ``success`` overrides
    the outcomes' own verdicts (e.g. labels under another rule). ``max_range_m`` is the
    scanner's range: pixels there are no-returns.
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
    with open_recording(
        path,
        recording_id,
        blueprint=episode_blueprint(),
        application_id=f"{APPLICATION_ID}_episode",
    ) as rec:
        log_object_shapes(rec, objects)
        log_robot_shape(rec, robot_params)
        log_value_styles(rec, PROGRESS, [a.name for a in actions], points=False)
        set_time(rec, 0.0)
        log_scan(rec, image, points, max_points, max_range_m)
        log_object_poses(rec, objects, states0)
        log_robot_pose(rec, start)
        rec.log(f"{PROGRESS}/{ZERO}", rr.Scalars(0.0))
        rec.log(
            LOG,
            rr.TextLog(
                f"scene: {len(objects)} objects, scan {image.shape[0]}x{image.shape[1]}",
                level=rr.TextLogLevel.INFO,
            ),
        )

        t0 = _RESET_GAP_S
        for k, (action, outcome) in enumerate(zip(actions, outcomes, strict=True)):
            label = bool(outcome.success if success is None else success[k])
            set_time(rec, t0)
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
                set_time(rec, t0 + float(row[0]))
                log_object_poses(rec, objects, states)
                log_robot_pose(rec, row[1:4])
                rec.log(f"{PROGRESS}/{action.name}", rr.Scalars(float(p)))
            # Samples fall every N steps; the run may stop in between, so close the path
            # with the true end pose.
            end_xy = [outcome.end_pose[0], outcome.end_pose[1]]
            path_xy = np.vstack([[start[0], start[1]], traj[:, 1:3], end_xy])
            log_trajectory(rec, action.name, path_xy, label, color=action_color(action.name, k))
            level = rr.TextLogLevel.INFO if label else rr.TextLogLevel.WARN
            rec.log(LOG, rr.TextLog(_outcome_text(action, outcome, label), level=level))
            t0 += max(action.duration_s, float(traj[-1, 0])) + _RESET_GAP_S
        set_time(rec, t0 - _RESET_GAP_S)
        rec.log(f"{PROGRESS}/{ZERO}", rr.Scalars(0.0))
    return path


def placements_blueprint() -> rrb.Blueprint:
    """Notebook 06's layout: the placement, its scan, each model's decision value, the log."""
    return make_blueprint(
        values=VALUES,
        values_name="decision value per action (> 0: afforded)",
        timeline=PLACEMENT,
        eye=_SCENE_EYE,
    )


def placement_root(root: str, k: int) -> str:
    """The subtree of placement ``k`` under ``root`` (its objects, its runs): cleared when
    the next placement begins, so no placement's data shares a timestamp with a Clear."""
    return f"{root}/placement_{k}"


def record_placements(
    path: str | Path,
    results: Sequence,
    clouds: Sequence[np.ndarray],
    actions: Sequence[Action],
    robot_params: RobotParams,
    *,
    ray_m: float = 0.6,
    max_points: int = MAX_CLOUD_POINTS,
    max_range_m: float = DEFAULT_MAX_RANGE_M,
) -> Path:
    """Sim-to-real placements (``sim_to_real.PlacementResult``), placement k at k on the
    PLACEMENT timeline: the objects as scanned (under ``placement_root(OBJECTS, k)``, where
    the scene puts them), the scan, an arrow per action in its colour (long where the
    models afford it, short where they eliminate it; labelled with whether the physics
    agrees), each action's run (thick if it succeeded), each decision value in the plot,
    and a text line of all. Placement k's objects and runs are cleared at k + 1."""
    if len(results) != len(clouds):
        raise ValueError(f"got {len(results)} placements but {len(clouds)} clouds")
    names = [a.name for a in actions]
    with open_recording(
        path, blueprint=placements_blueprint(), application_id=f"{APPLICATION_ID}_sim_to_real"
    ) as rec:
        log_robot_shape(rec, robot_params)
        log_value_styles(rec, VALUES, names, lines=False)
        for k, (result, cloud) in enumerate(zip(results, clouds, strict=True)):
            rec.reset_time()
            rec.set_time(PLACEMENT, sequence=k)
            if k > 0:
                rec.log(placement_root(OBJECTS, k - 1), rr.Clear(recursive=True))
                rec.log(placement_root(TRAJECTORIES, k - 1), rr.Clear(recursive=True))
            objects_root = placement_root(OBJECTS, k)
            log_object_shapes(rec, result.scan_objects, objects_root, static=False)
            log_object_poses(
                rec, result.scan_objects, rest_states(result.scan_objects), objects_root
            )
            log_robot_pose(rec, (0.0, 0.0, 0.0))
            log_scan(rec, result.image, cloud, max_points, max_range_m)
            lengths, labels, lines = [], [], []
            for a, predicted, truth, value in zip(
                actions, result.predicted, result.truth, result.decisions, strict=True
            ):
                lengths.append(ray_m if predicted else 0.3 * ray_m)
                labels.append(f"{a.name}: {'right' if predicted == truth else 'WRONG'}")
                lines.append(
                    f"{a.name}: model {'affords' if predicted else 'eliminates'} "
                    f"({value:+.2f}), physics {'success' if truth else 'failure'}"
                )
                rec.log(f"{VALUES}/{a.name}", rr.Scalars(float(value)))
            rec.log(f"{VALUES}/{ZERO}", rr.Scalars(0.0))
            origins, vectors = _arrows(robot_params, [a.heading_deg for a in actions], lengths)
            rec.log(
                PREDICTIONS,
                rr.Arrows3D(
                    origins=origins,
                    vectors=vectors,
                    colors=[action_color(n, i) for i, n in enumerate(names)],
                    labels=labels,
                    radii=0.012,
                ),
            )
            runs_root = placement_root(TRAJECTORIES, k)
            for i, (a, outcome) in enumerate(zip(actions, result.outcomes, strict=True)):
                if len(outcome.trajectory):
                    poses = np.vstack([[0.0, 0.0], outcome.trajectory[:, 1:3]])
                    log_trajectory(
                        rec,
                        a.name,
                        poses,
                        outcome.success,
                        root=runs_root,
                        color=action_color(a.name, i),
                    )
            p = result.placement
            rec.log(
                LOG,
                rr.TextLog(
                    f"placement {k}: {result.world} world, {p.kind} at {p.distance_m:.2f} m, "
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


def read_rows(path: str | Path, entity: str, component: str, timeline: str | None = None) -> list:
    """One component's rows on one entity, in the order they were logged (row ids), as
    (time on ``timeline``, value) pairs, the time None for a static row or one not on
    that timeline; or the values alone if ``timeline`` is None.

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
        ids = batch.column("rerun.controls.RowId").to_pylist()
        if timeline is not None and timeline in batch.schema.names:
            times = batch.column(timeline).to_pylist()
        else:
            times = [None] * len(values)
        rows.extend(zip(ids, times, values, strict=True))
    rows.sort(key=lambda r: r[0])  # row ids grow in logging order
    if timeline is None:
        return [value for _, _, value in rows]
    return [(time, value) for _, time, value in rows]


def read_column(path: str | Path, entity: str, component: str) -> list:
    """One component's values on one entity, in logging order (static rows first)."""
    return read_rows(path, entity, component)


def read_blueprint(path: str | Path) -> dict:
    """The recording's blueprint: its views (``class``: "3D", "2D", "TimeSeries",
    "TextLog", ...; ``name``; ``origin``), the time panel's timeline, and the viewport's
    auto_layout / auto_views flags. Empty if the file holds no blueprint."""
    reader = RrdReader(path)
    stores = reader.blueprints()
    if not stores:
        return {}
    out: dict = {"views": []}
    fields = {
        "ViewBlueprint:class_identifier": "class",
        "ViewBlueprint:display_name": "name",
        "ViewBlueprint:space_origin": "origin",
    }
    for chunk in reader.stream(store=stores[0]):
        row = {k: v[-1] for k, v in chunk.to_record_batch().to_pydict().items() if v}
        if "ViewBlueprint:class_identifier" in row:
            out["views"].append({fields[k]: row[k][0] for k in fields if row.get(k)})
        if row.get("TimePanelBlueprint:timeline"):
            out["timeline"] = row["TimePanelBlueprint:timeline"][0]
        for flag in ("auto_layout", "auto_views"):
            if row.get(f"ViewportBlueprint:{flag}"):
                out[flag] = row[f"ViewportBlueprint:{flag}"][0]
    out["views"].sort(key=lambda v: (v.get("class", ""), v.get("origin", "")))
    return out


# -- wandering ------------------------------------------------------------------------

WALLS = "/world/walls"
TRAIL = "/world/trail"
REQUESTED = "/world/robot/requested"
EXECUTED = "/world/robot/executed"
#: A turn in place's arc (its arrowhead and label are on EXECUTED).
TURN = "/world/robot/turn"
#: The turn in place's colour, for its arc, arrowhead, trail stretch and log lines: white
#: is no action's (the palette's black would be invisible on the dark background).
TURN_IN_PLACE_COLOR = (255, 255, 255)
DECISION_LOG = "/log/decision"
#: A wander's scans are logged small: every k-th pixel of the range image, few points.
WANDER_IMAGE_STRIDE = 4
WANDER_CLOUD_POINTS = 3000
#: Each action's stretch of the trail keeps at most this many points (its end included).
TRAIL_POINTS_PER_ACTION = 8
_WALL_COLOR = (95, 95, 95)
_REQUESTED_M = 0.25
_EXECUTED_M = 0.6
#: A turn in place's arc: its radius beyond the arrows' start, its points per radian and
#: the length of its arrowhead.
_TURN_RADIUS_EXTRA_M = 0.1
_TURN_POINTS_PER_RAD = 12
_TURN_HEAD_M = 0.08


def turn_label(spin_rad: float) -> str:
    """A turn in place named with its angle, signed (+ is left): "turn in place +135°"."""
    return f"turn in place {math.degrees(spin_rad):+.0f}°"


def turn_arc(robot: RobotParams, spin_rad: float) -> tuple[np.ndarray, list[float], list[float]]:
    """A turn in place drawn in the robot's frame: the arc (points, z-up) from straight
    ahead round by ``spin_rad`` (+ is left) just outside the footprint, and the arrowhead
    (origin, vector) at its end along the direction of turning, so the angle and its side
    read off the drawing."""
    radius = math.hypot(robot.length_m / 2, robot.width_m / 2) + _ARROW_CLEARANCE_M
    radius += _TURN_RADIUS_EXTRA_M
    head = min(_TURN_HEAD_M / radius, abs(spin_rad))
    end = spin_rad - math.copysign(head, spin_rad)
    n = max(2, math.ceil(abs(end) * _TURN_POINTS_PER_RAD) + 1)
    angles = np.linspace(0.0, end, n)
    arc = np.column_stack(
        [radius * np.cos(angles), radius * np.sin(angles), np.full(n, _ARROW_Z_M)]
    )
    tip = [radius * math.cos(spin_rad), radius * math.sin(spin_rad), _ARROW_Z_M]
    origin = arc[-1].tolist()
    return arc, origin, [tip[0] - origin[0], tip[1] - origin[1], 0.0]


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


def wander_blueprint(room_size_m: float) -> rrb.Blueprint:
    """Notebook 04's layout: the room seen from above its south side, the range image,
    each requested action's decision value per decision, the log; on the DECISION
    timeline (SIM_TIME plays the motion)."""
    half = room_size_m / 2.0
    return make_blueprint(
        values=VALUES,
        values_name="decision value per requested action (> 0: afforded)",
        timeline=DECISION,
        eye=((0.0, -2.2 * half, 2.4 * half), (0.0, 0.0, 0.0)),
    )


@contextmanager
def open_wander_recording(
    path: str | Path, recording_id: str, room_size_m: float
) -> Iterator[rr.RecordingStream]:
    """``open_recording`` with the wander's blueprint, for a ``WanderRecorder``."""
    with open_recording(
        path,
        recording_id,
        blueprint=wander_blueprint(room_size_m),
        application_id=f"{APPLICATION_ID}_wander",
    ) as rec:
        yield rec


def _decimate(points: np.ndarray, n: int) -> np.ndarray:
    """At most ``n`` rows of ``points``, evenly spread, the first and last kept."""
    if len(points) <= n:
        return points
    return points[np.unique(np.linspace(0, len(points) - 1, n).round().astype(int))]


class WanderRecorder:
    """An observer for ``control.wander`` writing to an open stream.

    Before each action, on the DECISION timeline (the controller's ``step``, as in the
    log) and on SIM_TIME: a full scan (downsampled: every WANDER_IMAGE_STRIDE-th pixel,
    WANDER_CLOUD_POINTS points), the robot and the objects that moved, the requested
    actions as short arrows and the executed one as a long arrow (each in its action's
    colour; a random turn in place as an arc round the robot by its angle, with an
    arrowhead, in TURN_IN_PLACE_COLOR, as its trail stretch and log lines), each action's decision value (a gap where it was not requested, so the plot
    never joins decisions far apart; a zero line) and a text line. Then, on SIM_TIME
    only, the robot's and the objects' recorded samples; at the action's end, on both,
    the trail of the path so far (each action's stretch in its colour) and the outcome.
    The extra scan casts rays only; it changes neither the world nor any random stream,
    so the run is the same."""

    def __init__(
        self,
        rec: rr.RecordingStream,
        objects,
        walls,
        robot_params,
        scanner_params,
        actions: Sequence[Action] = (),
    ):
        self.rec, self.objects = rec, list(objects)
        self.scanner_params = scanner_params
        self.robot_params = robot_params
        self.actions = {a.name: a for a in actions}
        self._colors = {a.name: action_color(a.name, i) for i, a in enumerate(actions)}
        self._logged = np.full((len(self.objects), 7), np.inf)
        self._at_decision = self._logged.copy()
        self._trail: list[np.ndarray] = []
        self._trail_colors: list[tuple[int, int, int]] = []
        self._start = (0.0, 0.0, 0.0)
        self._turn_drawn = False
        log_object_shapes(rec, self.objects)
        log_walls(rec, walls)
        log_robot_shape(rec, robot_params)
        log_value_styles(rec, VALUES, list(self.actions))

    def _color(self, name: str) -> tuple[int, int, int]:
        return self._colors.get(name) or action_color(name)

    def _points_world(self, world, image) -> np.ndarray:
        origin, rotation = world.scanner_pose()
        points = scanner.scan_points(image, self.scanner_params)
        return points @ rotation.T + origin

    def _log_moved(self, states: np.ndarray, *, decision: bool = False) -> None:
        """Poses of the objects that moved since last logged: most never move, and 40
        objects' poses at every sample would make the file several times larger.
        ``decision``: the row is also on the DECISION timeline, whose own last poses
        (those of the previous decision) are the reference."""
        logged = self._at_decision if decision else self._logged
        moved = np.flatnonzero(np.abs(states - logged).max(axis=1) > 1e-4)
        for i in moved:
            self.rec.log(
                object_entity(int(i), self.objects[i]),
                rr.Transform3D(
                    translation=states[i, :3], quaternion=rr.Quaternion(xyzw=states[i, 3:])
                ),
            )
        self._logged[moved] = states[moved]
        if decision:
            self._at_decision[moved] = states[moved]

    def _log_arrows(self, decision) -> None:
        known = [n for n in decision.requested if n in self.actions]
        if known:
            values = dict(zip(decision.requested, decision.values, strict=True))
            origins, vectors = _arrows(
                self.robot_params,
                [self.actions[n].heading_deg for n in known],
                [_REQUESTED_M] * len(known),
            )
            self.rec.log(
                REQUESTED,
                rr.Arrows3D(
                    origins=origins,
                    vectors=vectors,
                    colors=[self._color(n) for n in known],
                    labels=[f"{n} {values[n]:+.2f}" for n in known],
                    radii=0.008,
                ),
            )
        else:
            self.rec.log(REQUESTED, rr.Clear(recursive=False))
        name = decision.executed
        if name in self.actions:
            origins, vectors = _arrows(
                self.robot_params, [self.actions[name].heading_deg], [_EXECUTED_M]
            )
            how = "random turn" if decision.random_turn else "executed"
            self.rec.log(
                EXECUTED,
                rr.Arrows3D(
                    origins=origins,
                    vectors=vectors,
                    colors=[self._color(name)],
                    labels=[f"{how}: {name}"],
                    radii=0.02,
                ),
            )
            self._clear_turn()
        elif _turn(decision) is not None:
            spin = _turn(decision).spin_rad
            arc, origin, vector = turn_arc(self.robot_params, spin)
            self.rec.log(TURN, rr.LineStrips3D([arc], colors=[TURN_IN_PLACE_COLOR], radii=0.012))
            self._turn_drawn = True
            self.rec.log(
                EXECUTED,
                rr.Arrows3D(
                    origins=[origin],
                    vectors=[vector],
                    colors=[TURN_IN_PLACE_COLOR],
                    labels=[f"random turn: {turn_label(spin)}"],
                    radii=0.02,
                ),
            )
        else:
            self.rec.log(EXECUTED, rr.Clear(recursive=False))
            self._clear_turn()

    def _clear_turn(self) -> None:
        """Clear the last turn in place's arc, if one is drawn."""
        if self._turn_drawn:
            self.rec.log(TURN, rr.Clear(recursive=False))
            self._turn_drawn = False

    def _name(self, decision) -> str:
        """What was executed, for the log: a turn in place with its angle."""
        turn = _turn(decision)
        return decision.executed if turn is None else turn_label(turn.spin_rad)

    def _log_color(self, decision) -> tuple[int, int, int] | None:
        """The log line's colour: the turn in place's own, else the viewer's (by level)."""
        return TURN_IN_PLACE_COLOR if _turn(decision) is not None else None

    def before_action(self, world, step: int, decision) -> None:
        rec = self.rec
        set_time(rec, world.time_s, **{DECISION: step})
        image = scanner.scan(world, self.scanner_params)
        s = WANDER_IMAGE_STRIDE
        cloud = downsample(self._points_world(world, image).astype(np.float32), WANDER_CLOUD_POINTS)
        log_range_image(rec, image[::s, ::s], self.scanner_params.max_range_m)
        log_cloud(rec, cloud)
        self._start = world.robot_pose()
        log_robot_pose(rec, self._start)
        self._log_moved(world.object_states(), decision=True)
        self._log_arrows(decision)
        values = dict(zip(decision.requested, decision.values, strict=True))
        for name in self.actions:
            value = values.get(name)
            # An empty row is a gap in the plot: this action was not asked this time. The
            # time series view marks a point of any empty row as cleared and breaks its line
            # there, exactly as at an rr.Clear (which a range query also returns as an empty
            # row: rerun's re_view_time_series collect_scalars; issue #6136, PR #4957).
            rec.log(f"{VALUES}/{name}", rr.Scalars([] if value is None else [float(value)]))
        rec.log(f"{VALUES}/{ZERO}", rr.Scalars(0.0))
        asked = ", ".join(f"{n} {v:+.2f}" for n, v in values.items())
        verdict = "random turn" if decision.random_turn else "afforded"
        rec.log(
            DECISION_LOG,
            rr.TextLog(
                f"decision {step}: asked [{asked}] -> {self._name(decision)} ({verdict}), "
                f"{decision.rays} rays, {decision.time_s * 1e3:.1f} ms",
                level=rr.TextLogLevel.WARN if decision.random_turn else rr.TextLogLevel.INFO,
                color=self._log_color(decision),
            ),
        )

    def after_action(self, world, step: int, decision, outcome) -> None:
        rec, t0 = self.rec, world.time_s - outcome.steps * world.params.time_step_s
        for row, states in zip(outcome.trajectory, outcome.object_trajectory, strict=True):
            set_time(rec, t0 + float(row[0]))
            log_robot_pose(rec, row[1:4])
            self._log_moved(states)
        set_time(rec, world.time_s)
        end = world.robot_pose()
        log_robot_pose(rec, end)
        self._log_moved(world.object_states())
        xy = np.vstack([self._start[:2], outcome.trajectory[:, 1:3].reshape(-1, 2), end[:2]])
        xy = _decimate(xy, TRAIL_POINTS_PER_ACTION)
        self._trail.append(np.column_stack([xy, np.full(len(xy), _TRAJECTORY_Z_M)]))
        turn = _turn(decision) is not None
        self._trail_colors.append(TURN_IN_PLACE_COLOR if turn else self._color(decision.executed))
        set_time(rec, world.time_s, **{DECISION: step})
        rec.log(TRAIL, rr.LineStrips3D(self._trail, colors=self._trail_colors, radii=0.01))
        verdict = "success" if outcome.success else "stopped"
        text = (
            f"decision {step}: {self._name(decision)} {verdict}, "
            f"progress {outcome.progress_m:.3f} m"
        )
        if outcome.touched:
            text += f", touched {list(outcome.touched)}"
        level = rr.TextLogLevel.INFO if outcome.success else rr.TextLogLevel.WARN
        rec.log(LOG, rr.TextLog(text, level=level, color=self._log_color(decision)))


def _turn(decision) -> Action | None:
    """The decision's turn in place, or None (``Decision.turn``; stand-ins may lack it)."""
    turn = getattr(decision, "turn", None)
    return turn if turn is not None and turn.spin_rad != 0.0 else None
