"""The wandering robot's recording (notebook 04): the room's walls, the trail, the
requested and executed moves and turns in place, one scan per decision, written by a
``WanderRecorder`` observer of ``control.wander`` on an ``open_wander_recording`` stream."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from traversa.config import RobotParams
from traversa.perception import scanner
from traversa.storage.recording_views import (
    _ARROW_CLEARANCE_M,
    _ARROW_Z_M,
    _TRAJECTORY_Z_M,
    _arrows,
    action_color,
    downsample,
    log_cloud,
    log_object_shapes,
    log_range_image,
    log_robot_pose,
    log_robot_shape,
    log_value_styles,
    make_blueprint,
    object_entity,
)
from traversa.storage.recordings import (
    APPLICATION_ID,
    DECISION,
    LOG,
    VALUES,
    ZERO,
    open_recording,
    set_time,
)
from traversa.world.robot import Action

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


#: The value plot's line at the controller's decision margin (beside the zero line).
MARGIN = "margin"
_MARGIN_COLOR = (200, 200, 200)


def values_title(margin: float) -> str:
    """The value plot's title: what a value must exceed for the robot to act on it."""
    if margin > 0:
        return f"decision value per requested action (acted on above the margin {margin:g})"
    return "decision value per requested action (acted on above 0)"


def wander_blueprint(room_size_m: float, margin: float = 0.0) -> rrb.Blueprint:
    """Notebook 04's layout: the room seen from above its south side, the range image,
    each requested action's decision value per decision (its title says ``margin``, the
    value above which the robot acts), the log; on the DECISION timeline (SIM_TIME plays
    the motion)."""
    half = room_size_m / 2.0
    return make_blueprint(
        values=VALUES,
        values_name=values_title(margin),
        timeline=DECISION,
        eye=((0.0, -2.2 * half, 2.4 * half), (0.0, 0.0, 0.0)),
    )


@contextmanager
def open_wander_recording(
    path: str | Path, recording_id: str, room_size_m: float, margin: float = 0.0
) -> Iterator[rr.RecordingStream]:
    """``open_recording`` with the wander's blueprint, for a ``WanderRecorder`` of a
    controller acting on decision values above ``margin``."""
    with open_recording(
        path,
        recording_id,
        blueprint=wander_blueprint(room_size_m, margin),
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
    arrowhead, in TURN_IN_PLACE_COLOR, as its trail stretch and log lines), each requested
    action's decision value as a point (nothing where it was not requested, so no dot and
    no line stands for a question not asked), a zero line and one at ``margin``, above
    which the controller acts, and a text line. Then, on SIM_TIME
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
        margin: float = 0.0,
    ):
        self.rec, self.objects = rec, list(objects)
        self.margin = float(margin)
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
        # Points only: a line would join two decisions that asked an action across those
        # between that did not.
        log_value_styles(rec, VALUES, list(self.actions), lines=False)
        if self.margin > 0:
            rec.log(
                f"{VALUES}/{MARGIN}",
                rr.SeriesLines(
                    colors=[_MARGIN_COLOR], names=[f"margin {self.margin:g}"], widths=[1.0]
                ),
                static=True,
            )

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
        for name, value in values.items():
            if name in self.actions:  # an action not asked logs nothing: no point at all
                rec.log(f"{VALUES}/{name}", rr.Scalars(float(value)))
        rec.log(f"{VALUES}/{ZERO}", rr.Scalars(0.0))
        if self.margin > 0:
            rec.log(f"{VALUES}/{MARGIN}", rr.Scalars(self.margin))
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
