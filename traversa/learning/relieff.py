"""ReliefF feature weights (Kononenko 1994) as a scikit-learn feature selector.

Vectorized and exact to skrebate 0.8.4's ReliefF on continuous features; the pairwise
distances can be computed once and shared by several label vectors (the paper's seven actions).
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from numbers import Integral, Real

import numpy as np
from scipy.spatial.distance import pdist, squareform
from sklearn.base import BaseEstimator
from sklearn.feature_selection import SelectorMixin
from sklearn.utils import check_random_state
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_array, check_is_fitted, validate_data

from traversa import blas
from traversa.blas import numba  # with a cache folder it can write

__all__ = [
    "ReliefF",
    "pairwise_manhattan",
    "range_normalize",
    "relieff_weights",
    "relieff_weights_from_distances",
]

MISS_WEIGHTINGS = ("uniform", "prior")

# Block sizes keep each thread's working set in its L2 cache (4 MB here): a feature block of
# the distance pass is 1000 x 1024 float64 = 8 MB streamed once per pair row by pdist; the
# weight pass gathers pair rows of a 1000 x 256 block (2 MB) into two 256 x 256 buffers.
_DISTANCE_BLOCK_FEATURES = 1024
_WEIGHT_BLOCK_FEATURES = 256
_WEIGHT_BLOCK_PAIRS = 256


def n_threads(n_jobs: int | None) -> int:
    """Threads for the GIL-free C loops; None or -1 means every CPU this process may use."""
    available = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    if n_jobs is None or n_jobs == -1:
        return max(1, available or 1)
    if n_jobs < -1:
        return max(1, (available or 1) + 1 + n_jobs)
    return max(1, int(n_jobs))


def range_normalize(X) -> np.ndarray:
    """Return ``(X - min) / (max - min)`` per column, as a new float64 array.

    Relief's diff of a continuous feature is ``|a - b| / (max - min)``; normalizing once makes
    every later diff a plain absolute difference. Constant columns become 0, so they add
    nothing to distances and get weight 0 (skrebate would divide by zero there).
    """
    X = check_array(X, dtype=np.float64, copy=True, order="C")
    col_min = X.min(axis=0)
    col_range = X.max(axis=0) - col_min
    constant = col_range == 0
    col_range[constant] = 1.0
    X -= col_min
    X /= col_range
    X[:, constant] = 0.0
    return X


def pairwise_manhattan(X_norm, *, n_jobs: int | None = -1) -> np.ndarray:
    """Square matrix of city-block distances between the rows of a range-normalized X.

    This is the expensive, label-independent part of ReliefF: compute it once and pass it to
    :func:`relieff_weights_from_distances` or ``ReliefF.fit(..., distances=D)`` for every label
    vector. Feature blocks bound the memory (one 8 MB block per thread plus the n x n result)
    and run in threads, since scipy's ``pdist`` releases the GIL. Block results are summed in
    a fixed order, so the result does not depend on ``n_jobs``. Always float64: ``pdist``
    computes in float64 whatever it is given, and a float32 copy of X would only save memory
    while breaking the 1e-10 agreement with skrebate in the weight pass.
    """
    X_norm = check_array(X_norm, dtype=np.float64, order="C")
    n_samples, n_features = X_norm.shape
    starts = range(0, n_features, _DISTANCE_BLOCK_FEATURES)

    def block_distances(start: int) -> np.ndarray:
        block = np.ascontiguousarray(X_norm[:, start : start + _DISTANCE_BLOCK_FEATURES])
        return pdist(block, metric="cityblock")

    condensed = np.zeros(n_samples * (n_samples - 1) // 2)
    with ThreadPoolExecutor(n_threads(n_jobs)) as pool:
        for block_result in pool.map(block_distances, starts):
            condensed += block_result
    return squareform(condensed, checks=False)


def _neighbour_order(distances: np.ndarray) -> np.ndarray:
    """Other instances of each row, nearest first; ties go to the lower index.

    skrebate uses numpy's default (unstable) argsort, so on exact distance ties the two may
    pick different, equally near neighbours; a stable sort makes ours reproducible.
    """
    masked = np.array(distances, dtype=np.float64, copy=True)
    np.fill_diagonal(masked, np.inf)
    # Self sorts last (every other distance is finite) and is dropped.
    return np.argsort(masked, axis=1, kind="stable")[:, :-1]


def _pair_coefficients(
    order: np.ndarray,
    y_codes: np.ndarray,
    n_neighbors: int,
    miss_weighting: str,
    reference: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Directed (instance, neighbour, coefficient) triples for one label vector.

    The ReliefF weight of feature f is the sum over the triples of
    ``coefficient * |x[instance, f] - x[neighbour, f]|``: hits pull a weight down, misses
    push it up. The coefficients reproduce skrebate's normalization exactly:
    a hit counts -1 / (m h) and a miss of class c counts ``(C-1) m_c / (m M^2)``
    ("uniform", skrebate's choice) or ``P(c) / (1 - P(y_i)) / (m m_c)`` ("prior", Kononenko's
    original ReliefF), where m is the number of reference instances, h the number of hits
    found (k, or fewer when the class is smaller), m_c the misses of class c found and M their
    sum. With two classes the two weightings coincide.
    """
    n_classes = int(y_codes.max()) + 1
    class_prior = np.bincount(y_codes, minlength=n_classes) / y_codes.size
    ordered = order[reference]
    neighbour_class = y_codes[ordered]

    selected = np.zeros(ordered.shape, dtype=bool)
    found = np.zeros((reference.size, n_classes))
    for c in range(n_classes):
        in_class = neighbour_class == c
        rank_in_class = np.cumsum(in_class, axis=1)
        chosen = in_class & (rank_in_class <= n_neighbors)
        selected |= chosen
        found[:, c] = chosen.sum(axis=1)

    rows = np.arange(reference.size)
    hits = found[rows, y_codes[reference]]
    misses = found.copy()
    misses[rows, y_codes[reference]] = 0.0
    total_misses = misses.sum(axis=1)
    m = float(reference.size)

    with np.errstate(divide="ignore", invalid="ignore"):
        hit_coef = np.where(hits > 0, -1.0 / (m * hits), 0.0)
        if miss_weighting == "uniform":
            miss_coef = (n_classes - 1) * misses / (m * total_misses[:, None] ** 2)
        else:
            share = class_prior[None, :] / (1.0 - class_prior[y_codes[reference]])[:, None]
            miss_coef = share / (m * misses)
        miss_coef = np.where(misses > 0, miss_coef, 0.0)

    instance_pos, rank_pos = np.nonzero(selected)
    neighbour_class_sel = neighbour_class[instance_pos, rank_pos]
    is_hit = neighbour_class_sel == y_codes[reference][instance_pos]
    coef = np.where(is_hit, hit_coef[instance_pos], miss_coef[instance_pos, neighbour_class_sel])
    return reference[instance_pos], ordered[instance_pos, rank_pos], coef


