"""The curiosity learner: the band, the oracle that cannot be peeked past, the schedule,
determinism, the metrics; and notebook 07 under the tiny parameters."""

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import papermill
import pytest

from tests.conftest import TINY_PARAMS
from traversa.experiments import curiosity
from traversa.experiments.episodes import generate

N_FEATURES = 40
NOTEBOOK = Path(__file__).parents[2] / "notebooks" / "07_curiosity.ipynb"


def synthetic(n=400, seed=0):
    """Two actions whose outcome is a noisy linear rule on the first features."""
    rng = np.random.default_rng(seed)
    X = rng.random((n, N_FEATURES)).astype(np.float32)
    score = X[:, 0] + X[:, 1] - 0.6 + rng.normal(0, 0.1, n)
    labels = np.stack([score > 0, X[:, 2] > 0.3], axis=1)
    return X, labels


@pytest.fixture
def settings(params):
    cp = dataclasses.replace(
        params.curiosity,
        n_features=5,
        retrain_every=10,
        refresh_every=0,
        seeds=(1, 2),
        bootstrap_sizes=(30,),
        band_widths=(1.0,),
        budgets=(30, 60, 120),
    )
    lp = dataclasses.replace(params.learning, n_test=100, n_relief=150, relieff_neighbors=5)
    return cp, lp


def test_with_a_fixed_model_exactly_the_percepts_inside_the_band_are_interacted_with(
    settings,
):
    cp, lp = settings
    cp = dataclasses.replace(cp, retrain_every=10_000)  # the bootstrap's model, never refitted
    X, labels = synthetic()
    pool = np.arange(300)
    order = np.random.default_rng(3).permutation(pool)
    oracle = curiosity.EpisodeOracle(X, labels, pool)
    (run,) = curiosity.learn(oracle, order, 30, [0.8], cp, lp)[0.8][:1]
    assert len(run.models) == 1  # one fit: the bootstrap's
    model = run.models[0][1]
    stream = order[30:]
    decision = model.decision(X[np.ix_(stream, model.selected)].astype(np.float64))
    inside = stream[np.abs(decision) < 0.8]
    assert 0 < inside.size < stream.size
    np.testing.assert_array_equal(run.interacted[30:], inside)
    assert oracle.read_set(0) == set(order[:30]) | set(inside)


def test_the_band_rule():
    d = np.array([-2.0, -0.5, 0.0, 0.99, 1.0, np.nan])
    np.testing.assert_array_equal(
        curiosity.inside_band(d, 1.0), [False, True, True, True, False, True]
    )


def test_a_skipped_episode_outcome_is_never_read(settings):
    cp, lp = settings
    X, labels = synthetic()
    pool = np.arange(300)
    order = np.random.default_rng(4).permutation(pool)
    oracle = curiosity.EpisodeOracle(X, labels, pool)
    runs = curiosity.learn(oracle, order, 30, [1.0], cp, lp)[1.0]
    for run in runs:
        read = oracle.read_set(run.action)
        assert read == set(run.interacted.tolist())  # what it read is what it counts
        skipped = set(order.tolist()) - set(run.interacted.tolist())
        assert skipped and not (skipped & read)
        np.testing.assert_array_equal(run.outcomes, labels[run.interacted, run.action])
    assert len(oracle.reads) == len(set(oracle.reads))  # no outcome read twice


def test_the_oracle_hides_its_labels_and_its_test_part():
    X, labels = synthetic(20)
    oracle = curiosity.EpisodeOracle(X, labels, pool=range(10))
    assert not any("label" in name for name in vars(oracle) if not name.startswith("_Ep"))
    with pytest.raises(KeyError):
        oracle.interact(15, 0)  # not in the pool: a held-out episode
    assert oracle.reads == []


def test_random_choice_reads_the_stream_in_order(settings):
    cp, lp = settings
    X, labels = synthetic()
    order = np.random.default_rng(5).permutation(300)
    oracle = curiosity.EpisodeOracle(X, labels, range(300))
    run = curiosity.learn(oracle, order, 30, [curiosity.RANDOM], cp, lp)[curiosity.RANDOM][0]
    np.testing.assert_array_equal(run.interacted, order)
    assert run.fits == 0  # random choice decides nothing with its model


def test_refreshing_the_features_and_retraining(settings):
    cp, lp = settings
    cp = dataclasses.replace(cp, refresh_every=40, retrain_every=5)
    X, labels = synthetic()
    order = np.random.default_rng(6).permutation(300)
    run = curiosity.learn(curiosity.EpisodeOracle(X, labels, range(300)), order, 30, [1.0], cp, lp)[
        1.0
    ][0]
    counts = [n for n, _ in run.models]
    assert counts[0] == 30 and all(b - a == 5 for a, b in zip(counts, counts[1:], strict=False))
    assert all(sel.size == 5 for _, sel in run.selections)
    assert {0, 1} & set(run.selections[-1][1].tolist())  # the relevant features are found


