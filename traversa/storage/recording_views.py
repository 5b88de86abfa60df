"""What a recording shows: one colour per action, the blueprint every recording opens
with, and a small layer that logs one thing each (scene objects, robot, scan, trajectory)
at the stream's current time; ``record_episode`` (notebook 01) composes it into one file,
as ``placement_views.record_placements`` (06) and ``wander_views.WanderRecorder`` (04) do.

Every file opens ready: it carries its blueprint (a large 3D view, the range image on a
fixed 0 to max-range colour scale with no-return pixels as no data, one plot of a value
per action with a zero line, the text log; the layout fixed, not left to the viewer's
heuristics), one colour per action (``ACTION_COLORS``) shared by plots, paths and arrows.
"""

from __future__ import annotations

import math
import types
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from traversa import palette
from traversa.config import RobotParams
from traversa.palette import rgb
from traversa.perception import scanner
from traversa.storage.recordings import (
    APPLICATION_ID,
    CLOUD,
    DEFAULT_MAX_RANGE_M,
    LOG,
    MAX_CLOUD_POINTS,
    OBJECTS,
    PROGRESS,
    RANGE_IMAGE,
    ROBOT,
    ROBOT_BODY,
    SIM_TIME,
    TRAJECTORIES,
    WORLD,
    ZERO,
    open_recording,
    set_time,
)
from traversa.world.robot import Action
from traversa.world.rotations import yaw_quaternion
from traversa.world.scene import ObjectSpec
from traversa.world.sim import ActionOutcome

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
    name: rgb(palette.OKABE_ITO[key])
    for name, key in (
        ("orange", "orange"),
        ("sky_blue", "sky"),
        ("bluish_green", "green"),
        ("yellow", "yellow"),
        ("blue", "blue"),
        ("vermillion", "vermillion"),
        ("reddish_purple", "purple"),
    )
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
#: The no-return pixels (no echo within the scanner's range) drawn over the range image
#: in a colour of their own, not viridis' darkest, which is 0 m, nearest of all.
NO_RETURN = f"{RANGE_IMAGE}/no_return"
NO_RETURN_COLOR = (255, 255, 255)
_NO_RETURN_DRAW_ORDER = 100.0  # above the depth image
#: The range image view's name, its colour key.
RANGE_VIEW_NAME = "range image (m): viridis, dark 0 m to yellow at max range; white: no return"


def action_color(name: str, index: int = 0) -> tuple[int, int, int]:
    """The colour of action ``name`` (an action outside ACTION_COLORS gets the palette's
    ``index``-th colour: pass its place in the action list)."""
    return ACTION_COLORS.get(name, _PALETTE[index % len(_PALETTE)])


# -- the layout ---------------------------------------------------------------------


