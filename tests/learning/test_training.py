"""The learning protocol: planted features are found, the test split never leaks, edge cases."""

import dataclasses

import numpy as np
import pandas as pd
import pytest
from sklearn.svm import SVC

from tests.conftest import PARAMS_YAML, committed_params
from traversa.config import ConfigError, load_params
from traversa.learning.models import AffordanceModel, ConstantModel
from traversa.learning.protocol_files import PROTOCOL_FILES, save_protocol
from traversa.learning.studies import ablation, learning_curve, split_spread
from traversa.learning.training import (
    Split,
    confusion,
    fit_min_max,
    linear_gram,
    run_protocol,
    split_indices,
)

N_ACTIONS = 7
NAMES = [f"action_{a}" for a in range(N_ACTIONS)]
PLANTED = [3 + 17 * a for a in range(N_ACTIONS)]
SMALL = dataclasses.replace(
    committed_params().learning,
    n_test=100,
    n_relief=150,
    candidate_counts=(1, 2, 5, 10, 20, 50),
    spread_seeds=(1, 2),
    curve_sizes=(40, 100, 300),
)


def planted_data(n=400, n_features=2000, noise=0.05, seed=0):
    """Uniform features; action a is afforded when its planted column exceeds 0.5, with a
    share ``noise`` of labels flipped."""
    rng = np.random.default_rng(seed)
    X = rng.random((n, n_features), dtype=np.float32)
    Y = np.zeros((n, N_ACTIONS), dtype=bool)
    for a, column in enumerate(PLANTED):
        Y[:, a] = (X[:, column] > 0.5) ^ (rng.random(n) < noise)
    return X, Y


@pytest.fixture(scope="module")
def data():
    return planted_data()


@pytest.fixture(scope="module")
def result(data):
    X, Y = data
    return run_protocol(X, Y, NAMES, SMALL, seed=0)


def test_split_is_a_seeded_partition():
    relief, select, test = split_indices(3000, 5)
    assert (relief.size, select.size, test.size) == (1000, 1000, 1000)
    assert np.array_equal(np.sort(np.concatenate([relief, select, test])), np.arange(3000))
    again = split_indices(3000, np.random.default_rng(5))
    assert all(np.array_equal(a, b) for a, b in zip((relief, select, test), again, strict=True))
    assert not np.array_equal(split_indices(3000, 6).test, test)
    with pytest.raises(ValueError, match="cannot split"):
        split_indices(2000, 0)


def test_planted_features_are_selected_first_and_beat_chance(result):
    for a, action in enumerate(result.actions):
        assert isinstance(action.model, AffordanceModel)
        assert action.selected[0] == PLANTED[a]
        assert np.argmax(result.weights[a]) == PLANTED[a]
        # The planted column alone is the best rule: the search keeps very few features.
        assert action.n_selected <= 5
        assert action.test_accuracy > 0.85
        assert sum(action.confusion) == SMALL.n_test
        tn, fp, fn, tp = action.confusion
        assert action.test_accuracy == pytest.approx((tn + tp) / SMALL.n_test)


def test_threshold_is_the_weight_of_the_last_kept_feature(result):
    for a, action in enumerate(result.actions):
        w = result.weights[a]
        assert action.threshold == w[action.selected[-1]]
        assert np.sum(w >= action.threshold) == action.n_selected  # no ties in weights here
        best = action.search_accuracy.max()
        first_best = action.candidate_counts[np.argmax(action.search_accuracy)]
        assert action.n_selected == first_best  # ties go to fewer features
        assert (
            action.search_accuracy[list(action.candidate_counts).index(action.n_selected)] == best
        )


def test_protocol_is_deterministic(data, result):
    X, Y = data
    again = run_protocol(X, Y, NAMES, SMALL, seed=0)
    assert np.array_equal(again.weights, result.weights)
    for a, b in zip(again.actions, result.actions, strict=True):
        assert np.array_equal(a.selected, b.selected)
        assert np.array_equal(a.search_accuracy, b.search_accuracy)
        assert np.array_equal(a.model.weights, b.model.weights)
        assert a.model.intercept == b.model.intercept


