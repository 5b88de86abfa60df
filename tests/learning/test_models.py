"""Saved models: JSON round trip keeps every decision; bad files are one-line ModelErrors."""

import dataclasses
import json

import numpy as np
import pytest
from sklearn.svm import SVC

from tests.conftest import committed_params
from traversa.learning.models import FORMAT_VERSION as MODEL_FORMAT_VERSION
from traversa.learning.models import (
    AffordanceModel,
    ConstantModel,
    ModelError,
    load_models,
    params_fingerprint,
    save_models,
)
from traversa.learning.training import fit_min_max, run_protocol

NAMES = ["forward", "left_20", "right_20"]
HEADINGS = [0.0, 20.0, -20.0]
PARAMS = dataclasses.replace(
    committed_params().learning, n_test=100, n_relief=150, candidate_counts=(1, 3, 10, 30)
)


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(1)
    X = rng.random((400, 500), dtype=np.float32)
    Y = np.stack(
        [
            X[:, 10] + X[:, 11] > 1.0,
            X[:, 200] > 0.4,
            np.ones(400, dtype=bool),  # one class: a ConstantModel
        ],
        axis=1,
    )
    return X, Y


@pytest.fixture(scope="module")
def model_set(data):
    X, Y = data
    result = run_protocol(X, Y, NAMES, PARAMS, seed=0)
    return result.model_set(HEADINGS, fingerprint="abc123"), result


def test_round_trip_gives_identical_decisions(tmp_path, data, model_set):
    X, _ = data
    models, _ = model_set
    path = tmp_path / "models" / "affordances.json"
    save_models(path, models)
    loaded = load_models(path)
    assert loaded.names == NAMES and loaded.n_features == 500 and loaded.fingerprint == "abc123"
    assert [m.heading_deg for m in loaded.models] == HEADINGS
    assert isinstance(loaded["right_20"], ConstantModel)
    np.testing.assert_array_equal(loaded.decisions(X), models.decisions(X))
    for original, again in zip(models.models, loaded.models, strict=True):
        np.testing.assert_array_equal(original.feature_indices, again.feature_indices)
    assert list(tmp_path.joinpath("models").iterdir()) == [path]  # no temp file left behind


def test_saved_decision_equals_libsvm_decision_function(data, model_set):
    X, Y = data
    models, result = model_set
    train, test = result.split.train, result.split.test
    for a, model in enumerate(models.models[:2]):
        assert isinstance(model, AffordanceModel)
        cols = model.feature_indices
        minimum, spread = fit_min_max(X[np.ix_(train, cols)])
        X_train = (X[np.ix_(train, cols)].astype(np.float64) - minimum) / spread
        X_test = (X[np.ix_(test, cols)].astype(np.float64) - minimum) / spread
        svm = SVC(kernel="linear", C=1.0).fit(X_train, Y[train, a])
        np.testing.assert_allclose(
            model.decision(X[np.ix_(test, cols)]), svm.decision_function(X_test), atol=1e-9
        )
        assert np.array_equal(model.afforded(X[np.ix_(test, cols)]), svm.predict(X_test))


def test_predict_on_a_full_feature_vector(data, model_set):
    X, _ = data
    models, _ = model_set
    out = models.predict(X[0])
    assert list(out) == NAMES
    for name, (afforded, value) in out.items():
        model = models[name]
        assert value == pytest.approx(model.decision(X[0, model.feature_indices]))
        assert afforded == (value > 0)
    assert out["right_20"] == (True, 1.0)
    assert set(models.feature_indices) == set(models["forward"].feature_indices) | set(
        models["left_20"].feature_indices
    )
    with pytest.raises(ValueError, match="shape"):
        models.predict(X[0, :10])
    with pytest.raises(ValueError, match="expects"):
        models["forward"].decision(X[0])


def test_missing_file_is_one_line(tmp_path):
    with pytest.raises(
        ModelError, match=r"nope\.json: cannot read \(.+\); run the learning"
    ) as info:
        load_models(tmp_path / "nope.json")
    assert "\n" not in str(info.value)


def _saved(tmp_path, model_set) -> tuple:
    path = tmp_path / "m.json"
    save_models(path, model_set[0])
    return path, json.loads(path.read_text())


@pytest.mark.parametrize(
    ("corrupt", "message"),
    [
        (lambda d: d.update(format_version=MODEL_FORMAT_VERSION + 1), "format version"),
        (lambda d: d.update(format="other"), "not a traversa model file"),
        (lambda d: d["actions"][0]["weights"].pop(), "feature indices but"),
        (lambda d: d["actions"][0]["feature_indices"].__setitem__(0, 10**6), "outside"),
        (lambda d: d["actions"][0].update(kind="tree"), "unknown kind"),
        (lambda d: d["actions"][0].pop("intercept"), "intercept"),
        (lambda d: d["actions"][0]["scaler_range"].__setitem__(0, 0.0), "scaler_range"),
        (lambda d: d["actions"][2].update(constant="yes"), "'constant'"),
        (lambda d: d.update(actions=[]), "'actions' missing or empty"),
        (lambda d: d.update(n_features="many"), "n_features"),
    ],
)
def test_corrupt_model_files_are_one_line_errors(tmp_path, model_set, corrupt, message):
    path, document = _saved(tmp_path, model_set)
    corrupt(document)
    path.write_text(json.dumps(document))
    with pytest.raises(ModelError, match=message) as info:
        load_models(path)
    assert "\n" not in str(info.value)
    assert str(path) in str(info.value)


def test_truncated_file_is_one_line(tmp_path, model_set):
    path, _ = _saved(tmp_path, model_set)
    path.write_text(path.read_text()[:200])
    with pytest.raises(ModelError, match="not valid JSON") as info:
        load_models(path)
    assert "\n" not in str(info.value)


def test_fingerprint_is_checked_when_params_are_given(model_file, params):
    path = model_file  # one model per action of params, with their fingerprint
    assert load_models(path, params).fingerprint == params_fingerprint(params)
    learning = dataclasses.replace(params.learning, svm_c=params.learning.svm_c * 2)
    other = dataclasses.replace(params, learning=learning)
    assert params_fingerprint(other) != params_fingerprint(params)
    with pytest.raises(ModelError, match="other parameters"):
        load_models(path, other)