def make_blueprint(
    *,
    values: str,
    values_name: str,
    timeline: str,
    eye: tuple[Sequence[float], Sequence[float]],
    y_range: tuple[float, float] | None = None,
    legend_corner: rrb.Corner2D | None = None,
) -> rrb.Blueprint:
    """The layout every recording opens with: the 3D world on three fifths of the width
    (its eye at ``eye`` = (position, look target), z up); beside it the range image, the
    plot of the series under ``values`` and the text log; the time panel on ``timeline``.
    ``auto_layout`` and ``auto_views`` are off, so the viewer adds and rearranges nothing.
    ``y_range`` fixes the plot's value axis (room above the curves for the legend, at
    ``legend_corner``)."""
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
                rrb.Spatial2DView(name=RANGE_VIEW_NAME, origin=RANGE_IMAGE),
                rrb.TimeSeriesView(
                    name=values_name,
                    origin=values,
                    plot_legend=rrb.PlotLegend(legend_corner, visible=True),
                    axis_y=rrb.ScalarAxis(range=y_range) if y_range is not None else None,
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


# -- drawing ------------------------------------------------------------------------


def object_entity(index: int, spec: ObjectSpec, root: str = OBJECTS) -> str:
    """Entity path of a scene object: its index keeps names unique, its shape makes them legible."""
    return f"{root}/{index}_{spec.shape}"


def _yaw_quaternion(yaw_rad: float) -> np.ndarray:
    return np.array(yaw_quaternion(yaw_rad))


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
    fixed 0 to ``max_range_m`` scale (the same colour is the same range in every scan);
    over it, the no-returns in NO_RETURN_COLOR (a segmentation layer: 1 where no echo
    came back, 0 transparent), named "no return" in the viewer's hover."""
    image = range_image_for_display(range_image, max_range_m)
    rec.log(
        RANGE_IMAGE,
        rr.DepthImage(
            image,
            meter=1.0,
            colormap=_RANGE_COLORMAP,
            depth_range=(0.0, float(max_range_m)),
        ),
    )
    rec.log(
        NO_RETURN,
        rr.AnnotationContext([(0, "return", (0, 0, 0, 0)), (1, "no return", NO_RETURN_COLOR)]),
        static=True,
    )
    rec.log(
        NO_RETURN,
        rr.SegmentationImage(
            np.isnan(image).astype(np.uint8), opacity=1.0, draw_order=_NO_RETURN_DRAW_ORDER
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
    z_m: float = _TRAJECTORY_Z_M,
    label: bool = True,
) -> None:
    """The floor path of one run of action ``name``, rows (x, y, ...), in the action's
    colour, drawn thick if it succeeded, thin if stopped, at height ``z_m`` (just above
    the floor by default), labelled with its outcome unless ``label`` is False."""
    poses = np.asarray(poses, dtype=np.float32)
    strip = np.column_stack([poses[:, 0], poses[:, 1], np.full(len(poses), z_m, np.float32)])
    rec.log(
        f"{root}/{name}",
        rr.LineStrips3D(
            [strip],
            colors=[color if color is not None else action_color(name)],
            radii=_SUCCESS_RADIUS_M if success else _FAILURE_RADIUS_M,
            labels=[f"{name}: {'success' if success else 'stopped'}"] if label else None,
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


#: Notebook 01's progress axis reaches this many times the longest chord: the curves
#: fill its lower part, the legend (top left) its upper part, hiding none of them.
_PROGRESS_HEADROOM = 2.2


def episode_blueprint(chord_m: float = 0.6) -> rrb.Blueprint:
    """Notebook 01's layout: the scene, the range image, each action's progress (its axis
    to ``_PROGRESS_HEADROOM`` times the longest chord ``chord_m``, the legend above the
    curves), the log."""
    return make_blueprint(
        values=PROGRESS,
        values_name="progress along each action's chord (m)",
        timeline=SIM_TIME,
        eye=_SCENE_EYE,
        y_range=(-0.05 * chord_m, _PROGRESS_HEADROOM * chord_m),
        legend_corner=rrb.Corner2D.LeftTop,
    )


def log_path_end(
    rec: rr.RecordingStream,
    name: str,
    end_xy,
    success: bool,
    *,
    root: str = TRAJECTORIES,
    color: Sequence[int] | None = None,
) -> None:
    """The label of action ``name``'s path at its end (its strip's own label would sit at
    its first point, where every path of an episode starts)."""
    rec.log(
        f"{root}/{name}/end",
        rr.Points3D(
            [[float(end_xy[0]), float(end_xy[1]), _TRAJECTORY_Z_M]],
            colors=[color if color is not None else action_color(name)],
            radii=_SUCCESS_RADIUS_M,
            labels=[f"{name}: {'success' if success else 'stopped'}"],
        ),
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
        blueprint=episode_blueprint(max((a.expected_m for a in actions), default=0.6)),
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
            color = action_color(action.name, k)
            log_trajectory(rec, action.name, path_xy, label, color=color, label=False)
            log_path_end(rec, action.name, end_xy, label, color=color)
            level = rr.TextLogLevel.INFO if label else rr.TextLogLevel.WARN
            rec.log(LOG, rr.TextLog(_outcome_text(action, outcome, label), level=level))
            t0 += max(action.duration_s, float(traj[-1, 0])) + _RESET_GAP_S
        set_time(rec, t0 - _RESET_GAP_S)
        rec.log(f"{PROGRESS}/{ZERO}", rr.Scalars(0.0))
    return path