@numba.njit(nogil=True, cache=True)
def _pair_differences(block, first, second, out) -> None:
    """``out[p] = |block[first[p]] - block[second[p]]|`` for each pair p, in one pass that
    releases the GIL (numpy's gathers hold it, so threads could not share this work); the
    same float64 subtraction and absolute value, so the same bits."""
    for p in range(first.size):
        i, j = first[p], second[p]
        for f in range(block.shape[1]):
            out[p, f] = abs(block[i, f] - block[j, f])


def _accumulate(
    X_norm: np.ndarray,
    first: np.ndarray,
    second: np.ndarray,
    coef: np.ndarray,
    n_jobs: int | None,
) -> np.ndarray:
    """``coef.T @ |X[first] - X[second]|`` without forming the (n_pairs x n_features) matrix.

    Feature blocks run in threads (``_pair_differences`` releases the GIL); within a block,
    pair chunks keep the gathered rows in cache. BLAS is held to one thread to avoid
    oversubscription with ours.
    """
    n_features = X_norm.shape[1]
    n_outputs = coef.shape[1]
    n_pairs = first.size
    coef_t = np.ascontiguousarray(coef.T)
    weights = np.zeros((n_outputs, n_features))

    def block_weights(start: int) -> None:
        stop = min(start + _WEIGHT_BLOCK_FEATURES, n_features)
        block = np.ascontiguousarray(X_norm[:, start:stop])
        a = np.empty((_WEIGHT_BLOCK_PAIRS, stop - start))
        total = np.zeros((n_outputs, stop - start))
        for p0 in range(0, n_pairs, _WEIGHT_BLOCK_PAIRS):
            p1 = min(p0 + _WEIGHT_BLOCK_PAIRS, n_pairs)
            _pair_differences(block, first[p0:p1], second[p0:p1], a)
            total += coef_t[:, p0:p1] @ a[: p1 - p0]
        weights[:, start:stop] = total

    with blas.one_thread():  # the pool's threads are the parallelism
        with ThreadPoolExecutor(n_threads(n_jobs)) as pool:
            list(pool.map(block_weights, range(0, n_features, _WEIGHT_BLOCK_FEATURES)))
    return weights


