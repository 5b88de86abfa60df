"""Why does the learned forward model afford forward when the robot is stuck?

Runs the affordance controller in a few rooms (the package's rooms, models and seeds) and,
at every decision taken right after a stopped action, records the stuck state: the
touched objects (shape, size, pose in the robot frame, true gap to the robot's collision
shape, contact point, tilt, displacement since placement), whether the scanner sees them
and in which of the forward model's grids, a nearby wall, the robot's height, roll, pitch
and residual speed, and the forward decision value. Each stuck state is then rebuilt as a
fresh training-style scene (every object at its current pose in the robot frame, upright
and at rest, robot at rest at the origin, no walls) and labelled by the physics, and the
model is asked there too. Prints tables; asserts nothing.

    .venv/bin/python benchmarks/diagnose_stuck.py [--rooms 2] [--actions 40] [--csv out.csv]
        [--controller affordance|affordance_veto_stopped] [--models scenes_only|experienced]

``--models scenes_only`` (default): notebook 02's models, learned from the episodes alone,
the ones that get stuck; ``experienced``: the models that also learned from the robot's
walks through training rooms (``traversa.experiments.experience``).
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np
import pandas as pd
import pybullet

from traversa import blas
from traversa.config import load_params
from traversa.control.controller import wander
from traversa.experiments import wandering
from traversa.experiments.experience import load_experienced_models
from traversa.learning.models import load_models
from traversa.perception import scanner
from traversa.perception.features import compute_features
from traversa.perception.scanner import pixels_of_grids
from traversa.world.robot import make_actions
from traversa.world.room import objects_at
from traversa.world.scene import ObjectSpec, robot_clearance
from traversa.world.sim import World

#: Objects closer than this to the robot's collision shape count as in contact.
CONTACT_M = 0.01
#: A wall closer than this to the robot counts as near.
WALL_NEAR_M = 0.15


class _Only:
    """A ``World`` stand-in for ``scanner.scan`` that casts against some primitives only."""

    def __init__(self, world: World, primitives):
        self._world, self._primitives = world, primitives

    def scanner_pose(self):
        return self._world.scanner_pose()

    def cast_rays(self, starts, ends, near=None):
        from traversa.world import raycast

        return raycast.cast(starts, ends, self._primitives, floor=True, near=near)


def _robot_frame(pose, point):
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = point[0] - x, point[1] - y
    return c * dx + s * dy, -s * dx + c * dy


def _tilt_deg(shape: str, quat) -> float:
    """How far the object is tipped from resting as placed (0: as placed)."""
    m = np.array(pybullet.getMatrixFromQuaternion(quat)).reshape(3, 3)
    if shape == "sphere":
        return 0.0
    if shape == "cylinder_lying":  # the axis (local z) should be horizontal
        return math.degrees(math.asin(min(1.0, abs(m[2, 2]))))
    if shape == "cylinder_upright":
        return math.degrees(math.acos(min(1.0, abs(m[2, 2]))))
    # a box rests flat on any face: the smallest angle of a local axis to the vertical
    return math.degrees(math.acos(min(1.0, float(np.abs(m[2, :]).max()))))


class StateObserver:
    """Captures the world at each decision (before the action runs)."""

    def __init__(self, room, params, forward_pixels):
        self.room, self.params, self.forward_pixels = room, params, forward_pixels
        self.states = []

    def before_action(self, world, step, decision):
        b = world.bullet
        pos, quat = b.getBasePositionAndOrientation(world.robot_id)
        lin, ang = b.getBaseVelocity(world.robot_id)
        roll, pitch, _ = pybullet.getEulerFromQuaternion(quat)
        self.states.append(
            {
                "pose": world.robot_pose(),
                "z": pos[2],
                "roll_deg": math.degrees(roll),
                "pitch_deg": math.degrees(pitch),
                "speed": math.hypot(lin[0], lin[1]),
                "yaw_rate": ang[2],
                "objects": world.object_states(),
                "contacts": self._contacts(world),
                "chains": self._chains(world),
                "wall_m": self._wall_distance(world),
                "image": scanner.scan(world, self.params.scanner),
                "owner": self._owners(world),
            }
        )

    def after_action(self, world, step, decision, outcome):
        pass

    def _contacts(self, world):
        """Per object within 0.3 m: (distance, contact point on the robot, robot frame)."""
        b = world.bullet
        pos, quat = b.getBasePositionAndOrientation(world.robot_id)
        inv = b.invertTransform(pos, quat)
        out = {}
        for i, body in enumerate(world.object_ids):
            pts = b.getClosestPoints(world.robot_id, body, 0.3)
            if pts:
                p = min(pts, key=lambda c: c[8])
                local = b.multiplyTransforms(inv[0], inv[1], p[5], (0, 0, 0, 1))[0]
                out[i] = (p[8], local)
        return out

    def _chains(self, world):
        """Per object, the other objects (and -1 for a wall) within CONTACT_M of it."""
        b, ids = world.bullet, world.object_ids
        out = {}
        for i, body in enumerate(ids):
            near = [
                j
                for j, other in enumerate(ids)
                if j != i and b.getClosestPoints(body, other, CONTACT_M)
            ]
            if any(b.getClosestPoints(body, w, CONTACT_M) for w in world.wall_ids):
                near.append(-1)
            out[i] = near
        return out

    def _wall_distance(self, world):
        b = world.bullet
        d = [c[8] for w in world.wall_ids for c in b.getClosestPoints(world.robot_id, w, 1.0)]
        return min(d, default=math.inf)

    def _owners(self, world):
        """Per pixel, the index of the object it sees first (-1: floor, wall or nothing)."""
        prims = world.primitives()
        n = len(world.object_ids)
        sp = self.params.scanner
        full = scanner.scan(_Only(world, prims), sp)
        owner = np.full(full.shape, -1, np.int16)
        for i in range(n):
            alone = scanner.scan(_Only(world, [prims[i]]), sp)
            owner[(alone < sp.max_range_m) & (np.abs(alone - full) < 1e-5)] = i
        # floor rays hit with an object alone equal the full scan too: keep object pixels
        # only where the object itself is hit, i.e. the range differs from the floor-only one
        floor_only = scanner.scan(_Only(world, []), sp)
        owner[np.abs(full - floor_only) < 1e-6] = -1
        return owner


def fresh_scene(states: np.ndarray, objects, pose) -> list[ObjectSpec]:
    """The room's objects at their current poses, in the robot frame, upright and at rest."""
    x, y, yaw = pose
    moved = objects_at(objects, states)
    out = []
    for o in moved:
        rx, ry = _robot_frame(pose, (o.x, o.y))
        out.append(
            dataclasses.replace(o, x=rx, y=ry, yaw_deg=(o.yaw_deg - math.degrees(yaw)) % 360.0)
        )
    return out


