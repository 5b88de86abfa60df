"""Side experiment (not in the pipeline; prints, asserts nothing): does training on scenes
whose objects may touch the robot cure the wandering robot's stuck states?

Training scenes keep every object's footprint *circle* ``scenes.gap_m`` (2 cm) from the
robot, so a box face never comes closer than 2-10 cm, while the stuck states of notebook
04 are contacts (``benchmarks/diagnose_stuck.py``). Here the clearance is measured to the
object's true footprint (square, rectangle or circle) and may go down to ``--gap``. Both
kinds of scenes get a dataset of ``--episodes`` episodes, the protocol at a third per
part, and the same rooms with the affordance controller (plain and with the veto).

    .venv/bin/python benchmarks/experiment_contact_scenes.py --episodes 1500 --rooms 3 --actions 60

Session 2 measured (1500 episodes, 3 rooms x 60 actions): circle 2 cm: accuracy
93.8-97.0%, affordance stuck 52.8% of actions, veto 45.0%; true footprint 5 mm: accuracy
91.8-95.2%, stuck 79.4%, veto 36.7%. Contact scenes alone made the plain controller worse.
With ``--contact-share 0.3`` (30% of the scenes get one object 2-30 mm from the front or
front corner): accuracy 86.8-91.4% (78% afforded), stuck 45.0% with 27.0 stops per run
(usual scenes: 33.3), veto 22.2% with 15.3 stops.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path

import numpy as np
from _thirds import generate_and_learn  # benchmarks/: the script's own folder

import traversa.experiments.episodes as episodes_module
import traversa.world.scene as scene_module
from traversa.config import load_params
from traversa.experiments import wandering
from traversa.learning import models


def _rectangle(cx, cy, hx, hy, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    corners = ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))
    return [np.array([cx + c * x - s * y, cy + s * x + c * y]) for x, y in corners]


def _point_segment(x, a, b):
    ab = b - a
    t = np.clip(np.dot(x - a, ab) / max(float(np.dot(ab, ab)), 1e-18), 0.0, 1.0)
    return float(np.linalg.norm(x - (a + t * ab)))


def _inside(point, polygon):
    """Inside a convex counter-clockwise polygon."""
    for a, b in zip(polygon, polygon[1:] + polygon[:1], strict=True):
        if (b[0] - a[0]) * (point[1] - a[1]) - (b[1] - a[1]) * (point[0] - a[0]) < 0:
            return False
    return True


def footprint_clearance(o, robot) -> float:
    """Distance from the object's true footprint to the robot's rectangle (< 0: overlap)."""
    if o.shape in ("sphere", "cylinder_upright"):
        dx = max(abs(o.x) - robot.length_m / 2, 0.0)
        dy = max(abs(o.y) - robot.width_m / 2, 0.0)
        return math.hypot(dx, dy) - o.size / 2
    half_long = o.size / 2 if o.shape == "box" else o.cylinder_length / 2
    shape = _rectangle(o.x, o.y, half_long, o.size / 2, math.radians(o.yaw_deg))
    body = _rectangle(0.0, 0.0, robot.length_m / 2, robot.width_m / 2, 0.0)
    if any(_inside(v, body) for v in shape) or any(_inside(v, shape) for v in body):
        return -1.0
    edges = lambda poly: zip(poly, poly[1:] + poly[:1], strict=True)  # noqa: E731
    return min(
        min(_point_segment(p, a, b), _point_segment(q, a, b), _point_segment(a, p, q))
        for p, q in edges(shape)
        for a, b in edges(body)
    )


def with_contact(sample_scene, share: float):
    """A scene sampler that, in ``share`` of the scenes, moves the first object to touch
    the robot's front or front corner (true-footprint gap 2-30 mm, bearing +-70 deg)."""

    def sample(rng, scenes, robot):
        objects = sample_scene(rng, scenes, robot)
        if rng.random() >= share:
            return objects
        first, others = objects[0], objects[1:]
        for _ in range(2000):
            bearing = math.radians(rng.uniform(-70.0, 70.0))
            r = rng.uniform(0.2, 0.7)
            moved = dataclasses.replace(
                first, x=round(r * math.cos(bearing), 4), y=round(r * math.sin(bearing), 4)
            )
            if not 0.002 <= footprint_clearance(moved, robot) <= 0.03:
                continue
            if all(
                math.hypot(moved.x - p.x, moved.y - p.y)
                >= moved.footprint_radius() + p.footprint_radius() + scenes.gap_m
                for p in others
            ):
                return [moved, *others]
        return objects

    return sample


def learn_and_wander(params, out: Path, rooms: int, actions: int, label: str) -> None:
    data, result = generate_and_learn(params, out, workers=1)
    accuracy = result.summary()["test_accuracy"]
    main = load_params("params.yaml")
    model_set = result.model_set(data.meta["headings_deg"], models.params_fingerprint(main))
    room_params = dataclasses.replace(
        main, wandering=dataclasses.replace(main.wandering, n_rooms=rooms, n_actions=actions)
    )
    names = ["affordance_memoryless", "affordance"]  # without and with the veto
    runs = wandering.run_rooms(room_params, model_set, names)
    metrics = wandering.controller_metrics(wandering.run_table(runs))
    print(
        f"{label}: afforded {data.labels.mean():.1%}, accuracy {accuracy.min():.1%}-{accuracy.max():.1%}"
    )
    for name in names:
        stuck = wandering.stuck_summary(runs, name)["share_of_actions"]
        print(
            f"  {name:<24} distance {metrics[name]['distance_m']['mean']:5.1f} m"
            f"  stops {metrics[name]['stops']['mean']:5.1f}  stuck {stuck:.1%}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--gap", type=float, default=0.005)
    parser.add_argument("--episodes", type=int, default=1500)
    parser.add_argument("--rooms", type=int, default=3)
    parser.add_argument("--actions", type=int, default=60)
    parser.add_argument(
        "--contact-share",
        type=float,
        default=0.0,
        help="also a third dataset: this share of scenes gets one object touching the front",
    )
    parser.add_argument("--out", default="/tmp/traversa_contact_experiment")
    args = parser.parse_args()
    params = load_params("params.yaml")
    params = dataclasses.replace(
        params, episodes=dataclasses.replace(params.episodes, n_episodes=args.episodes)
    )
    out = Path(args.out)
    learn_and_wander(params, out / "circle", args.rooms, args.actions, "footprint circles, 2 cm")
    scene_module.robot_clearance = footprint_clearance  # place_apart looks it up at call time
    contact = dataclasses.replace(params, scenes=dataclasses.replace(params.scenes, gap_m=args.gap))
    learn_and_wander(
        contact, out / "footprint", args.rooms, args.actions, f"true footprints, {args.gap} m"
    )
    if args.contact_share > 0:
        episodes_module.sample_scene = with_contact(
            episodes_module.sample_scene, args.contact_share
        )
        label = f"true footprints, {args.contact_share:.0%} of scenes with a contact"
        learn_and_wander(contact, out / "oversampled", args.rooms, args.actions, label)


if __name__ == "__main__":
    main()