def _encode_labels(y: np.ndarray, n_samples: int) -> np.ndarray:
    """Integer class codes of a 1-D label vector, with the checks ReliefF needs."""
    y = np.asarray(y)
    if y.ndim != 1 or y.shape[0] != n_samples:
        raise ValueError(
            f"Each label vector must be 1-D with {n_samples} entries (one per sample), "
            f"got shape {y.shape}."
        )
    check_classification_targets(y)
    _, codes = np.unique(y, return_inverse=True)
    if codes.max(initial=0) < 1:
        raise ValueError(
            "ReliefF needs at least 2 classes in y, got 1 class: hits and misses are undefined."
        )
    return codes.astype(np.intp)


def relieff_weights_from_distances(
    X_norm,
    distances,
    y,
    n_neighbors: int = 10,
    *,
    miss_weighting: str = "uniform",
    reference=None,
    n_jobs: int | None = -1,
) -> np.ndarray:
    """ReliefF weights of every feature, for one label vector or several sharing X.

    ``X_norm`` comes from :func:`range_normalize`, ``distances`` from
    :func:`pairwise_manhattan`. ``y`` is 1-D (returns ``(n_features,)``) or 2-D of shape
    ``(n_samples, n_outputs)``, one column per label vector (returns
    ``(n_outputs, n_features)``). The neighbour ranking and the gathering of row differences
    are shared, so extra label vectors cost little: only the pairs that some label vector uses
    are visited, once. ``reference`` lists the instances whose neighbours update the weights
    (default: all, as skrebate).
    """
    X_norm = check_array(X_norm, dtype=np.float64, order="C")
    n_samples = X_norm.shape[0]
    distances = check_array(distances, dtype=np.float64)
    if distances.shape != (n_samples, n_samples):
        raise ValueError(
            f"distances must be ({n_samples}, {n_samples}) to match X, got {distances.shape}."
        )
    if miss_weighting not in MISS_WEIGHTINGS:
        raise ValueError(
            f"miss_weighting must be one of {MISS_WEIGHTINGS}, got {miss_weighting!r}."
        )
    if not isinstance(n_neighbors, Integral) or n_neighbors < 1:
        raise ValueError(f"n_neighbors must be a positive integer, got {n_neighbors!r}.")
    reference = np.arange(n_samples) if reference is None else np.asarray(reference, np.intp)

    y = np.asarray(y)
    single = y.ndim != 2
    label_columns = [y] if single else list(y.T)
    codes = [_encode_labels(column, n_samples) for column in label_columns]

    order = _neighbour_order(distances)
    keys, values, outputs = [], [], []
    for output, y_codes in enumerate(codes):
        inst, neigh, coef = _pair_coefficients(
            order, y_codes, int(n_neighbors), miss_weighting, reference
        )
        # |x_i - x_j| is symmetric: fold (i, j) and (j, i) into one unordered pair.
        low, high = np.minimum(inst, neigh), np.maximum(inst, neigh)
        keys.append(low * n_samples + high)
        values.append(coef)
        outputs.append(np.full(coef.size, output))
    keys_all = np.concatenate(keys)
    unique_keys, pair_index = np.unique(keys_all, return_inverse=True)
    output_all = np.concatenate(outputs)
    pair_coef = np.zeros((unique_keys.size, len(codes)))
    np.add.at(pair_coef, (pair_index, output_all), np.concatenate(values))

    weights = _accumulate(
        X_norm, unique_keys // n_samples, unique_keys % n_samples, pair_coef, n_jobs
    )
    return weights[0] if single else weights


def relieff_weights(
    X, y, n_neighbors: int = 10, *, miss_weighting: str = "uniform", n_jobs: int | None = -1
) -> np.ndarray:
    """ReliefF weights from raw X: normalize, compute distances once, score every label vector.

    ``y`` is 1-D or ``(n_samples, n_outputs)``; see :func:`relieff_weights_from_distances`.
    """
    X_norm = range_normalize(X)
    distances = pairwise_manhattan(X_norm, n_jobs=n_jobs)
    return relieff_weights_from_distances(
        X_norm, distances, y, n_neighbors, miss_weighting=miss_weighting, n_jobs=n_jobs
    )