def test_a_one_class_bootstrap_asks_until_it_meets_the_other_class(settings):
    cp, lp = settings
    X, labels = synthetic()
    labels = labels.copy()
    order = np.random.default_rng(7).permutation(300)
    labels[order[:30], 0] = True  # the bootstrap meets one class only
    labels[order[30:45], 0] = True
    run = curiosity.learn(curiosity.EpisodeOracle(X, labels, range(300)), order, 30, [1.0], cp, lp)[
        1.0
    ][0]
    np.testing.assert_array_equal(run.interacted[:46], order[:46])  # every one until a miss
    assert run.selections[0][1].size == 0 and run.selections[1][0] == 46


def test_the_study_is_deterministic_and_curiosity_asks_less(settings):
    cp, lp = settings
    X, labels = synthetic()
    a = curiosity.run_study(X, labels, ["one", "two"], cp, lp)
    b = curiosity.run_study(X, labels, ["one", "two"], cp, lp)
    cols = [c for c in a.columns if c != "learn_s"]
    assert a[cols].equals(b[cols])
    pool = 400 - 100
    assert set(a["budget"]) == {30, 60, 120, pool}
    cur = a[a["learner"] == "curiosity"]
    assert (cur["interactions"] < pool).all()
    metrics = curiosity.curiosity_metrics(a, cp, pool)
    assert set(metrics["budget_within_1pt"]) == {"curiosity", "random"}
    assert 0.5 < metrics["full_data_accuracy"] <= 1.0
    json.dumps(metrics)  # plain JSON


def test_budget_within():
    import pandas as pd

    curve = pd.Series([0.80, 0.90, 0.935, 0.95], index=[10, 20, 40, 80])
    assert curiosity.budget_within(curve, 0.945) == 40
    assert curiosity.budget_within(curve, 0.99) is None


# -- notebook 07 under the tiny parameters -------------------------------------------------


def test_notebook_07_under_tiny_params(tmp_path, tiny_params):
    root = tmp_path
    shutil.copy(TINY_PARAMS, root / "params.yaml")
    shutil.copy(NOTEBOOK.parents[1] / "claims.yaml", root / "claims.yaml")
    (root / "dvc.yaml").write_text("stages: {}\n")
    generate(tiny_params, out_dir=root / tiny_params.episodes.out_dir, workers=1, progress=False)
    out = root / "reports" / "07_curiosity.ipynb"
    out.parent.mkdir(parents=True)
    papermill.execute_notebook(
        str(NOTEBOOK),
        str(out),
        parameters={"params_path": "params.yaml", "reports_dir": "reports"},
        kernel_name="python3",
        cwd=str(root),
        progress_bar=False,
    )
    metrics = json.loads((root / "reports" / "metrics" / "curiosity.json").read_text())
    assert "full_data_accuracy" in metrics
    assert set(metrics["budget_within_1pt"]) == {"curiosity", "random"}
    assert metrics["live"]["as_recorded"] is True
    assert (root / "reports" / "figures" / "curiosity_curves.png").stat().st_size > 5_000
    cell = json.loads(out.read_text())["cells"][-1]
    (text,) = [
        "".join(o["data"]["text/markdown"])
        for o in cell["outputs"]
        if "text/markdown" in o.get("data", {})
    ]
    assert text.startswith("| id | claim (paper) | paper | here | verdict |")
    assert "| C25 |" in text and "**" in text  # the ledger's rows for section 07


def test_the_budget_tables_come_from_the_metrics():
    import pandas as pd

    from traversa.reporting import curiosity_verdict

    config = {
        "bootstrap": 20,
        "band": 1.0,
        "full_data_accuracy": 0.948,
        "budget_within_1pt": {"curiosity": 200, "random": 600},
        "interactions": {"mean": 261.0},
        "final_accuracy": {"mean": 0.945},
        "random_at_same_interactions": 0.93,
        "per_action": {
            "forward": {
                "full_data_accuracy": 0.95,
                "budget_within_1pt": {"curiosity": 100, "random": None},
                "interactions": 250,
            }
        },
    }
    metrics = {"configs": [config], "headline": {"bootstrap": 20, "band": 1.0}}
    row = curiosity_verdict.budgets_table(metrics).iloc[0]
    assert row["full data %"] == 94.8 and row["curiosity budget"] == 200
    per_action = curiosity_verdict.headline_budgets_by_action(metrics)
    assert per_action.loc["forward", "curiosity budget"] == 100
    lines = pd.DataFrame(
        {
            "learner": ["random", "curiosity"],
            "band": [None, 1.0],
            "bootstrap": [20, 20],
            "budget": [50, 50],
            "mean": [0.9, 0.92],
            "std": [0.01, 0.02],
        }
    )
    view = curiosity_verdict.curves_view(lines)
    assert view.loc[50, (20, "random")] == "90.0 ± 1.0"
    assert view.loc[50, (20, "band 1.0")] == "92.0 ± 2.0"


def test_live_metrics_say_whether_every_action_replayed_as_recorded():
    import pandas as pd

    view = pd.DataFrame({"action": ["forward", "left_20"], "as_recorded": [True, True]})
    live = curiosity.live_metrics(np.array([4, 9, 2]), np.int64(57), view, 12.345)
    assert live == {"scenes": 3, "interactions": 57, "as_recorded": True, "seconds": 12.3}
    assert all(type(v) in (int, bool, float) for v in live.values())  # JSON-ready
    view.loc[1, "as_recorded"] = False
    assert curiosity.live_metrics([4], 1, view, 0.0)["as_recorded"] is False
