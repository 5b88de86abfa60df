"""The office set holds both sides of what the drive can push, and the action in play is
the one the object stands on."""

import pandas as pd
import pytest

from traversa.experiments import office
from traversa.world.robot import make_actions

GIVE_WAY = ("trash_bin", "trash_bin_lying", "cardboard_box", "pole", "small_ball")


def test_the_set_is_split_by_what_the_drive_pushes(world, params):
    forward = make_actions(params.actions)[0]
    afforded = {}
    for name in office.OFFICE_OBJECTS:
        world.reset([office.office_object(name, 0.6, 0.0)])
        afforded[name] = world.run_action(forward, params.actions.success_fraction).success
    assert {n for n, ok in afforded.items() if ok} == set(GIVE_WAY)
    # Roughly half of the in-play answers are "afforded": the majority answer is no floor.
    assert 0.4 <= len(GIVE_WAY) / len(office.OFFICE_OBJECTS) <= 0.6


def test_place_faces_the_robot():
    o = office.office_object("pc_case", 1.0, 90.0)
    assert (o.x, o.y, o.yaw_deg) == pytest.approx((0.0, 1.0, 90.0))


def _rows():
    return pd.DataFrame(
        {
            "world": ["reality"] * 5,
            "group": ["office", "office", "office", "office", "fig6"],
            "bearing_deg": [0.0, 0.0, 20.0, 20.0, 0.0],
            "heading_deg": [0.0, 20.0, 20.0, 0.0, 0.0],
            "truth": [True, True, False, True, False],
            "predicted": [True, False, True, True, False],
            "deployed_predicted": [True, True, False, True, True],
        }
    )


def test_in_play_is_the_office_action_on_the_objects_heading():
    assert office.in_play(_rows()).tolist() == [True, False, True, False, False]


def test_in_play_scores_against_the_majority_answer():
    entry = office.in_play_accuracy(_rows())["reality"]
    assert entry["n"] == 2
    # truth [True, False]; scenes-only [True, True]: one of two right, recall 1 and 0
    assert entry["scenes_only"] == {
        "accuracy": 0.5,
        "balanced_accuracy": 0.5,
        "majority": 0.5,
        "afforded_share": 0.5,
    }
    assert entry["deployed"]["accuracy"] == 1.0 and entry["deployed"]["balanced_accuracy"] == 1.0
