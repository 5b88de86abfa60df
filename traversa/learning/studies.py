"""Notebook 02's studies of the protocol (Sec. V-A): the spread over splits, the learning
curve, and the ablation of features and classifiers."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from sklearn.ensemble import RandomForestClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.svm import SVC

from traversa.config import LearningParams
from traversa.learning.models import ConstantModel
from traversa.learning.training import (
    ProtocolResult,
    Split,
    _check_inputs,
    _run_on_split,
    _scaled,
    fit_min_max,
    linear_gram,
    run_protocol,
    split_indices,
)

# Column block of the ablation's Gram matrices: 2000 x 4096 float64 = 64 MB at a time.
_GRAM_BLOCK = 4096


DISTANCE_KINDS = ("min", "max", "mean")


SHAPE_KINDS = ("phi", "theta")


OTHER_CLASSIFIERS = ("rbf_svc", "logistic_regression", "random_forest")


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
