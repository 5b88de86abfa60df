"""ReliefF: planted signals rank first, weights equal skrebate's, sklearn conventions hold."""

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.feature_selection import f_classif
from sklearn.utils.estimator_checks import parametrize_with_checks

from traversa.learning.relieff import (
    ReliefF,
    pairwise_manhattan,
    range_normalize,
    relieff_weights,
    relieff_weights_from_distances,
)


def _planted(n_samples=200, n_features=50, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.random((n_samples, n_features))
    return X, rng


def test_planted_threshold_feature_ranks_first():
    X, _ = _planted()
    y = (X[:, 7] > 0.5).astype(int)
    weights = ReliefF().fit(X, y).feature_importances_
    assert np.argmax(weights) == 7
    assert weights[7] > 5 * np.delete(weights, 7).max()


def test_xor_pair_ranks_top_two_where_a_univariate_filter_fails():
    X, _ = _planted()
    y = ((X[:, 3] > 0.5) ^ (X[:, 11] > 0.5)).astype(int)
    weights = ReliefF().fit(X, y).feature_importances_
    assert set(np.argsort(-weights)[:2]) == {3, 11}
    # Each XOR feature alone says nothing about y: an F-test cannot find the pair.
    f_scores, _ = f_classif(X, y)
    assert not set(np.argsort(-f_scores)[:2]) & {3, 11}


def test_hand_computed_weight():
    # Normalized x = [0, .25, .75, 1]; k=1 hit/miss diffs: (.25,.75) (.25,.5) (.25,.5) (.25,.75).
    X = np.array([[0.0], [1.0], [3.0], [4.0]])
    y = np.array([0, 0, 1, 1])
    weights = ReliefF(n_neighbors=1).fit(X, y).feature_importances_
    assert weights == pytest.approx([(0.5 + 0.25 + 0.25 + 0.5) / 4], abs=1e-15)


def test_constant_feature_gets_zero_weight():
    X, _ = _planted(60, 5)
    X[:, 2] = 3.0
    y = (X[:, 0] > 0.5).astype(int)
    assert ReliefF().fit(X, y).feature_importances_[2] == 0.0


@pytest.mark.parametrize(("n_classes", "n_neighbors"), [(2, 10), (2, 3), (3, 10), (4, 5)], ids=str)
def test_agrees_with_skrebate(n_classes, n_neighbors):
    skrebate = pytest.importorskip("skrebate")
    rng = np.random.default_rng(n_classes * 100 + n_neighbors)
    X = rng.standard_normal((80, 15))
    y = rng.integers(0, n_classes, 80)
    X[:, 4] += y  # some signal, so the weights are not all noise
    # Every class must have more than k members: otherwise skrebate counts the instance
    # itself as one of its own hits (see ReliefF's docstring).
    assert np.bincount(y).min() > n_neighbors
    reference = skrebate.ReliefF(
        n_neighbors=n_neighbors, n_features_to_select=3, categorical_features=[]
    ).fit(X.copy(), y)
    ours = ReliefF(n_neighbors=n_neighbors).fit(X, y)
    np.testing.assert_allclose(
        ours.feature_importances_, reference.feature_importances_, atol=1e-10
    )


def test_shared_distances_equal_separate_fits():
    X, rng = _planted(120, 30)
    Y = np.column_stack(
        [
            (X[:, 1] > 0.5).astype(int),
            (X[:, 2] + X[:, 5] > 1.0).astype(int),
            rng.integers(0, 3, 120),
        ]
    )
    together = relieff_weights(X, Y)
    assert together.shape == (3, 30)
    X_norm = range_normalize(X)
    distances = pairwise_manhattan(X_norm)
    for j in range(Y.shape[1]):
        alone = ReliefF().fit(X, Y[:, j]).feature_importances_
        via_fit = ReliefF().fit(X, Y[:, j], distances=distances).feature_importances_
        via_function = relieff_weights_from_distances(X_norm, distances, Y[:, j])
        np.testing.assert_allclose(together[j], alone, rtol=0, atol=1e-14)
        np.testing.assert_array_equal(via_fit, alone)
        np.testing.assert_array_equal(via_function, alone)


def test_prior_miss_weighting_differs_only_for_unequal_classes():
    X, _ = _planted(120, 8)
    balanced = np.repeat([0, 1, 2], 40)
    skewed = np.repeat([0, 1, 2], [20, 30, 70])
    binary = (X[:, 0] > 0.5).astype(int)
    for y, same in [(binary, True), (balanced, True), (skewed, False)]:
        uniform = ReliefF(miss_weighting="uniform").fit(X, y).feature_importances_
        prior = ReliefF(miss_weighting="prior").fit(X, y).feature_importances_
        assert np.allclose(uniform, prior, rtol=0, atol=1e-15) == same


def test_thread_count_does_not_change_weights():
    X, _ = _planted(100, 700)  # several feature blocks
    y = (X[:, 0] > 0.5).astype(int)
    one = ReliefF(n_jobs=1).fit(X, y).feature_importances_
    two = ReliefF(n_jobs=2).fit(X, y).feature_importances_
    np.testing.assert_array_equal(one, two)


def test_params_unchanged_clone_and_refit_identical():
    X, _ = _planted(100, 20)
    y = (X[:, 0] > 0.5).astype(int)
    selector = ReliefF(n_neighbors=7, n_features_to_select=0.25)
    params = selector.get_params()
    first = selector.fit(X, y).feature_importances_.copy()
    assert selector.get_params() == params
    np.testing.assert_array_equal(selector.fit(X, y).feature_importances_, first)
    np.testing.assert_array_equal(clone(selector).fit(X, y).feature_importances_, first)
    assert first.shape == (20,)
    assert selector.n_features_in_ == 20
    assert selector.transform(X).shape == (100, 5)


def test_selection_rules():
    X, _ = _planted(150, 20)
    y = (X[:, 3] + X[:, 9] > 1.0).astype(int)
    weights = ReliefF().fit(X, y).feature_importances_
    top2 = set(np.argsort(-weights)[:2])
    assert top2 == {3, 9}
    assert set(np.flatnonzero(ReliefF(n_features_to_select=2).fit(X, y).get_support())) == top2
    cut = np.sort(weights)[-4]  # strictly above: keeps 3
    assert ReliefF(threshold=cut).fit(X, y).get_support().sum() == 3
    both = ReliefF(threshold=cut, n_features_to_select=2).fit(X, y).get_support()
    assert set(np.flatnonzero(both)) == top2
    np.testing.assert_array_equal(ReliefF().fit(X, y).get_support(), weights > 0)


def test_sampled_reference_instances_use_random_state():
    X, _ = _planted(120, 10)
    y = (X[:, 0] > 0.5).astype(int)
    a = ReliefF(n_instances=40, random_state=0).fit(X, y).feature_importances_
    b = ReliefF(n_instances=40, random_state=0).fit(X, y).feature_importances_
    c = ReliefF(n_instances=40, random_state=1).fit(X, y).feature_importances_
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.argmax(a) == 0
    # m >= n means all instances, whatever the seed.
    full = ReliefF().fit(X, y).feature_importances_
    np.testing.assert_array_equal(ReliefF(n_instances=500).fit(X, y).feature_importances_, full)


@pytest.mark.parametrize(
    ("X", "y", "message"),
    [
        (np.array([[0.0, np.nan], [1.0, 2.0], [2.0, 1.0]]), [0, 1, 0], "NaN"),
        (np.arange(6.0), [0, 1] * 3, "2D array"),
        (np.ones((4, 2)), [0, 1, 0], "inconsistent numbers of samples"),
        (np.random.default_rng(0).random((5, 2)), [1] * 5, "1 class"),
        (np.random.default_rng(0).random((5, 2)), [0.1, 0.2, 0.3, 0.4, 0.5], "continuous"),
    ],
    ids=["nan", "1d", "mismatched", "single-class", "continuous-target"],
)
def test_bad_input_raises_value_error(X, y, message):
    with pytest.raises(ValueError, match=message):
        ReliefF().fit(X, y)


def test_bad_parameters_and_distances_raise():
    X, _ = _planted(20, 4)
    y = (X[:, 0] > 0.5).astype(int)
    with pytest.raises(ValueError, match="n_neighbors"):
        ReliefF(n_neighbors=0).fit(X, y)
    with pytest.raises(ValueError, match="n_features_to_select"):
        ReliefF(n_features_to_select=1.5).fit(X, y)
    with pytest.raises(ValueError, match="distances must be"):
        ReliefF().fit(X, y, distances=np.zeros((3, 3)))


@parametrize_with_checks([ReliefF()])
def test_sklearn_compatible(estimator, check):
    check(estimator)


def test_the_weight_pass_gives_the_bits_of_numpys_gathers():
    """The compiled pair differences only replace numpy's gather, subtract and abs: the same
    float64 operations, blocks and chunks, so every weight keeps its bits."""
    from traversa.learning.relieff import (
        _WEIGHT_BLOCK_FEATURES,
        _WEIGHT_BLOCK_PAIRS,
        _accumulate,
    )

    rng = np.random.default_rng(3)
    X = rng.random((60, 2 * _WEIGHT_BLOCK_FEATURES + 37))
    first, second = rng.integers(0, 60, size=(2, 3 * _WEIGHT_BLOCK_PAIRS + 11))
    coef = rng.standard_normal((first.size, 3))
    want = np.zeros((3, X.shape[1]))
    for start in range(0, X.shape[1], _WEIGHT_BLOCK_FEATURES):
        block = np.ascontiguousarray(X[:, start : start + _WEIGHT_BLOCK_FEATURES])
        total = np.zeros((3, block.shape[1]))
        for p0 in range(0, first.size, _WEIGHT_BLOCK_PAIRS):
            pairs = slice(p0, p0 + _WEIGHT_BLOCK_PAIRS)
            total += coef.T[:, pairs] @ np.abs(block[first[pairs]] - block[second[pairs]])
        want[:, start : start + block.shape[1]] = total
    for n_jobs in (1, 2):
        np.testing.assert_array_equal(_accumulate(X, first, second, coef, n_jobs), want)