class ReliefF(SelectorMixin, BaseEstimator):
    """ReliefF feature selector (Kononenko 1994; Robnik-Sikonja & Kononenko 2003).

    Weights equal skrebate 0.8.4's ``ReliefF`` (same k, all instances, continuous features)
    to rounding; see :func:`_pair_coefficients` for the formula. Two deliberate differences:
    when a class has k or fewer members, skrebate counts the instance itself as one of its
    own hits (a zero diff that shrinks the hit term), we use only the other members; and
    distance ties go to the lower index (skrebate's sort is unstable).

    Parameters
    ----------
    n_neighbors : int, default=10
        k nearest hits and k nearest misses (per other class) of each instance.
        Robnik-Sikonja & Kononenko (2003) recommend k=10 and it is the usual choice; the paper
        does not give k. (skrebate's own default is 100.)
    n_features_to_select : int or float, optional
        Keep the n highest-weighted features (a float in (0, 1) is a fraction of them).
    threshold : float, optional
        Keep features whose weight is strictly greater than this; the paper thresholds the
        weights (Sec. IV-A). With both set, a feature must pass the threshold and be in the
        top n, as in ``SelectFromModel``. With neither, keep weights > 0: ReliefF gives
        irrelevant features weights near 0 or below.
    n_instances : int, optional
        Relief's m: score from m reference instances drawn without replacement (neighbours
        are still searched among all instances). Default None uses every instance, as
        skrebate does, and is deterministic.
    miss_weighting : {"uniform", "prior"}, default="uniform"
        How misses of several classes combine: "uniform" is skrebate's rule, "prior" is
        Kononenko's P(c) / (1 - P(class)). Identical for two classes.
    random_state : int, RandomState or None
        Used only when ``n_instances`` is set, to draw the reference instances.
    n_jobs : int, default=-1
        Threads for the distance and weight loops (-1: all CPUs). Results do not depend on it.

    Attributes
    ----------
    feature_importances_ : ndarray of shape (n_features,)
        The ReliefF weights, in [-1, 1]; constant features get 0.
    n_features_in_ : int
    """

    def __init__(
        self,
        n_neighbors: int = 10,
        n_features_to_select: int | float | None = None,
        threshold: float | None = None,
        n_instances: int | None = None,
        miss_weighting: str = "uniform",
        random_state=None,
        n_jobs: int | None = -1,
    ):
        self.n_neighbors = n_neighbors
        self.n_features_to_select = n_features_to_select
        self.threshold = threshold
        self.n_instances = n_instances
        self.miss_weighting = miss_weighting
        self.random_state = random_state
        self.n_jobs = n_jobs

    def fit(self, X, y, distances=None):
        """Compute the ReliefF weights.

        ``distances`` may be ``pairwise_manhattan(range_normalize(X))``, computed once and
        reused for several label vectors; it is the costly part of the fit.
        """
        X, y = validate_data(self, X, y, dtype=np.float64, y_numeric=False)
        n_samples = X.shape[0]
        self._check_params(n_samples)
        X_norm = range_normalize(X)
        if distances is None:
            distances = pairwise_manhattan(X_norm, n_jobs=self.n_jobs)
        reference = None
        if self.n_instances is not None and self.n_instances < n_samples:
            rng = check_random_state(self.random_state)
            reference = np.sort(rng.choice(n_samples, size=self.n_instances, replace=False))
        self.feature_importances_ = relieff_weights_from_distances(
            X_norm,
            distances,
            y,
            self.n_neighbors,
            miss_weighting=self.miss_weighting,
            reference=reference,
            n_jobs=self.n_jobs,
        )
        return self

    def _check_params(self, n_samples: int) -> None:
        if not isinstance(self.n_neighbors, Integral) or self.n_neighbors < 1:
            raise ValueError(f"n_neighbors must be a positive integer, got {self.n_neighbors!r}.")
        n_select = self.n_features_to_select
        if n_select is not None:
            valid_int = isinstance(n_select, Integral) and n_select >= 1
            valid_frac = isinstance(n_select, Real) and not isinstance(n_select, Integral)
            if not (valid_int or (valid_frac and 0 < n_select < 1)):
                raise ValueError(
                    "n_features_to_select must be a positive integer or a fraction in (0, 1), "
                    f"got {n_select!r}."
                )
        if self.threshold is not None and not isinstance(self.threshold, Real):
            raise ValueError(f"threshold must be a number, got {self.threshold!r}.")
        if self.n_instances is not None and (
            not isinstance(self.n_instances, Integral) or self.n_instances < 1
        ):
            raise ValueError(f"n_instances must be a positive integer, got {self.n_instances!r}.")
        if self.miss_weighting not in MISS_WEIGHTINGS:
            raise ValueError(
                f"miss_weighting must be one of {MISS_WEIGHTINGS}, got {self.miss_weighting!r}."
            )

    def _get_support_mask(self) -> np.ndarray:
        check_is_fitted(self, "feature_importances_")
        weights = self.feature_importances_
        if self.threshold is None and self.n_features_to_select is None:
            return weights > 0
        mask = np.ones(weights.size, dtype=bool)
        if self.threshold is not None:
            mask &= weights > self.threshold
        if self.n_features_to_select is not None:
            n_select = self.n_features_to_select
            if not isinstance(n_select, Integral):
                n_select = max(1, int(round(n_select * weights.size)))
            top = np.zeros(weights.size, dtype=bool)
            # Stable sort: equal weights keep the lower feature index first.
            top[np.argsort(-weights, kind="stable")[: min(n_select, weights.size)]] = True
            mask &= top
        return mask

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.required = True
        return tags
