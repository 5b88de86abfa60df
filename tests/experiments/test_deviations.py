"""The learned controllers as sets of deviations: names derived from the flags, and the
deviations table's arithmetic."""

import itertools

import pytest

from traversa.experiments import deviations
from traversa.experiments.deviations import Deviations


def test_every_combination_has_its_own_name_and_the_old_names_stand():
    every = [Deviations(*flags) for flags in itertools.product([False, True], repeat=4)]
    assert len({d.name for d in every}) == 16
    assert Deviations(True, True, True, True).name == "affordance"
    assert Deviations().name == "affordance_as_paper"
    assert deviations.removed("margin").name == "affordance_sign"
    assert deviations.removed("veto").name == "affordance_memoryless"
    assert deviations.removed("experience").name == "affordance_scenes_only"
    assert deviations.removed("turns").name == "affordance_action_turns"
    assert deviations.added("veto").name == "affordance_as_paper_plus_veto"
    assert Deviations(margin=True, turns=True).name == "affordance_as_paper_plus_margin_plus_turns"
    assert deviations.added("experience").model_set == "experienced"
    assert deviations.removed("experience").model_set == "scenes_only"
    assert list(deviations.LEARNED)[:6] == [
        "affordance",
        "affordance_sign",
        "affordance_memoryless",
        "affordance_scenes_only",
        "affordance_action_turns",
        "affordance_as_paper",
    ]


def _metrics(stops: dict) -> dict:
    return {n: {"stops": {"mean": s}, "distance_m": {"mean": 10.0 - s}} for n, s in stops.items()}


def test_the_table_subtracts_the_robot_each_variant_changes():
    stops = {"affordance": 6.0, "affordance_as_paper": 70.0}
    for i, n in enumerate(deviations.NAMES):
        stops[deviations.added(n).name] = 60.0 - 10 * i
        stops[deviations.removed(n).name] = 7.0 + i
    d = deviations.deviations_summary(_metrics(stops))
    assert d["paper"] == {"stops": 70.0, "distance_m": -60.0}
    assert d["deployed"] == {"stops": 6.0, "distance_m": 4.0}
    veto = d["veto"]  # the third: added 40 stops, removed 9
    assert veto["added_to_paper"] == {
        "stops": 40.0,
        "distance_m": -30.0,
        "stops_delta": -30.0,
        "distance_delta_m": 30.0,
    }
    assert veto["removed_from_deployed"]["stops_delta"] == 3.0
    assert veto["removed_from_deployed"]["distance_delta_m"] == -3.0
    del stops["affordance_as_paper_plus_turns"]
    assert deviations.deviations_summary(_metrics(stops)) is None


@pytest.mark.parametrize("n", deviations.NAMES)
def test_added_and_removed_are_the_paper_and_the_deployed_robot_but_one(n):
    assert deviations.added(n).on == (n,)
    assert set(deviations.removed(n).on) == set(deviations.NAMES) - {n}