def _ask(world: World, objects, p, model, action) -> tuple[float, bool]:
    """(forward decision value, physics success) in a fresh scene of ``objects``."""
    world.reset(objects)
    x = compute_features(scanner.scan(world, p.scanner), p.scanner, p.features)
    value = round(float(model.decision(x[model.feature_indices])), 3)
    world.reset(objects)
    return value, bool(world.run_action(action, p.actions.success_fraction).success)


def diagnose(
    params, models, n_rooms: int, n_actions: int, controller_name: str = "affordance"
) -> pd.DataFrame:
    p = dataclasses.replace(
        params, wandering=dataclasses.replace(params.wandering, n_actions=n_actions)
    )
    actions = {a.name: a for a in make_actions(p.actions)}
    fwd = models["forward"]
    grids = np.unique(fwd.feature_indices // (3 + 2 * p.features.bins))
    fwd_pixels = np.zeros(p.scanner.rows * p.scanner.cols, bool)
    fwd_pixels[pixels_of_grids(grids, p.scanner, p.features.grid_px)] = True
    fwd_pixels = fwd_pixels.reshape(p.scanner.rows, p.scanner.cols)
    fan = scanner.pixel_angles_deg(p.scanner)[1]
    rows = []
    with (
        blas.one_thread(),
        World(p.world, p.robot) as world,
        World(p.world, p.robot) as fresh,
    ):
        for r, (room, run_seed) in enumerate(wandering.rooms(p)[:n_rooms]):
            world.reset(room.objects, room.walls)
            obs = StateObserver(room, p, fwd_pixels)
            controller = wandering.make_controller(controller_name, p, models, run_seed)
            log = wander(
                world,
                controller,
                list(actions.values()),
                n_actions,
                p.actions.success_fraction,
                0,
                obs,
            )
            steps = log.steps
            for i in range(1, len(steps)):
                if not steps["stopped"].iloc[i - 1]:
                    continue
                s, st = obs.states[i], steps.iloc[i]
                touching = sorted(
                    k for k, (d, _) in s["contacts"].items() if d < CONTACT_M
                ) or list(steps["touched"].iloc[i - 1])
                near = min(touching, key=lambda k: s["contacts"].get(k, (1.0,))[0])
                o = room.objects[near]
                state = s["objects"][near]
                ox, oy = _robot_frame(s["pose"], state[:2])
                dist, cp = s["contacts"].get(near, (math.nan, (math.nan,) * 3))
                mask = s["owner"] == near
                cols = np.flatnonzero(mask.any(axis=0))
                value = st["values"][0] if st["requested"][0] == "forward" else math.nan
                scene = fresh_scene(s["objects"], room.objects, s["pose"])
                fresh.reset(scene)
                image = scanner.scan(fresh, p.scanner)
                x = compute_features(image, p.scanner, p.features)
                fresh_value = float(fwd.decision(x[fwd.feature_indices]))
                outcome = fresh.run_action(actions["forward"], p.actions.success_fraction)
                fresh_obj = scene[near]
                alone = _ask(fresh, [fresh_obj], p, fwd, actions["forward"])
                back = 0.02 - robot_clearance(fresh_obj, p.robot)
                backed_obj = dataclasses.replace(fresh_obj, x=fresh_obj.x + max(back, 0.0))
                backed = _ask(fresh, [backed_obj], p, fwd, actions["forward"])
                rel_yaw = (fresh_obj.yaw_deg + 90.0) % 180.0 - 90.0
                behind = s["chains"][near]
                behind_obj = [j for j in behind if j >= 0]
                rows.append(
                    {
                        "room": r,
                        "step": i,
                        "executed": st["executed"],
                        "stopped": bool(st["stopped"]),
                        "fwd_value": round(value, 3),
                        "shape": o.shape,
                        "size": o.size,
                        "rel_yaw_deg": round(rel_yaw, 1),
                        "n_touching": len(touching),
                        "obj_x": round(ox, 3),
                        "obj_y": round(oy, 3),
                        "gap_m": round(dist, 4),
                        "contact_x": round(cp[0], 3),
                        "contact_y": round(cp[1], 3),
                        "contact_z": round(cp[2], 3),
                        "obj_tilt_deg": round(_tilt_deg(o.shape, state[3:]), 1),
                        "obj_z_rise": round(state[2] - (o.height() / 2), 3)
                        if o.shape != "cylinder_lying"
                        else round(state[2] - o.size / 2, 3),
                        "obj_shift_m": round(math.hypot(state[0] - o.x, state[1] - o.y), 3),
                        "clearance_circle_m": round(robot_clearance(fresh_obj, p.robot), 3),
                        "px_seen": int(mask.sum()),
                        "px_in_fwd_grids": int((mask & fwd_pixels).sum()),
                        "fan_min_deg": round(float(np.abs(fan[cols]).min()), 1)
                        if len(cols)
                        else math.nan,
                        "wall_m": round(s["wall_m"], 3),
                        "behind": ",".join(
                            "wall" if j < 0 else room.objects[j].shape for j in behind
                        ),
                        "behind_px_seen": int(np.isin(s["owner"], behind_obj).sum()),
                        "robot_z": round(s["z"], 4),
                        "roll_deg": round(s["roll_deg"], 2),
                        "pitch_deg": round(s["pitch_deg"], 2),
                        "speed": round(s["speed"], 3),
                        "fresh_value": round(fresh_value, 3),
                        "fresh_success": bool(outcome.success),
                        "fresh_touched": near in outcome.touched,
                        "alone_value": alone[0],
                        "alone_success": alone[1],
                        "backed_m": round(max(back, 0.0), 3),
                        "backed_value": backed[0],
                        "backed_success": backed[1],
                    }
                )
    return pd.DataFrame(rows)


def summarize(df: pd.DataFrame, params, models) -> None:
    fwd = models["forward"]
    stuck = df[df["executed"] == "forward"]
    print(f"\n{len(df)} decisions after a stop; forward afforded in {len(stuck)}")
    print(f"forward afforded and stopped again: {int(stuck['stopped'].sum())}")
    with World(params.world, params.robot) as world:
        empty, _ = _ask(
            world, [], params, fwd, {a.name: a for a in make_actions(params.actions)}["forward"]
        )
    print(
        f"forward SVM intercept {fwd.intercept:.3f}; decision value in an empty scene {empty:.3f}"
    )
    share = stuck["px_in_fwd_grids"] / stuck["px_seen"].clip(lower=1)
    print(
        f"median share of the touched object's pixels inside forward's grids: {share.median():.3f}"
    )
    checks = {
        "gap < 1 cm (in contact)": stuck["gap_m"] < CONTACT_M,
        "circle clearance < 2 cm (never in training)": stuck["clearance_circle_m"] < 0.02,
        "object tipped > 5 deg": stuck["obj_tilt_deg"] > 5,
        "object moved > 5 cm since placed": stuck["obj_shift_m"] > 0.05,
        "robot tilted > 1 deg": (stuck["roll_deg"].abs() > 1) | (stuck["pitch_deg"].abs() > 1),
        "robot lifted > 5 mm": stuck["robot_z"]
        > params.robot.ground_clearance_m + params.robot.body_height_m / 2 + 0.005,
        "touched object itself touches another object or a wall": stuck["behind"].fillna("") != "",
        "contact on the front face": stuck["contact_x"] > params.robot.length_m / 2 - 0.01,
        "object centre beside the robot (|y| > half width)": stuck["obj_y"].abs()
        > params.robot.width_m / 2,
        "contact on a side": stuck["contact_y"].abs() > params.robot.width_m / 2 - 0.01,
        "object unseen by the scanner": stuck["px_seen"] == 0,
        "object not in forward's grids": stuck["px_in_fwd_grids"] == 0,
        "wall within 15 cm": stuck["wall_m"] < WALL_NEAR_M,
        "robot moving > 5 cm/s": stuck["speed"] > 0.05,
        "fresh rebuild: physics stops forward": ~stuck["fresh_success"],
        "fresh rebuild: model affords forward": stuck["fresh_value"] > 0,
        "fresh rebuild stopped AND model affords": (~stuck["fresh_success"])
        & (stuck["fresh_value"] > 0),
        "object alone at rest: physics stops": ~stuck["alone_success"],
        "object alone at rest: model affords": stuck["alone_value"] > 0,
        "backed to 2 cm circle clearance: physics stops": ~stuck["backed_success"],
        "backed to 2 cm circle clearance: model affords": stuck["backed_value"] > 0,
        "decision value in (0, 0.5]": (stuck["fwd_value"] > 0) & (stuck["fwd_value"] <= 0.5),
        "decision value above the empty scene's": stuck["fwd_value"] > empty,
    }
    print(pd.DataFrame({"count": {k: int(v.sum()) for k, v in checks.items()}}).to_string())
    print("\nby touched shape:")
    print(
        stuck.groupby("shape").agg(
            n=("step", "size"),
            value=("fwd_value", "median"),
            fresh_value=("fresh_value", "median"),
            fresh_stopped=("fresh_success", lambda s: int((~s).sum())),
        )
    )


def _half_depth(shape: str, size: float, yaw: float) -> float:
    """How far the object reaches towards the robot (along -x) from its centre."""
    c, s = abs(math.cos(math.radians(yaw))), abs(math.sin(math.radians(yaw)))
    if shape == "box":
        return size / 2 * (c + s)
    if shape == "cylinder_lying":  # length = diameter = size: a square side view
        return size / 2 * (c + s)
    return size / 2


def probe(params, models, size: float = 0.3) -> pd.DataFrame:
    """One object ahead (or beside the front corner) at a bumper gap, robot at rest: the
    physics label against the forward model, and whether training could hold the scene
    (footprint circle >= scenes.gap_m from the robot)."""
    fwd = models["forward"]
    action = {a.name: a for a in make_actions(params.actions)}["forward"]
    front = params.robot.length_m / 2
    w = params.robot.width_m / 2
    cases = [  # (shape, size, yaw, y): the room's stuck cases, and their neighbours
        ("cylinder_lying", size, 0.0, 0.0),
        ("cylinder_lying", size, 45.0, 0.0),
        ("cylinder_lying", size, 90.0, 0.0),
        ("box", size, 0.0, 0.0),
        ("box", size, 0.0, w),
        ("box", size, 45.0, w),
        ("box", 0.226, 0.0, 0.2),
        ("box", 0.226, 20.0, 0.2),
        ("box", 0.226, 20.0, 0.25),
        ("sphere", size, 0.0, 0.0),
    ]
    rows = []
    with World(params.world, params.robot) as world:
        for shape, side, yaw, y in cases:
            for gap in (0.0, 0.02, 0.05, 0.1, 0.2):
                half = _half_depth(shape, side, yaw)
                o = ObjectSpec(shape, side, front + gap + half, y, yaw)
                value, success = _ask(world, [o], params, fwd, action)
                rows.append(
                    {
                        "shape": shape,
                        "size": side,
                        "yaw": yaw,
                        "y": round(y, 3),
                        "gap_m": gap,
                        "in_training": robot_clearance(o, params.robot) >= params.scenes.gap_m,
                        "physics": "afforded" if success else "stopped",
                        "fwd_value": value,
                    }
                )
    return pd.DataFrame(rows)


def training_support(params) -> dict:
    """How often the training scenes (re-drawn from the episode seeds, no physics) hold an
    object near the bumper in the robot's corridor, and where forward's grids look."""
    from traversa.experiments.episodes import episode_seeds, sample_scene

    r = params.robot
    near = []
    end_on = 0
    for seed in episode_seeds(params.episodes.seed, params.episodes.n_episodes):
        objects = sample_scene(np.random.default_rng(int(seed)), params.scenes, r)
        ahead = [
            (robot_clearance(o, r), o)
            for o in objects
            if o.x > 0 and abs(o.y) < r.width_m / 2 + o.footprint_radius()
        ]
        near.append(min((c for c, _ in ahead), default=math.inf))
        end_on += any(
            c < 0.1 and o.shape == "cylinder_lying" and min(o.yaw_deg, 180 - o.yaw_deg) < 20
            for c, o in ahead
        )
    near = np.array(near)
    return {
        "episodes": len(near),
        "corridor object, circle clearance < 5 cm": int((near < 0.05).sum()),
        "corridor object, circle clearance < 10 cm": int((near < 0.10).sum()),
        "end-on lying cylinder (axis within 20 deg) < 10 cm": int(end_on),
    }


def forward_view(params, models) -> str:
    """The pitch and fan span of the forward model's grids, and the floor they cover."""
    fwd = models["forward"]
    per = 3 + 2 * params.features.bins
    grids = np.unique(fwd.feature_indices // per)
    g, sp = params.features.grid_px, params.scanner
    pitch, fan = scanner.pixel_angles_deg(sp)
    rows, cols = grids // (sp.cols // g), grids % (sp.cols // g)
    lo = pitch[rows * g + g - 1].min()
    hi = pitch[rows * g].max()
    near = params.robot.scanner_height_m / math.tan(math.radians(-lo))
    bumper = near - (params.robot.length_m / 2 - params.robot.scanner_forward_m)
    return (
        f"forward: {len(fwd.feature_indices)} features in {len(grids)} grids, pitch "
        f"{lo:.1f}..{hi:.1f} deg, fan {fan[cols * g + g - 1].min():.1f}.."
        f"{fan[cols * g].max():.1f} deg: the floor from {bumper:.2f} m ahead of the bumper"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--rooms", type=int, default=2)
    ap.add_argument("--actions", type=int, default=40)
    ap.add_argument("--controller", default="affordance")
    ap.add_argument("--models", choices=("scenes_only", "experienced"), default="scenes_only")
    ap.add_argument("--csv", default=None)
    args = ap.parse_args()
    params = load_params(args.params)
    if args.models == "experienced":
        models = load_experienced_models(params)
    else:
        models = load_models(params.learning.models_path, params)
    pd.set_option("display.width", 250, "display.max_columns", 40, "display.max_rows", 400)
    print(forward_view(params, models))
    print(training_support(params))
    print(probe(params, models).to_string())
    df = diagnose(params, models, args.rooms, args.actions, args.controller)
    pd.set_option("display.width", 250, "display.max_columns", 40, "display.max_rows", 400)
    print(df.to_string())
    summarize(df, params, models)
    if args.csv:
        df.to_csv(args.csv, index=False)


if __name__ == "__main__":
    main()
