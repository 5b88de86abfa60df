"""Notebook 04's tables and sentences say what their inputs hold."""

import pandas as pd

from tests.conftest import committed_params
from traversa.reporting import wandering_views


def test_the_plateau_sentence_follows_the_table():
    plateau = pd.DataFrame({"flat_before_half_the_cap": [True, False, True]})
    sentence = wandering_views.plateau_sentence(plateau)
    assert sentence.startswith("2 of 3 actions") and "still gain towards the cap" in sentence
    plateau["flat_before_half_the_cap"] = True
    assert wandering_views.plateau_sentence(plateau).endswith("well before the cap.")


def test_decisions_grouped_by_the_actions_they_asked():
    decisions = pd.DataFrame(
        {
            "requests": [1, 1, 3],
            "rays": [10, 30, 90],
            "grids": [1, 3, 9],
            "full_scan_ms": [5.0, 5.0, 5.0],
            "full_features_ms": [2.0, 2.0, 2.0],
            "decision_ms": [1.0, 3.0, 8.0],
        }
    )
    table = wandering_views.decisions_by_requests(decisions)
    assert table["decisions"].tolist() == [2, 1]
    assert table.loc[1, "rays"] == 20 and table.loc[1, "decision_ms_max"] == 3.0


def test_the_parameters_table_shows_the_params_values():
    params = committed_params()
    table = wandering_views.parameters_table(params).set_index("parameter")["value"]
    assert table["objects"] == params.room.n_objects
    assert table["walk policy"] == params.experience.policy