@pytest.mark.parametrize("threads", [1, 3])
def test_protocol_gives_the_same_bits_on_any_number_of_threads(data, result, threads):
    """The actions' searches and fits run on a thread each; their order and sums do not
    depend on how many threads there are."""
    from unittest import mock

    from traversa.learning import training

    X, Y = data
    with mock.patch.object(training, "n_threads", lambda n_jobs: threads):
        again = run_protocol(X, Y, NAMES, SMALL, seed=0)
    for a, b in zip(again.actions, result.actions, strict=True):
        assert a.name == b.name
        assert np.array_equal(a.search_accuracy, b.search_accuracy)
        assert np.array_equal(a.model.weights, b.model.weights)
        assert a.model.intercept == b.model.intercept
        assert np.array_equal(a.test_afforded, b.test_afforded)


def test_test_part_never_influences_any_choice(data, result):
    """Leak detector: scramble the test rows' labels and features; every choice is unchanged."""
    X, Y = data
    test = result.split.test
    rng = np.random.default_rng(99)
    X_leak, Y_leak = X.copy(), Y.copy()
    Y_leak[test] = rng.random((test.size, N_ACTIONS)) < 0.5
    X_leak[test] = rng.random((test.size, X.shape[1]), dtype=np.float32) * 10 - 3
    leaked = run_protocol(X_leak, Y_leak, NAMES, SMALL, seed=0)
    assert np.array_equal(leaked.weights, result.weights)
    accuracy_changed = False
    for a, b in zip(leaked.actions, result.actions, strict=True):
        assert np.array_equal(a.selected, b.selected)
        assert a.threshold == b.threshold
        assert np.array_equal(a.search_accuracy, b.search_accuracy)
        assert np.array_equal(a.model.weights, b.model.weights)
        assert np.array_equal(a.model.scaler_min, b.model.scaler_min)
        assert a.model.intercept == b.model.intercept
        accuracy_changed |= a.test_accuracy != b.test_accuracy
    assert accuracy_changed


def test_one_class_training_gives_a_constant_model(data):
    X, Y = data
    Y = Y.copy()
    Y[:, 0] = True  # action 0 always afforded
    Y[:, 1] = False  # action 1 never
    result = run_protocol(X, Y, NAMES, SMALL, seed=0)
    for a, expected in ((0, True), (1, False)):
        action = result.actions[a]
        assert isinstance(action.model, ConstantModel)
        assert action.model.constant is expected
        assert action.n_selected == 0 and np.isnan(action.threshold)
        assert np.all(action.model.afforded(X[:10]) == expected)
        assert np.all(action.test_afforded == expected)
        assert action.test_accuracy == 1.0
        assert np.all(result.weights[a] == 0)
    # The other actions are unaffected by their neighbours' degenerate labels.
    assert result.actions[2].selected[0] == PLANTED[2]


def test_precomputed_linear_kernel_gives_the_same_svm_as_the_linear_kernel():
    rng = np.random.default_rng(3)
    X = rng.random((300, 40))
    y = X[:, :5].sum(axis=1) + rng.normal(0, 0.3, 300) > 2.5
    X_new = rng.random((200, 40))
    linear = SVC(kernel="linear", C=1.0).fit(X, y)
    pre = SVC(kernel="precomputed", C=1.0).fit(linear_gram(X), y)
    assert np.array_equal(linear.support_, pre.support_)
    assert np.array_equal(linear.predict(X_new), pre.predict(linear_gram(X_new, X)))
    np.testing.assert_allclose(
        linear.decision_function(X_new), pre.decision_function(linear_gram(X_new, X)), atol=1e-9
    )


def test_min_max_scaling_maps_to_unit_range_and_survives_constant_columns():
    X = np.array([[1.0, 5.0, -2.0], [3.0, 5.0, 2.0], [2.0, 5.0, 0.0]])
    minimum, spread = fit_min_max(X)
    np.testing.assert_array_equal(minimum, [1.0, 5.0, -2.0])
    np.testing.assert_array_equal(spread, [2.0, 1.0, 4.0])
    scaled = (X - minimum) / spread
    assert scaled.min() == 0 and scaled.max() == 1
    np.testing.assert_array_equal(scaled[:, 1], 0.0)


