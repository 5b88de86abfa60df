"""The learning protocol of Ugur et al. (ICRA 2007), Sec. IV-B and V-A, for all actions at once.

Per action: ReliefF weights from 1000 training episodes, a weight threshold chosen by a linear
SVM's accuracy on the other 1000, a final SVM on all 2000, scored once on 1000 test episodes.
Notebook 02's studies of it are in ``learning.studies``, the stage's files in
``learning.protocol_files``.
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
from sklearn.svm import SVC

from traversa import blas
from traversa.config import LearningParams
from traversa.learning.models import AffordanceModel, ConstantModel, ModelSet, stored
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
    "confusion",
    "fit_min_max",
    "linear_gram",
    "run_on_split",
    "run_protocol",
    "split_indices",
]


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
    # Held as the model file holds them (``models.stored``): the model a stage computes
    # with is the one every later stage reads, whatever the CPU's summation order.
    return AffordanceModel(
        name=name,
        heading_deg=float("nan"),
        feature_indices=np.asarray(selected, dtype=np.int64),
        scaler_min=_stored(minimum),
        scaler_range=_stored(spread),
        weights=_stored(svm.coef_[0]),
        intercept=stored(svm.intercept_[0]),
    )


def _stored(values) -> np.ndarray:
    return np.array([stored(v) for v in np.asarray(values, dtype=np.float64)])


def _run_on_split(features, labels, names, params: LearningParams, split: Split, seed, given=None):
    """The protocol on a given split; the test rows are read only to score final models.
    ``given``: ReliefF weights (n_actions, n_features) to rank the features by instead of
    ReliefF on the split's ReliefF part."""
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
    if given is not None:
        weights[two_class] = np.asarray(given, dtype=np.float64)[two_class]
    elif two_class.any():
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
    features, labels, action_names, params: LearningParams, split: Split, seed=None, weights=None
) -> ProtocolResult:
    """The paper's protocol on a split made by the caller (Table I makes one per case, with
    a test set per object type). Only ``params``' ReliefF k, candidate counts and C are
    used; the test rows are read only to score the final models. ``weights`` (n_actions,
    n_features): a ReliefF ranking made before, used instead of ReliefF on the split."""
    features, labels, names = _check_inputs(features, labels, action_names)
    parts = [np.asarray(part) for part in split]
    every = np.concatenate(parts)
    if every.size and (every.min() < 0 or every.max() >= features.shape[0]):
        raise ValueError(f"split indices must lie in [0, {features.shape[0]})")
    if np.unique(every).size != every.size:
        raise ValueError("the split's parts must be disjoint and without repeats")
    if parts[0].size < 2 or parts[1].size < 1 or parts[2].size < 1:
        raise ValueError("a split needs at least 2 ReliefF, 1 selection and 1 test episode")
    return _run_on_split(features, labels, names, params, Split(*parts), seed, weights)
