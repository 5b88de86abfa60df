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


def test_the_deviations_table_and_sentence_read_the_deltas():
    from traversa.experiments import deviations

    stops = {"affordance": 6.0, "affordance_as_paper": 70.0}
    for i, n in enumerate(deviations.NAMES):
        stops[deviations.added(n).name] = 60.0 - 10 * i  # turns: 30, the most cut
        stops[deviations.removed(n).name] = 7.0 + i  # turns: 10, the most added
    metrics = {
        "deviations": deviations.deviations_summary(
            {n: {"stops": {"mean": s}, "distance_m": {"mean": 1.0}} for n, s in stops.items()}
        )
    }
    table = wandering_views.deviations_view(metrics)
    assert table.loc["veto", ("added to the paper's robot", "Δ stops")] == -30.0
    assert table.loc["experience", ("removed from the deployed robot", "stops")] == 7.0
    sentence = wandering_views.deviations_sentence(metrics)
    assert "`turns` lowers the stops most: 30.0 stops (-40.0)" in sentence
    assert "`turns` raises the stops most: 10.0 stops (+4.0)" in sentence


def economy_summary(scale):
    counted = {"ray_saving": 0.8, "pixel_saving": 0.8, "grid_saving": 0.9}
    return {
        "scan_time_saving": 0.7 * scale,
        "feature_time_saving": 0.8 * scale,
        "per_decision": {
            "scan_time_saving": 0.5,
            "feature_time_saving": 0.6,
            "full_perception_ms": {"median": 40.0},
        },
        "deterministic": {
            "per_request": counted,
            "per_decision": counted,
            "scan_rows": {"per_request_saving": 0.25 * scale, "per_decision_saving": 0.125},
        },
        "decision_time": {
            "decisions": 10,
            "mean_requests": 2.0,
            **{k: 5.0 for k in ("median_ms", "mean_ms", "p95_ms", "p99_ms", "max_ms")},
            "share_over_30": 0.1,
        },
    }


def test_the_economy_table_shows_counted_rows_and_the_runs_decision_times():
    summary = {
        **economy_summary(1.0),
        "paper": {"scan_time_saving": 0.766, "feature_time_saving": 0.81},
    }
    summary["as_paper"] = economy_summary(2.0)
    table = wandering_views.economy_view(summary).set_index("saving")
    assert table.loc["scan time", "as_paper_per_request_%"] == 140.0
    assert table.loc["pixels cast", "per_decision_%"] == 80.0
    rows = table.loc["scan rows (pitching scanner)"]
    assert rows["per_request_%"] == 25.0 and rows["as_paper_per_request_%"] == 50.0
    assert rows["per_decision_%"] == 12.5
    times = wandering_views.decision_time_view(summary)
    assert times.loc["share_over_30_ms_%", "affordance"] == 10.0
    assert times.loc["decision_p99_ms", "affordance_as_paper"] == 5.0