def test_protocol_survives_constant_feature_columns(data):
    X, Y = data
    X = X.copy()
    X[:, 1000:1400] = 0.25  # away from the planted columns
    result = run_protocol(X, Y, NAMES, SMALL, seed=0)
    for a, action in enumerate(result.actions):
        assert action.selected[0] == PLANTED[a]
        assert np.all(np.isfinite(action.model.weights))


def test_confusion_counts_afforded_as_positive():
    y_true = np.array([True, True, False, False, True])
    y_pred = np.array([True, False, True, False, True])
    assert confusion(y_true, y_pred) == (1, 1, 1, 2)


def test_a_saved_protocol_holds_no_times_so_a_rerun_writes_the_same_bytes(data, result, tmp_path):
    """DVC keeps the stages after a re-run learning stage only if its files hash the same:
    the times go to ``timings()`` (the CLI's --timings), never beside the models."""
    X, Y = data
    again = run_protocol(X, Y, NAMES, SMALL, seed=0)
    save_protocol(result, tmp_path / "first")
    save_protocol(again, tmp_path / "again")
    for name in PROTOCOL_FILES:
        assert (tmp_path / "first" / name).read_bytes() == (tmp_path / "again" / name).read_bytes()
    summary = pd.read_csv(tmp_path / "first" / "protocol_summary.csv")
    assert not [c for c in summary.columns if c.endswith("_s")]
    timings = result.timings()
    assert list(timings["actions"]) == NAMES
    assert 0 < timings["relieff_s"] <= timings["total_s"]


def test_what_learning_writes_is_the_same_bytes_when_a_kernel_sums_in_another_order(
    data, result, tmp_path, monkeypatch
):
    """Another CPU's BLAS sums ReliefF's pair differences and the SVMs' Gram matrices in
    another order: the weights and thresholds differ in their last bit. Stored at
    ``models.STORED_DIGITS`` digits, the files are the same bytes."""
    from traversa.learning import models, training

    X, Y = data
    exact_weights, exact_gram = training.relieff_weights_from_distances, training.linear_gram

    def last_bit_up(function):
        return lambda *a, **k: np.nextafter(function(*a, **k), np.inf)

    monkeypatch.setattr(training, "relieff_weights_from_distances", last_bit_up(exact_weights))
    monkeypatch.setattr(training, "linear_gram", last_bit_up(exact_gram))
    other = run_protocol(X, Y, NAMES, SMALL, seed=0)
    assert not np.array_equal(other.weights, result.weights)  # the kernels did differ
    for name, run in (("first", result), ("other", other)):
        save_protocol(run, tmp_path / name)
        models.save_models(tmp_path / name / "models.json", run.model_set([0.0] * len(NAMES)))
    for name in (*PROTOCOL_FILES, "models.json"):
        assert (tmp_path / "first" / name).read_bytes() == (tmp_path / "other" / name).read_bytes()


def test_summary_and_curves_have_a_row_per_action_and_candidate(result):
    summary = result.summary()
    assert summary["action"].tolist() == NAMES
    np.testing.assert_allclose(summary["share_selected"], summary["n_selected"] / 2000)
    curves = result.search_curves()
    assert len(curves) == N_ACTIONS * len(SMALL.candidate_counts)
    assert curves.groupby("action")["threshold"].is_monotonic_decreasing.all()


def test_split_spread_reports_mean_and_std_over_seeds(data):
    X, Y = data
    spread = split_spread(X, Y, NAMES, SMALL)
    assert len(spread.runs) == 2 * N_ACTIONS
    row = spread.summary.set_index("action").loc[NAMES[0]]
    accuracies = spread.runs.query("action == @NAMES[0]")["test_accuracy"]
    assert row["accuracy_mean"] == pytest.approx(accuracies.mean())
    assert row["accuracy_std"] == pytest.approx(accuracies.std(ddof=1))
    assert row["n_seeds"] == 2


