"""The "cannot tell" rule: an answer only where the known features decide it."""

import numpy as np
import pytest

from traversa.learning import known
from traversa.learning.models import AffordanceModel, ConstantModel, ModelSet

PER_GRID = 39


def model(weights, intercept, grids=None) -> AffordanceModel:
    """A linear model on one feature of each of ``grids`` (default: one grid each)."""
    w = np.asarray(weights, dtype=np.float64)
    grids = np.arange(len(w)) if grids is None else np.asarray(grids)
    indices = grids * PER_GRID + np.arange(len(w)) % PER_GRID
    return AffordanceModel(
        "forward", 0.0, indices, np.zeros(len(w)), np.full(len(w), 2.0), w, intercept
    )


def test_with_everything_known_the_answer_is_the_models_own_decision_bit_for_bit():
    m = model([1.0, -2.0, 0.5], 0.1)
    x = np.array([0.3, 0.7, 1.9], dtype=np.float32)
    a = known.answer(m, x, PER_GRID)
    assert a.decision == m.decision(x) and a.bounds == (a.decision, a.decision)
    assert a.afforded is (m.decision(x) > 0) and a.known_share == 1.0
    assert known.cautious_decision(m, x, PER_GRID) == m.decision(x)


def test_an_unknown_feature_that_cannot_tip_the_decision_leaves_the_answer():
    m = model([1.0, 1.0, 0.1], 1.0)  # the third feature moves the decision by at most 0.1
    a = known.answer(m, np.array([1.0, 1.0, np.nan]), PER_GRID)
    assert a.afforded is True and a.decision is None
    assert a.bounds == pytest.approx((2.0, 2.1)) and a.known_share == pytest.approx(2 / 3)
    blocked = known.answer(model([-1.0, -1.0, 0.1], -0.5), np.array([1.0, 1.0, np.nan]), PER_GRID)
    assert blocked.afforded is False and blocked.bounds == pytest.approx((-1.5, -1.4))


def test_an_unknown_feature_that_could_tip_it_gives_cannot_tell():
    m = model([1.0, 1.0, -3.0], 0.0)
    a = known.answer(m, np.array([0.2, 0.2, np.nan]), PER_GRID)
    assert a.afforded is None and a.bounds == pytest.approx((0.2 - 3.0, 0.2))
    # The controller acts on the lower bound: not afforded.
    assert known.cautious_decision(m, np.array([0.2, 0.2, np.nan]), PER_GRID) == pytest.approx(-2.8)


def test_too_little_known_is_cannot_tell_whatever_the_weights():
    m = model([0.0, 0.0, 0.0, 1.0], 5.0)  # afforded whatever it sees
    x = np.array([np.nan, np.nan, np.nan, 0.0])
    a = known.answer(m, x, PER_GRID)
    assert a.known_share == 0.25 < known.KNOWN_SHARE_MIN
    assert a.afforded is None and np.isnan(a.bounds).all()
    assert np.isnan(known.cautious_decision(m, x, PER_GRID))
    assert a.to_dict()["decision_bounds"] == [None, None]


def test_the_known_share_counts_grids_not_features():
    m = model([1.0, 1.0, 1.0, 1.0], 0.0, grids=[3, 3, 3, 8])
    assert known.known_share(m, np.array([np.nan, np.nan, np.nan, 1.0]), PER_GRID) == 0.5
    assert known.known_share(m, np.array([1.0, 1.0, 1.0, np.nan]), PER_GRID) == 0.5


def test_answers_of_a_model_set():
    models = ModelSet((model([1.0], -0.5), ConstantModel("left_20", 20.0, False)), 900 * PER_GRID)
    x = np.zeros(900 * PER_GRID)
    x[0] = 2.0  # scaled: 1.0
    got = known.answers(models, x, PER_GRID)
    assert [a.afforded for a in got] == [True, False]
    with pytest.raises(ValueError, match="feature vector of shape"):
        known.answers(models, x[:10], PER_GRID)
