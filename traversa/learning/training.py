"""The learning protocol of Ugur et al. (ICRA 2007), Sec. IV-B and V-A, for all actions at once.

Per action: ReliefF weights from 1000 training episodes, a weight threshold chosen by a linear
SVM's accuracy on the other 1000, a final SVM on all 2000, scored once on 1000 test episodes.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pandas as pd
from sklearn.ensemble import RandomForestClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.svm import SVC

from traversa import blas
from traversa.config import LearningParams
from traversa.learning.models import AffordanceModel, ConstantModel, ModelSet
from traversa.learning.relieff import (
    n_threads,
    pairwise_manhattan,
    range_normalize,
    relieff_weights_from_distances,
)

__all__ = [
    "ActionResult",
    "ProtocolResult",
    "Split",
    "SpreadResult",
    "ablation",
    "confusion",
    "fit_min_max",
    "learning_curve",
    "linear_gram",
    "run_on_split",
    "run_protocol",
    "split_indices",
    "split_spread",
]

DISTANCE_KINDS = ("min", "max", "mean")
SHAPE_KINDS = ("phi", "theta")
OTHER_CLASSIFIERS = ("rbf_svc", "logistic_regression", "random_forest")
# Column block of the ablation's Gram matrices: 2000 x 4096 float64 = 64 MB at a time.
_GRAM_BLOCK = 4096


class Split(NamedTuple):
    """Episode indices of the three disjoint parts, each in random order."""

    relief: np.ndarray
    """Gives the ReliefF weights, and trains the SVMs of the threshold search."""
    select: np.ndarray
    """Scores the SVMs of the threshold search."""
    test: np.ndarray
    """Scores the final model once; never used for a choice."""

    @property
    def train(self) -> np.ndarray:
        return np.concatenate([self.relief, self.select])


def split_indices(n: int, rng_or_seed, n_test: int = 1000, n_relief: int = 1000) -> Split:
    """Split ``n`` episodes at random: ``n_test`` test, ``n_relief`` ReliefF, the rest selection.

    One permutation from ``np.random.default_rng(rng_or_seed)``: its first ``n_test`` entries
    are the test part, the next ``n_relief`` the ReliefF part, the remainder the selection part
    (the paper: 3000 = 1000 + 1000 + 1000). Each part keeps the permutation's order, so its
    prefixes are random subsets (used by :func:`learning_curve`).
    """
    if n_test < 1 or n_relief < 2 or n < n_test + n_relief + 1:
        raise ValueError(
            f"cannot split {n} episodes into {n_test} test, {n_relief} ReliefF and at least "
            "1 selection episodes"
        )
    perm = np.random.default_rng(rng_or_seed).permutation(n)
    return Split(
        relief=perm[n_test : n_test + n_relief],
        select=perm[n_test + n_relief :],
        test=perm[:n_test],
    )


def fit_min_max(X) -> tuple[np.ndarray, np.ndarray]:
    """Column minimum and range of the fit data; constant columns get range 1.

    LibSVM's guide recommends scaling every feature linearly to [0, 1] (its ``svm-scale``),
    fitted on the training data and applied unchanged to new data. A range of 1 for constant
    columns avoids a division by zero and maps them to 0, where they do not move the SVM.
    """
    X = np.asarray(X, dtype=np.float64)
    minimum = X.min(axis=0)
    spread = X.max(axis=0) - minimum
    spread[spread == 0] = 1.0
    return minimum, spread


def _scaled(X, minimum: np.ndarray, spread: np.ndarray) -> np.ndarray:
    return (np.asarray(X, dtype=np.float64) - minimum) / spread


def linear_gram(A: np.ndarray, B: np.ndarray | None = None) -> np.ndarray:
    """Linear kernel ``A @ B.T`` for ``SVC(kernel="precomputed")``.

    LibSVM then solves exactly the problem of ``kernel="linear"``, but reads kernel values
    instead of computing dot products over all features, which makes it many times faster
    when features are many (one BLAS matmul instead of LibSVM's scalar loops).
    """
    return A @ (A if B is None else B).T


def confusion(y_true, y_pred) -> tuple[int, int, int, int]:
    """(tn, fp, fn, tp) with afforded (True) as the positive class."""
    y_true, y_pred = np.asarray(y_true, bool), np.asarray(y_pred, bool)
    return (
        int(np.sum(~y_true & ~y_pred)),
        int(np.sum(~y_true & y_pred)),
        int(np.sum(y_true & ~y_pred)),
        int(np.sum(y_true & y_pred)),
    )


def balanced_accuracy(confusion_counts: tuple[int, int, int, int]) -> float:
    """Mean recall of the two classes from ``(tn, fp, fn, tp)``; nan without both."""
    tn, fp, fn, tp = confusion_counts
    if tn + fp == 0 or fn + tp == 0:
        return float("nan")
    return 0.5 * (tp / (tp + fn) + tn / (tn + fp))


@dataclass(eq=False)
class ActionResult:
    """The protocol's outcome for one action."""

    name: str
    selected: np.ndarray
    """Selected feature indices, most relevant first (empty for a constant model)."""
    threshold: float
    """ReliefF weight of the last selected feature: features at or above it are kept."""
    candidate_counts: np.ndarray
    """The m of each threshold tried (threshold = weight of the m-th best feature)."""
    search_accuracy: np.ndarray
    """Accuracy on the selection part of the SVM trained with the top m features."""
    model: AffordanceModel | ConstantModel
    test_accuracy: float
    confusion: tuple[int, int, int, int]
    """(tn, fp, fn, tp) on the test part, afforded = positive."""
    test_afforded: np.ndarray
    """The final model's prediction per test episode (in ``Split.test`` order)."""
    train_afforded_share: float
    search_s: float
    fit_s: float

    @property
    def n_selected(self) -> int:
        return int(self.selected.size)

    @property
    def balanced_accuracy(self) -> float:
        """Mean of the recalls of both classes: unlike accuracy, 0.5 for a constant answer
        whatever the class balance (nan when the test part holds one class)."""
        return balanced_accuracy(self.confusion)


@dataclass(eq=False)
class ProtocolResult:
    """Everything one run of the protocol decides and measures, for every action."""

    seed: int | None
    split: Split
    weights: np.ndarray
    """ReliefF weights (n_actions, n_features) from the ReliefF part; zeros for one-class
    actions, whose weights are undefined."""
    actions: list[ActionResult]
    relieff_s: float
    total_s: float
    params: LearningParams = field(repr=False)

    @property
    def action_names(self) -> list[str]:
        return [a.name for a in self.actions]

    @property
    def n_features(self) -> int:
        return int(self.weights.shape[1])

    def __getitem__(self, name: str) -> ActionResult:
        for a in self.actions:
            if a.name == name:
                return a
        raise KeyError(f"no action {name!r}; have {self.action_names}")

    def summary(self, times: bool = True) -> pd.DataFrame:
        """One row per action: selection, threshold, test accuracy and confusion, and
        (``times``) the search and fit seconds."""
        rows = []
        for a in self.actions:
            tn, fp, fn, tp = a.confusion
            rows.append(
                {
                    "action": a.name,
                    "model": "constant" if isinstance(a.model, ConstantModel) else "linear_svm",
                    "n_selected": a.n_selected,
                    "share_selected": a.n_selected / self.n_features,
                    "threshold": a.threshold,
                    "test_accuracy": a.test_accuracy,
                    "balanced_accuracy": a.balanced_accuracy,
                    "tn": tn,
                    "fp": fp,
                    "fn": fn,
                    "tp": tp,
                    "train_afforded_share": a.train_afforded_share,
                }
                | ({"search_s": a.search_s, "fit_s": a.fit_s} if times else {})
            )
        return pd.DataFrame(rows)

    def timings(self) -> dict:
        """The run's measured seconds: ReliefF, the whole protocol, and per action the
        threshold search and the final fit."""
        return {
            "relieff_s": round(self.relieff_s, 3),
            "total_s": round(self.total_s, 3),
            "actions": {
                a.name: {"search_s": round(a.search_s, 3), "fit_s": round(a.fit_s, 3)}
                for a in self.actions
            },
        }

    def search_curves(self) -> pd.DataFrame:
        """Long table: action, m, threshold, selection accuracy."""
        rows = []
        for i, a in enumerate(self.actions):
            order = np.argsort(-self.weights[i], kind="stable")
            for m, acc in zip(a.candidate_counts, a.search_accuracy, strict=True):
                rows.append(
                    {
                        "action": a.name,
                        "m": int(m),
                        "threshold": float(self.weights[i, order[m - 1]]),
                        "selection_accuracy": float(acc),
                    }
                )
        return pd.DataFrame(rows, columns=["action", "m", "threshold", "selection_accuracy"])

    def model_set(self, headings_deg: Sequence[float], fingerprint: str = "") -> ModelSet:
        """The final models with their actions' headings, ready for ``models.save_models``."""
        if len(headings_deg) != len(self.actions):
            raise ValueError(f"{len(headings_deg)} headings for {len(self.actions)} actions")
        models = tuple(
            dataclasses.replace(a.model, heading_deg=float(h))
            for a, h in zip(self.actions, headings_deg, strict=True)
        )
        return ModelSet(models=models, n_features=self.n_features, fingerprint=fingerprint)


def _check_inputs(features, labels, action_names) -> tuple[np.ndarray, np.ndarray, list[str]]:
    features = np.asarray(features)
    labels = np.asarray(labels)
    if features.ndim != 2:
        raise ValueError(f"features must be 2-D (episodes, features), got shape {features.shape}")
    if labels.ndim != 2 or labels.shape[0] != features.shape[0]:
        raise ValueError(
            f"labels must be ({features.shape[0]}, n_actions) to match features, got {labels.shape}"
        )
    if labels.dtype != bool and not np.isin(labels, (0, 1)).all():
        raise ValueError("labels must be boolean: True where the action was afforded")
    names = list(action_names)
    if len(names) != labels.shape[1]:
        raise ValueError(f"{len(names)} action names for {labels.shape[1]} label columns")
    return features, labels.astype(bool), names


def _search_threshold(
    X_relief: np.ndarray, y_relief, X_select: np.ndarray, y_select, counts, C: float
) -> np.ndarray:
    """Selection accuracy of an SVM on the first m columns, for each m in ``counts``.

    The columns come sorted by ReliefF weight, so the candidate feature sets are nested and
    the Gram matrices grow by adding each new block's contribution.
    """
    n_relief, n_select = X_relief.shape[0], X_select.shape[0]
    gram_train = np.zeros((n_relief, n_relief))
    gram_select = np.zeros((n_select, n_relief))
    accuracy = np.empty(len(counts))
    previous = 0
    for i, m in enumerate(counts):
        new_r, new_s = X_relief[:, previous:m], X_select[:, previous:m]
        gram_train += linear_gram(new_r)
        gram_select += linear_gram(new_s, new_r)
        svm = SVC(kernel="precomputed", C=C).fit(gram_train, y_relief)
        accuracy[i] = np.mean(svm.predict(gram_select) == y_select)
        previous = m
    return accuracy


def _fit_final(features, train, test, selected, y_train, name: str, C: float):
    """LibSVM's linear SVC on min-max scaled selected features of the whole training part."""
    minimum, spread = fit_min_max(features[np.ix_(train, selected)])
    X_train = _scaled(features[np.ix_(train, selected)], minimum, spread)
    svm = SVC(kernel="linear", C=C).fit(X_train, y_train)
    if not svm.classes_.tolist() == [False, True]:
        raise AssertionError(f"unexpected classes {svm.classes_}")  # sign convention of w, b
    return AffordanceModel(
        name=name,
        heading_deg=float("nan"),
        feature_indices=np.asarray(selected, dtype=np.int64),
        scaler_min=minimum,
        scaler_range=spread,
        weights=svm.coef_[0].copy(),
        intercept=float(svm.intercept_[0]),
    )


def _run_on_split(features, labels, names, params: LearningParams, split: Split, seed):
    """The protocol on a given split; the test rows are read only to score final models."""
    start = time.perf_counter()
    n_features = features.shape[1]
    relief, select, test = split.relief, split.select, split.test
    train = split.train
    y_relief_all = labels[relief]

    # ReliefF needs hits and misses: an action with one class among the ReliefF episodes has
    # no weights. The distance matrix is the same for every action, so it is computed once.
    weights = np.zeros((len(names), n_features))
    two_class = np.array([np.unique(y_relief_all[:, a]).size == 2 for a in range(len(names))])
    t0 = time.perf_counter()
    if two_class.any():
        X_norm = range_normalize(features[relief])
        distances = pairwise_manhattan(X_norm)
        weights[two_class] = relieff_weights_from_distances(
            X_norm, distances, y_relief_all[:, two_class].astype(np.int8), params.relieff_neighbors
        )
        del X_norm, distances
    relieff_s = time.perf_counter() - t0

    counts = np.array([m for m in params.candidate_counts if m <= n_features], dtype=np.int64)

    def learn_action(a: int) -> ActionResult:
        name = names[a]
        y_train = labels[train, a]
        y_relief, y_select, y_test = labels[relief, a], labels[select, a], labels[test, a]
        t0 = time.perf_counter()
        if not two_class[a] or np.unique(y_train).size < 2:
            # One class to learn from: predict it (for a one-class ReliefF part whose training
            # part has two classes, which only tiny learning-curve sizes meet: the majority).
            constant = bool(np.mean(y_train) >= 0.5)
            model = ConstantModel(name=name, heading_deg=float("nan"), constant=constant)
            afforded = np.full(test.size, constant)
            return ActionResult(
                name=name,
                selected=np.zeros(0, dtype=np.int64),
                threshold=float("nan"),
                candidate_counts=np.zeros(0, dtype=np.int64),
                search_accuracy=np.zeros(0),
                model=model,
                test_accuracy=float(np.mean(afforded == y_test)),
                confusion=confusion(y_test, afforded),
                test_afforded=afforded,
                train_afforded_share=float(np.mean(y_train)),
                search_s=0.0,
                fit_s=time.perf_counter() - t0,
            )
        order = np.argsort(-weights[a], kind="stable")
        top = order[: counts[-1]]
        minimum, spread = fit_min_max(features[np.ix_(relief, top)])
        accuracy = _search_threshold(
            _scaled(features[np.ix_(relief, top)], minimum, spread),
            y_relief,
            _scaled(features[np.ix_(select, top)], minimum, spread),
            y_select,
            counts,
            params.svm_c,
        )
        best = int(np.argmax(accuracy))  # first maximum: ties go to fewer features
        m = int(counts[best])
        selected = order[:m].astype(np.int64)
        search_s = time.perf_counter() - t0

        t0 = time.perf_counter()
        model = _fit_final(features, train, test, selected, y_train, name, params.svm_c)
        fit_s = time.perf_counter() - t0
        afforded = np.asarray(model.afforded(features[np.ix_(test, selected)]))
        return ActionResult(
            name=name,
            selected=selected,
            threshold=float(weights[a, order[m - 1]]),
            candidate_counts=counts.copy(),
            search_accuracy=accuracy,
            model=model,
            test_accuracy=float(np.mean(afforded == y_test)),
            confusion=confusion(y_test, afforded),
            test_afforded=afforded,
            train_afforded_share=float(np.mean(y_train)),
            search_s=search_s,
            fit_s=fit_s,
        )

    # The actions are independent (LibSVM releases the GIL): one thread each, BLAS on one
    # thread, results in action order, the same bits as one after the other.
    with blas.one_thread(), ThreadPoolExecutor(n_threads(-1)) as pool:
        results = list(pool.map(learn_action, range(len(names))))
    return ProtocolResult(
        seed=seed,
        split=split,
        weights=weights,
        actions=results,
        relieff_s=relieff_s,
        total_s=time.perf_counter() - start,
        params=params,
    )


def run_protocol(features, labels, action_names, params: LearningParams, seed) -> ProtocolResult:
    """The paper's protocol (Sec. V-A) on one random split drawn from ``seed``.

    ``features`` (n, n_features), ``labels`` (n, n_actions) bool, one column per action.
    The threshold search reads the ReliefF and selection parts only; the test part is read
    once, to score each final model. On 3000 x 35100 float32 and 2 cores it takes about
    15-20 s: ReliefF 7-8 s, then about 1.5 s per action.
    """
    features, labels, names = _check_inputs(features, labels, action_names)
    split = split_indices(features.shape[0], seed, params.n_test, params.n_relief)
    return _run_on_split(features, labels, names, params, split, seed)


def run_on_split(
    features, labels, action_names, params: LearningParams, split: Split, seed=None
) -> ProtocolResult:
    """The paper's protocol on a split made by the caller (Table I makes one per case, with
    a test set per object type). Only ``params``' ReliefF k, candidate counts and C are
    used; the test rows are read only to score the final models."""
    features, labels, names = _check_inputs(features, labels, action_names)
    parts = [np.asarray(part) for part in split]
    every = np.concatenate(parts)
    if every.size and (every.min() < 0 or every.max() >= features.shape[0]):
        raise ValueError(f"split indices must lie in [0, {features.shape[0]})")
    if np.unique(every).size != every.size:
        raise ValueError("the split's parts must be disjoint and without repeats")
    if parts[0].size < 2 or parts[1].size < 1 or parts[2].size < 1:
        raise ValueError("a split needs at least 2 ReliefF, 1 selection and 1 test episode")
    return _run_on_split(features, labels, names, params, Split(*parts), seed)


@dataclass(eq=False)
class SpreadResult:
    """The protocol over several random splits."""

    runs: pd.DataFrame
    """One row per seed and action: test accuracy, n_selected, threshold."""
    summary: pd.DataFrame
    """Per action: mean and sample std (ddof=1) over seeds of test accuracy and n_selected."""
    results: list[ProtocolResult]


def split_spread(
    features, labels, action_names, params: LearningParams, seeds: Sequence[int] | None = None
) -> SpreadResult:
    """Run the whole protocol once per seed (default ``params.spread_seeds``).

    The paper reports one split; the spread over splits tells how much of a difference
    between actions (93.0-95.1%) is noise. Cost: one :func:`run_protocol` per seed.
    """
    seeds = list(params.spread_seeds if seeds is None else seeds)
    if len(seeds) < 2:
        raise ValueError("split_spread needs at least two seeds for a spread")
    features, labels, names = _check_inputs(features, labels, action_names)
    results, rows = [], []
    for seed in seeds:
        result = run_protocol(features, labels, names, params, seed)
        results.append(result)
        for a in result.actions:
            rows.append(
                {
                    "seed": seed,
                    "action": a.name,
                    "test_accuracy": a.test_accuracy,
                    "balanced_accuracy": a.balanced_accuracy,
                    "n_selected": a.n_selected,
                    "threshold": a.threshold,
                }
            )
    runs = pd.DataFrame(rows)
    grouped = runs.groupby("action", sort=False)
    summary = pd.DataFrame(
        {
            "accuracy_mean": grouped["test_accuracy"].mean(),
            "accuracy_std": grouped["test_accuracy"].std(ddof=1),
            "balanced_mean": grouped["balanced_accuracy"].mean(),
            "balanced_std": grouped["balanced_accuracy"].std(ddof=1),
            "n_selected_mean": grouped["n_selected"].mean(),
            "n_selected_std": grouped["n_selected"].std(ddof=1),
            "n_seeds": grouped.size(),
        }
    ).reset_index()
    return SpreadResult(runs=runs, summary=summary, results=results)


def learning_curve(
    features,
    labels,
    action_names,
    params: LearningParams,
    sizes: Sequence[int] | None = None,
    seed: int | None = None,
    *,
    protocol: ProtocolResult | None = None,
) -> pd.DataFrame:
    """The whole protocol with n training episodes (n/2 ReliefF, n/2 selection), same test.

    The split is the one of ``run_protocol(..., seed)``; size n takes the first n // 2 of
    its ReliefF part and the first n - n // 2 of its selection part, so training sets are
    nested and the largest size of the default grid is exactly the main run: pass
    ``protocol`` (``run_protocol`` with the same seed) to reuse it there.
    """
    sizes = list(params.curve_sizes if sizes is None else sizes)
    seed = params.split_seed if seed is None else seed
    features, labels, names = _check_inputs(features, labels, action_names)
    split = split_indices(features.shape[0], seed, params.n_test, params.n_relief)
    rows = []
    for size in sizes:
        n_relief, n_select = size // 2, size - size // 2
        if n_relief < 2 or n_relief > split.relief.size or n_select > split.select.size:
            raise ValueError(
                f"size {size} needs {n_relief} ReliefF and {n_select} selection episodes; "
                f"the split has {split.relief.size} and {split.select.size}"
            )
        sub = Split(split.relief[:n_relief], split.select[:n_select], split.test)
        whole = n_relief == split.relief.size and n_select == split.select.size
        if protocol is not None and whole:
            if not all(np.array_equal(a, b) for a, b in zip(split, protocol.split, strict=True)):
                raise ValueError("protocol was run on another split than this seed's")
            result = protocol
        else:
            result = _run_on_split(features, labels, names, params, sub, seed)
        for a in result.actions:
            rows.append(
                {
                    "size": size,
                    "action": a.name,
                    "test_accuracy": a.test_accuracy,
                    "n_selected": a.n_selected,
                    "constant": isinstance(a.model, ConstantModel),
                    "seconds": result.total_s,
                }
            )
    return pd.DataFrame(rows)


def _kind_grams(features, train, test, kinds) -> tuple[dict, dict]:
    """Linear Gram matrices (train x train, test x train) of all, distance and shape features.

    Min-max scaled on the training part; built over column blocks, so the scaled 2000 x 35100
    matrix never exists at once. The Gram of all features is the sum of the other two.
    """
    kinds = np.asarray(kinds)
    if kinds.shape != (features.shape[1],):
        raise ValueError(
            f"kinds must give one kind per feature ({features.shape[1]}), got {kinds.shape}"
        )
    is_distance = np.isin(kinds, DISTANCE_KINDS)
    is_shape = np.isin(kinds, SHAPE_KINDS)
    if not np.all(is_distance | is_shape):
        raise ValueError(f"unknown feature kinds {sorted(set(kinds[~(is_distance | is_shape)]))}")
    grams = {
        key: (np.zeros((train.size, train.size)), np.zeros((test.size, train.size)))
        for key in ("distance_only", "shape_only")
    }
    for start in range(0, features.shape[1], _GRAM_BLOCK):
        cols = np.arange(start, min(start + _GRAM_BLOCK, features.shape[1]))
        for key, mask in (("distance_only", is_distance), ("shape_only", is_shape)):
            part = cols[mask[cols]]
            if part.size == 0:
                continue
            minimum, spread = fit_min_max(features[np.ix_(train, part)])
            X_train = _scaled(features[np.ix_(train, part)], minimum, spread)
            X_test = _scaled(features[np.ix_(test, part)], minimum, spread)
            grams[key][0][...] += linear_gram(X_train)
            grams[key][1][...] += linear_gram(X_test, X_train)
    grams["all_features"] = (
        grams["distance_only"][0] + grams["shape_only"][0],
        grams["distance_only"][1] + grams["shape_only"][1],
    )
    n_used = {
        "all_features": features.shape[1],
        "distance_only": int(is_distance.sum()),
        "shape_only": int(is_shape.sum()),
    }
    return grams, n_used


def _other_classifier(kind: str, C: float, seed: int):
    if kind == "rbf_svc":
        return SVC(kernel="rbf", C=C, gamma="scale")
    if kind == "logistic_regression":
        return LogisticRegression(C=C, max_iter=2000)
    if kind == "random_forest":
        return RandomForestClassifier(n_estimators=200, random_state=seed, n_jobs=1)
    raise ValueError(f"unknown classifier {kind!r}; known: {OTHER_CLASSIFIERS}")


def ablation(
    features,
    labels,
    action_names,
    params: LearningParams,
    seed,
    kinds,
    *,
    protocol: ProtocolResult | None = None,
    classifiers: Sequence[str] = OTHER_CLASSIFIERS,
) -> pd.DataFrame:
    """Test accuracy per action of feature sets and classifiers, on the split of ``seed``.

    Feature sets, each with the linear SVM trained on the whole training part (2000): all
    features, distance-only (kinds min/max/mean), shape-only (phi/theta), and the protocol's
    ReliefF selection. Then other classifiers on the ReliefF-selected features (the paper,
    Sec. IV-B: "more complex kernels did not increase the performance"). ``kinds`` is the
    ``kind`` column of ``features.feature_index_table``. Pass ``protocol`` (the result of
    ``run_protocol`` with the same seed) to reuse its selection. The three large linear SVMs
    use one blockwise Gram matrix per feature set (``attrs["gram_s"]``, about 8 s for
    2000 + 1000 x 35100); a linear-kernel SVC on all 35100 features would take ~50 s each.
    Other classifiers: RBF SVC (C=1, gamma="scale"), L2 logistic regression (C=1) and a
    random forest (200 trees, ``random_state=seed``).
    """
    features, labels, names = _check_inputs(features, labels, action_names)
    if protocol is None:
        protocol = run_protocol(features, labels, names, params, seed)
    split = split_indices(features.shape[0], seed, params.n_test, params.n_relief)
    if not all(np.array_equal(a, b) for a, b in zip(split, protocol.split, strict=True)):
        raise ValueError("protocol was run on another split than this seed's")
    train, test = split.train, split.test
    t0 = time.perf_counter()
    grams, n_used = _kind_grams(features, train, test, kinds)
    gram_s = time.perf_counter() - t0

    rows = []

    def add(action, feature_set, classifier, n_features_used, accuracy, seconds):
        rows.append(
            {
                "action": action,
                "features": feature_set,
                "classifier": classifier,
                "n_features": n_features_used,
                "test_accuracy": accuracy,
                "fit_s": seconds,
            }
        )

    for a, result in zip(range(len(names)), protocol.actions, strict=True):
        y_train, y_test = labels[train, a], labels[test, a]
        one_class = np.unique(y_train).size < 2
        for key in ("all_features", "distance_only", "shape_only"):
            t0 = time.perf_counter()
            if one_class:
                predicted = np.full(test.size, bool(y_train[0]))
            else:
                svm = SVC(kernel="precomputed", C=params.svm_c).fit(grams[key][0], y_train)
                predicted = svm.predict(grams[key][1])
            add(
                result.name,
                key,
                "linear_svc",
                n_used[key],
                float(np.mean(predicted == y_test)),
                time.perf_counter() - t0,
            )
        add(
            result.name,
            "relieff_selected",
            "linear_svc",
            result.n_selected,
            result.test_accuracy,
            result.fit_s,
        )
        for kind in classifiers:
            t0 = time.perf_counter()
            if isinstance(result.model, ConstantModel):
                predicted = result.test_afforded
            else:
                selected = result.selected
                minimum, spread = fit_min_max(features[np.ix_(train, selected)])
                clf = _other_classifier(kind, params.svm_c, int(seed))
                clf.fit(_scaled(features[np.ix_(train, selected)], minimum, spread), y_train)
                predicted = clf.predict(_scaled(features[np.ix_(test, selected)], minimum, spread))
            add(
                result.name,
                "relieff_selected",
                kind,
                result.n_selected,
                float(np.mean(predicted == y_test)),
                time.perf_counter() - t0,
            )
    table = pd.DataFrame(rows)
    table.attrs["gram_s"] = gram_s  # the shared Gram matrices, not in any row's fit_s
    return table


# -- the learning stage's artefacts -------------------------------------------------------

PROTOCOL_FILES = ("relieff_weights.npy", "protocol_summary.csv", "search_curves.csv")


def save_protocol(result: ProtocolResult, folder) -> None:
    """Write what the notebooks show of a protocol run beside the models: the ReliefF
    weights (float32), the per-action summary and the threshold search curves.

    No times among them (``ProtocolResult.timings`` has those): the same data give the
    same bytes, so DVC sees a re-run learning stage unchanged and keeps what follows it."""
    from pathlib import Path

    from traversa.storage.atomic import atomic_write

    folder = Path(folder)

    def save_weights(tmp):
        with open(tmp, "wb") as f:
            np.save(f, result.weights.astype(np.float32))

    atomic_write(folder / "relieff_weights.npy", save_weights)
    summary = result.summary(times=False)
    atomic_write(folder / "protocol_summary.csv", lambda t: summary.to_csv(t, index=False))
    curves = result.search_curves()
    atomic_write(folder / "search_curves.csv", lambda t: curves.to_csv(t, index=False))


def load_protocol(folder) -> tuple[np.ndarray, pd.DataFrame, pd.DataFrame]:
    """(weights, summary, search curves) as ``save_protocol`` wrote them."""
    from pathlib import Path

    folder = Path(folder)
    missing = [f for f in PROTOCOL_FILES if not (folder / f).exists()]
    if missing:
        raise FileNotFoundError(f"{folder / missing[0]}: missing; run `traversa learn`")
    weights = np.load(folder / "relieff_weights.npy", allow_pickle=False)
    return (
        weights,
        pd.read_csv(folder / "protocol_summary.csv"),
        pd.read_csv(folder / "search_curves.csv"),
    )


def learning_metrics(
    summary: pd.DataFrame,
    headings,
    hardness: pd.DataFrame,
    spread: pd.DataFrame,
    sweep_table: pd.DataFrame,
    seeds,
    paper: dict,
) -> dict:
    """The content of ``reports/metrics/learning.json`` (notebook 02): per action the test
    accuracy, the features kept, the confusion counts, the spread over the other splits
    (``spread``: ``split_spread(...).summary``), the label flip rate and the scene
    classifier's accuracy (``hardness``), and the scene sweep; ``paper`` holds the paper's
    ranges."""
    hard = hardness.set_index("action")
    by_action = spread.set_index("action")

    def r(x, n=4):
        return round(float(x), n)

    return {
        "scene_sweep": [
            {k: r(v) for k, v in row.items()} for row in sweep_table.to_dict("records")
        ],
        "paper": paper,
        "actions": [
            {
                "action": row.action,
                "heading_deg": float(h),
                "test_accuracy": r(row.test_accuracy),
                "balanced_accuracy": r(row.balanced_accuracy),
                "label_flip_rate": r(hard.loc[row.action, "flip_rate"]),
                "scene_classifier_accuracy": r(hard.loc[row.action, "scene_accuracy"]),
                "n_selected": int(row.n_selected),
                "share_selected": r(row.share_selected, 5),
                "confusion": {k: int(getattr(row, k)) for k in ("tn", "fp", "fn", "tp")},
                "spread": {
                    "seeds": list(seeds),
                    "test_accuracy": {
                        "mean": r(by_action.loc[row.action, "accuracy_mean"]),
                        "std": r(by_action.loc[row.action, "accuracy_std"]),
                    },
                    "n_selected": {
                        "mean": r(by_action.loc[row.action, "n_selected_mean"], 1),
                        "std": r(by_action.loc[row.action, "n_selected_std"], 1),
                    },
                },
            }
            for row, h in zip(summary.itertuples(), headings, strict=True)
        ],
    }