def test_learning_curve_largest_size_is_the_main_run(data, result):
    X, Y = data
    curve = learning_curve(X, Y, NAMES, SMALL, sizes=(40, 300), seed=0)
    assert sorted(curve["size"].unique()) == [40, 300]
    full = curve[curve["size"] == 300].set_index("action")["test_accuracy"]
    assert full.tolist() == [a.test_accuracy for a in result.actions]
    with pytest.raises(ValueError, match="needs"):
        learning_curve(X, Y, NAMES, SMALL, sizes=(1000,), seed=0)
    reused = learning_curve(X, Y, NAMES, SMALL, sizes=(40, 300), seed=0, protocol=result)
    pd.testing.assert_frame_equal(curve.drop(columns="seconds"), reused.drop(columns="seconds"))
    assert (reused[reused["size"] == 300]["seconds"] == result.total_s).all()
    with pytest.raises(ValueError, match="another split"):
        learning_curve(X, Y, NAMES, SMALL, sizes=(300,), seed=1, protocol=result)


def test_ablation_compares_feature_sets_and_classifiers(data, result):
    X, Y = data
    # Planted columns 3 + 17a: give them the kind "min" and every other column a shape kind.
    kinds = np.full(X.shape[1], "phi", dtype=object)
    kinds[1::2] = "theta"
    kinds[PLANTED] = "min"
    table = ablation(X, Y, NAMES, SMALL, 0, kinds, protocol=result)
    accuracy = table.pivot_table(
        index="action", columns=["features", "classifier"], values="test_accuracy"
    )
    assert len(table) == N_ACTIONS * 7
    selected = accuracy[("relieff_selected", "linear_svc")]
    assert selected.tolist() == [a.test_accuracy for a in result.actions]
    # Only the distance features hold signal; 2000 noise columns drown it for 250 episodes.
    assert (accuracy[("distance_only", "linear_svc")] > 0.85).all()
    assert (accuracy[("shape_only", "linear_svc")] < 0.75).all()
    assert (selected > accuracy[("all_features", "linear_svc")]).all()
    n_used = table.drop_duplicates("features").set_index("features")["n_features"]
    assert n_used["distance_only"] == N_ACTIONS and n_used["all_features"] == 2000
    with pytest.raises(ValueError, match="another split"):
        ablation(X, Y, NAMES, SMALL, 1, kinds, protocol=result)


def test_all_features_precomputed_gram_equals_a_direct_linear_svc(data):
    """The ablation's block-built Gram matrix is the linear kernel of the scaled features."""
    X, Y = data
    X = X[:, :300]
    kinds = np.array(["min", "phi", "theta"] * 100)
    small = dataclasses.replace(SMALL, candidate_counts=(1, 2))
    protocol = run_protocol(X, Y, NAMES, small, seed=0)
    table = ablation(X, Y, NAMES, small, 0, kinds, protocol=protocol, classifiers=())
    split = protocol.split
    minimum, spread = fit_min_max(X[split.train])
    scaled = (X.astype(np.float64) - minimum) / spread
    svm = SVC(kernel="linear", C=1.0).fit(scaled[split.train], Y[split.train, 0])
    expected = np.mean(svm.predict(scaled[split.test]) == Y[split.test, 0])
    row = table.query("action == @NAMES[0] and features == 'all_features'")
    assert row["test_accuracy"].item() == expected


def test_inputs_are_checked(data):
    X, Y = data
    with pytest.raises(ValueError, match="action names"):
        run_protocol(X, Y, NAMES[:3], SMALL, seed=0)
    with pytest.raises(ValueError, match="labels must be"):
        run_protocol(X, Y[:10], NAMES, SMALL, seed=0)


def test_split_keeps_its_parts_named():
    split = Split(np.arange(3), np.arange(3, 5), np.arange(5, 9))
    assert np.array_equal(split.train, np.arange(5))


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ({"candidate_counts": [10, 5]}, "learning.candidate_counts: must be strictly increasing"),
        ({"svm_c": 0}, "learning.svm_c: must be > 0"),
        ({"spread_seeds": [1]}, "learning.spread_seeds: needs at least two seeds"),
        ({"relieff_neighbors": 0}, "learning.relieff_neighbors: must be >= 1"),
    ],
)
def test_bad_learning_params_name_the_field(section, message):
    with pytest.raises(ConfigError, match=message):
        load_params(PARAMS_YAML, overlay={"learning": section})
