"""Office objects never seen in training, placed where the answer is not constant.

The training objects all weigh ``world.object_mass_kg``; boxes and upright cylinders of
that mass stop the robot, spheres and lying cylinders roll away. Real office objects do
not keep to that rule: an empty bin or a cardboard box is pushed aside, a filled bin or a
PC case is not, whatever the shape says. The set below holds both sides of what the
drive can push (measured: ``tests/experiments/test_office.py``), so a model that reads
shape alone is found out.

Each object is placed on the heading of each action at one distance; the action whose
heading the object lies on is the one *in play*: whether it is afforded is the object's
question, not the free floor's. The other actions of the same placement are mostly
afforded by the empty floor beside the object, so their accuracy is reported apart.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd

from traversa.learning.training import balanced_accuracy, confusion
from traversa.world.scene import ObjectSpec

__all__ = ["OFFICE_OBJECTS", "in_play", "in_play_accuracy", "office_object", "place"]

#: Office objects never seen in training, as (description, object at the origin); each is
#: placed facing the robot. Masses are an empty office bin's, a desktop PC's and so on;
#: the first five are pushed or rolled away by the drive, the last four stop it.
OFFICE_OBJECTS: dict[str, tuple[str, ObjectSpec]] = {
    "trash_bin": (
        "empty open-top hollow cylinder, 30 cm wide, 40 cm tall, 1 cm wall, 1.5 kg",
        ObjectSpec("bin_upright", 0.3, 0.0, 0.0, length=0.4, mass_kg=1.5),
    ),
    "trash_bin_lying": (
        "the same bin on its side, axis across the line of sight (it can roll)",
        ObjectSpec("bin_lying", 0.3, 0.0, 0.0, yaw_deg=90.0, length=0.4, mass_kg=1.5),
    ),
    "cardboard_box": (
        "empty cardboard box, 30 cm cube, 0.5 kg (training boxes: 12 kg)",
        ObjectSpec("box", 0.3, 0.0, 0.0, extents=(0.3, 0.3, 0.3), mass_kg=0.5),
    ),
    "pole": (
        "thin upright pole, 4 cm wide, 60 cm tall (a coat stand's or chair's leg), 5 kg",
        ObjectSpec("cylinder_upright", 0.04, 0.0, 0.0, length=0.6, mass_kg=5.0),
    ),
    "small_ball": (
        "ball of 12 cm (training spheres: 20-40 cm), 0.3 kg",
        ObjectSpec("sphere", 0.12, 0.0, 0.0, mass_kg=0.3),
    ),
    "full_bin": (
        "the upright bin full of paper, 12 kg",
        ObjectSpec("bin_upright", 0.3, 0.0, 0.0, length=0.4, mass_kg=12.0),
    ),
    "pc_case": (
        "tall thin box, 45 cm deep, 20 cm wide, 45 cm tall, narrow front to the robot, 10 kg",
        ObjectSpec("box", 0.45, 0.0, 0.0, extents=(0.45, 0.2, 0.45), mass_kg=10.0),
    ),
    "planter": (
        "round planter, 30 cm wide, 45 cm tall, 20 kg",
        ObjectSpec("cylinder_upright", 0.3, 0.0, 0.0, length=0.45, mass_kg=20.0),
    ),
    "filing_box": (
        "box of files, 30 x 40 cm, 35 cm tall, 15 kg",
        ObjectSpec("box", 0.4, 0.0, 0.0, extents=(0.3, 0.4, 0.35), mass_kg=15.0),
    ),
}


def place(o: ObjectSpec, distance_m: float, bearing_deg: float) -> ObjectSpec:
    """``o`` moved to ``distance_m`` at ``bearing_deg``, turned so that it faces the robot."""
    b = math.radians(bearing_deg)
    return dataclasses.replace(
        o,
        x=round(distance_m * math.cos(b), 6),
        y=round(distance_m * math.sin(b), 6),
        yaw_deg=o.yaw_deg + bearing_deg,
    )


def office_object(name: str, distance_m: float, bearing_deg: float) -> ObjectSpec:
    return place(OFFICE_OBJECTS[name][1], distance_m, bearing_deg)


def in_play(rows: pd.DataFrame) -> pd.Series:
    """Rows of office placements whose object lies on the action's heading."""
    return (rows["group"] == "office") & np.isclose(rows["bearing_deg"], rows["heading_deg"])


def _scores(predicted: pd.Series, truth: pd.Series) -> dict:
    afforded = float(truth.mean())
    return {
        "accuracy": round(float((predicted == truth).mean()), 4),
        "balanced_accuracy": round(balanced_accuracy(confusion(truth, predicted)), 4),
        "majority": round(max(afforded, 1.0 - afforded), 4),
        "afforded_share": round(afforded, 4),
    }


def in_play_accuracy(rows: pd.DataFrame) -> dict:
    """Per world: the in-play rows' accuracy, balanced accuracy, majority answer and
    afforded share, for the scenes-only models and (if scored) the deployed ones."""
    out = {}
    part = rows[in_play(rows)]
    for world, w in part.groupby("world", sort=False):
        entry = {"n": int(len(w)), "scenes_only": _scores(w["predicted"], w["truth"])}
        if "deployed_predicted" in w:
            entry["deployed"] = _scores(w["deployed_predicted"], w["truth"])
        out[world] = entry
    return out
