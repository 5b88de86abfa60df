"""Curiosity-driven learning of traversability (beyond the paper: Ugur, Dogar, Cakmak,
Sahin, ICDL 2007), against random choice of interactions at the same budget.

Per action, two phases. **Bootstrap**: ``bootstrap_size`` random percepts, every action
tried on each (like one of the dataset's episodes); ReliefF on them picks each action's
``n_features`` features and a linear SVM is trained. **Curiosity**: the other training
percepts arrive one by one in a random order; for each, the action's SVM output
``f = w.x + b`` is computed and the action is run (its outcome read) only when
``|f| < band``, the band's half-width in units of the SVM's margin (``|f| = 1`` is the
margin's edge): a percept inside the margin is one the model is unsure of. Every
``retrain_every`` new interactions the SVM is refitted on all of them; every
``refresh_every`` (0: never) ReliefF is run again on them. Random choice is the same
learner with an infinite band: it interacts with every percept, in the same order, so at
a budget of n it has read the first n.

Interactions come from an :class:`InteractionSource`: :class:`EpisodeOracle` reads the
labelled episodes (and logs every read, so a test can prove that the outcomes of skipped
percepts were never read), ``traversa.envs.source.EnvSource`` runs the live world.
See docs/curiosity.md for the choices.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pandas as pd
from sklearn.svm import SVC

from traversa.config import CuriosityParams, LearningParams
from traversa.learning.relieff import (
    pairwise_manhattan,
    range_normalize,
    relieff_weights_from_distances,
)
from traversa.learning.training import fit_min_max, split_indices

__all__ = [
    "ActionLearning",
    "EpisodeOracle",
    "InteractionSource",
    "LinearModel",
    "budget_within",
    "curiosity_metrics",
    "fit_linear",
    "inside_band",
    "learn",
    "run_study",
    "live_table",
    "score",
    "stream",
]

RANDOM = math.inf
"""The band of random choice: every percept is interacted with."""


class InteractionSource(Protocol):
    """Where percepts and outcomes come from. Percepts are free (the robot sees them);
    an outcome is an interaction: the action run, its result recorded."""

    n_actions: int

    def percepts(self, items: np.ndarray, columns: np.ndarray | None = None) -> np.ndarray:
        """Feature vectors of the percepts ``items`` (only ``columns``, if given)."""

    def interact(self, item: int, action: int) -> bool:
        """Run ``action`` on percept ``item``: True when it was afforded."""


class EpisodeOracle:
    """The labelled episodes as a source: an outcome is readable only through
    :meth:`interact`, only for the pool's episodes, and every read is logged in ``reads``."""

    def __init__(self, features: np.ndarray, labels: np.ndarray, pool: Sequence[int]):
        self._features = features
        self.__labels = np.asarray(labels, dtype=bool)  # name-mangled: read via interact only
        self.n_actions = int(self.__labels.shape[1])
        self._pool = frozenset(int(i) for i in pool)
        self.reads: list[tuple[int, int]] = []

    def percepts(self, items, columns=None) -> np.ndarray:
        items = np.asarray(items, dtype=np.int64)
        if columns is None:
            return np.asarray(self._features[items], dtype=np.float64)
        return np.asarray(self._features[np.ix_(items, np.asarray(columns))], dtype=np.float64)

    def interact(self, item: int, action: int) -> bool:
        item, action = int(item), int(action)
        if item not in self._pool:
            raise KeyError(f"episode {item} is not in the learner's pool")
        self.reads.append((item, action))
        return bool(self.__labels[item, action])

    def read_set(self, action: int) -> set[int]:
        """The episodes whose outcome for ``action`` was read."""
        return {i for i, a in self.reads if a == action}


@dataclass(frozen=True)
class LinearModel:
    """A linear SVM on min-max scaled features (scaled on its own training rows), or a
    constant answer (``weights`` None) when those rows held one class."""

    selected: np.ndarray
    minimum: np.ndarray
    spread: np.ndarray
    weights: np.ndarray | None
    intercept: float
    constant: bool = True

    def decision(self, X_selected: np.ndarray) -> np.ndarray:
        """``w.x + b`` per row of ``X_selected`` (columns ``selected``); nan if constant."""
        if self.weights is None:
            return np.full(len(X_selected), np.nan)
        return ((X_selected - self.minimum) / self.spread) @ self.weights + self.intercept

    def predict(self, X_selected: np.ndarray) -> np.ndarray:
        if self.weights is None:
            return np.full(len(X_selected), self.constant)
        return self.decision(X_selected) > 0


def fit_linear(X_selected: np.ndarray, y: np.ndarray, selected, C: float) -> LinearModel:
    """LibSVM's linear SVC, as ``training`` fits its final models; constant on one class."""
    y = np.asarray(y, dtype=bool)
    selected = np.asarray(selected, dtype=np.int64)
    minimum, spread = fit_min_max(X_selected)
    if np.unique(y).size < 2:
        return LinearModel(selected, minimum, spread, None, 0.0, bool(y.mean() >= 0.5))
    svm = SVC(kernel="linear", C=C).fit((X_selected - minimum) / spread, y)
    return LinearModel(
        selected, minimum, spread, svm.coef_[0].copy(), float(svm.intercept_[0]), True
    )


def inside_band(decision: np.ndarray, band: float) -> np.ndarray:
    """The percepts curiosity interacts with: ``|f| < band`` (every one while the model is
    constant, whose ``f`` is nan: it has no hyperplane to be unsure about)."""
    decision = np.asarray(decision, dtype=np.float64)
    return np.isnan(decision) | (np.abs(decision) < band)


def _relieff_top(X: np.ndarray, y: np.ndarray, n_features: int, neighbours: int) -> np.ndarray:
    """The top ``n_features`` ReliefF features of labels ``y`` (2-D: one column per
    action); a column with one class gets none (an empty selection)."""
    y = np.asarray(y, dtype=bool).reshape(len(X), -1)
    two = np.array([np.unique(y[:, a]).size == 2 for a in range(y.shape[1])])
    chosen = [np.zeros(0, dtype=np.int64)] * y.shape[1]
    if two.any():
        X_norm = range_normalize(X)
        k = max(1, min(neighbours, len(X) - 1))
        w = relieff_weights_from_distances(
            X_norm, pairwise_manhattan(X_norm), y[:, two].astype(np.int8), k
        )
        for a, weights in zip(np.flatnonzero(two), np.atleast_2d(w), strict=True):
            chosen[a] = np.argsort(-weights, kind="stable")[:n_features].astype(np.int64)
    return chosen


@dataclass(eq=False)
class ActionLearning:
    """What one action's learner did: whom it asked, what it learned, and when."""

    action: int
    band: float
    n_bootstrap: int
    interacted: np.ndarray
    """Items interacted with, in order (the bootstrap first)."""
    outcomes: np.ndarray
    """Their outcomes, as read."""
    selections: list[tuple[int, np.ndarray]]
    """(labelled count when chosen, feature indices): ReliefF's choices over time."""
    seen: int
    """Percepts considered (bootstrap included)."""
    fits: int = 0
    models: list[tuple[int, LinearModel]] = field(default_factory=list, repr=False)
    """(labelled count, model) of every fit the learner decided with."""

    @property
    def n_interactions(self) -> int:
        return int(self.interacted.size)

    def selection_at(self, n: int) -> np.ndarray:
        """The features in force once ``n`` interactions were made."""
        current = self.selections[0][1]
        for at, chosen in self.selections:
            if at <= n:
                current = chosen
        return current


def learn(
    source: InteractionSource,
    order: np.ndarray,
    bootstrap_size: int,
    bands: Sequence[float],
    cp: CuriosityParams,
    lp: LearningParams,
) -> dict[float, list[ActionLearning]]:
    """Bootstrap on ``order[:bootstrap_size]``, then one pass over the rest of ``order``
    per band and action; per band, one :class:`ActionLearning` per action.

    The bootstrap (every action on every bootstrap percept) is shared by the bands, so
    they differ only in the curiosity phase. ``RANDOM`` (an infinite band) is random
    choice: every percept of the stream, in order.
    """
    order = np.asarray(order, dtype=np.int64)
    if not 2 <= bootstrap_size <= order.size:
        raise ValueError(f"bootstrap of {bootstrap_size} from {order.size} percepts")
    boot, stream = order[:bootstrap_size], order[bootstrap_size:]
    y_boot = np.array(
        [[source.interact(i, a) for a in range(source.n_actions)] for i in boot], dtype=bool
    )
    X_boot = source.percepts(boot)
    chosen = _relieff_top(X_boot, y_boot, cp.n_features, lp.relieff_neighbors)
    out = {}
    for band in bands:
        out[band] = [
            _learn_action(source, a, boot, y_boot[:, a], chosen[a], stream, band, cp, lp)
            for a in range(source.n_actions)
        ]
    return out


def _learn_action(source, action, boot, y_boot, chosen, stream, band, cp, lp) -> ActionLearning:
    items, outcomes = list(boot), list(y_boot)
    selected = chosen
    selections = [(len(items), selected)]
    model, fits, models = None, 0, []
    curious = math.isfinite(band)

    def refit():
        nonlocal model, fits
        if selected.size == 0:  # one class so far: no features, no hyperplane
            model = None
            return
        X = source.percepts(np.array(items), selected)
        model = fit_linear(X, np.array(outcomes), selected, lp.svm_c)
        fits += 1
        models.append((len(items), model))

    def reselect():
        nonlocal selected, X_stream
        new = _relieff_top(
            source.percepts(np.array(items)),
            np.array(outcomes),
            cp.n_features,
            lp.relieff_neighbors,
        )[0]
        if new.size and not np.array_equal(new, selected):
            selected = new
            selections.append((len(items), selected))
            X_stream = source.percepts(stream, selected) if curious and selected.size else None

    X_stream = source.percepts(stream, selected) if curious and selected.size else None
    if curious:
        refit()
    since_fit = since_refresh = 0
    pos = 0
    while pos < stream.size:
        if not curious:
            take = np.arange(pos, stream.size)
        else:
            if model is None or model.weights is None:
                want = np.ones(stream.size - pos, dtype=bool)
            else:
                want = inside_band(model.decision(X_stream[pos:]), band)
            take = pos + np.flatnonzero(want)
        # Up to the next retrain (or ReliefF refresh): the model is fixed until then.
        room = cp.retrain_every - since_fit if curious else stream.size
        if cp.refresh_every:
            room = min(room, cp.refresh_every - since_refresh)
        needs_features = selected.size == 0
        if needs_features:
            room = 1  # a one-class start: look for the other class one interaction at a time
        take = take[:room]
        if take.size == 0:
            pos = stream.size
            break
        for k in take:
            items.append(int(stream[k]))
            outcomes.append(source.interact(int(stream[k]), action))
        pos = int(take[-1]) + 1 if take.size == room else stream.size
        since_fit += take.size
        since_refresh += take.size
        if needs_features and np.unique(outcomes).size == 2:
            reselect()
            since_fit = cp.retrain_every  # fit at once
        if cp.refresh_every and since_refresh >= cp.refresh_every:
            reselect()
            since_refresh = 0
        if curious and since_fit >= cp.retrain_every:
            refit()
            since_fit = 0
    return ActionLearning(
        action=action,
        band=band,
        n_bootstrap=len(boot),
        interacted=np.array(items, dtype=np.int64),
        outcomes=np.array(outcomes, dtype=bool),
        selections=selections,
        seen=len(boot) + (pos if curious else stream.size),
        fits=fits,
        models=models,
    )


def score(
    run: ActionLearning, features: np.ndarray, test: np.ndarray, y_test, budgets, C: float
) -> list[dict]:
    """Test accuracy of the SVM trained on the first n interactions, for each budget n
    (a learner that stopped short is scored with all it made: ``used`` < n)."""
    rows = []
    accuracy_of = {}
    for budget in budgets:
        if budget < run.n_bootstrap:
            continue
        n = min(int(budget), run.n_interactions)
        selected = run.selection_at(n)
        key = (n, selected.tobytes())
        if key not in accuracy_of:
            if selected.size == 0:
                constant = bool(run.outcomes[:n].mean() >= 0.5)
                predicted = np.full(len(test), constant)
            else:
                X = np.asarray(features[np.ix_(run.interacted[:n], selected)], dtype=np.float64)
                model = fit_linear(X, run.outcomes[:n], selected, C)
                predicted = model.predict(
                    np.asarray(features[np.ix_(test, selected)], dtype=np.float64)
                )
            accuracy_of[key] = float(np.mean(predicted == np.asarray(y_test, dtype=bool)))
        rows.append({"budget": int(budget), "used": n, "test_accuracy": accuracy_of[key]})
    return rows


def run_study(
    features: np.ndarray,
    labels: np.ndarray,
    action_names: Sequence[str],
    cp: CuriosityParams,
    lp: LearningParams,
    progress=None,
) -> pd.DataFrame:
    """Every seed x bootstrap size x (bands and random): one row per budget and action,
    with the learner's total interactions and the percepts it considered. The split is
    ``split_indices(n, seed, learning.n_test, learning.n_relief)``: the learners draw from
    its training part (the paper's 2000), every score is on its test part (the paper's
    1000 held out); the stream order is a permutation of the training part from the seed.
    """
    features = np.asarray(features)
    labels = np.asarray(labels, dtype=bool)
    rows = []
    for seed in cp.seeds:
        split, order = stream(len(labels), seed, lp)
        pool = split.train
        budgets = sorted({*cp.budgets, pool.size})  # the full pool: learning from all
        for size in cp.bootstrap_sizes:
            if progress is not None:
                progress(seed, size)
            t0 = time.perf_counter()
            oracle = EpisodeOracle(features, labels, pool)
            runs = learn(oracle, order, size, [*cp.band_widths, RANDOM], cp, lp)
            learn_s = time.perf_counter() - t0
            for band, per_action in runs.items():
                learner = "random" if band == RANDOM else "curiosity"
                for run in per_action:
                    a = run.action
                    for row in score(
                        run, features, split.test, labels[split.test, a], budgets, lp.svm_c
                    ):
                        rows.append(
                            {
                                "seed": seed,
                                "bootstrap": size,
                                "learner": learner,
                                "band": band if learner == "curiosity" else None,
                                "action": action_names[a],
                                **row,
                                "interactions": run.n_interactions,
                                "seen": run.seen,
                                "fits": run.fits,
                                "learn_s": learn_s,
                            }
                        )
    return pd.DataFrame(rows)


def stream(n: int, seed: int, lp: LearningParams):
    """(split, order): the protocol's split of ``n`` episodes for ``seed`` and the order in
    which its training part reaches the learner (a permutation drawn from the seed)."""
    split = split_indices(n, seed, lp.n_test, lp.n_relief)
    return split, np.random.default_rng([seed, 13]).permutation(split.train)


def live_table(
    runs: Sequence[ActionLearning],
    episodes: np.ndarray,
    action_names: Sequence[str],
    features: np.ndarray,
    labels: np.ndarray,
    test: np.ndarray,
    C: float,
) -> pd.DataFrame:
    """Per action of a live run (items ``i`` = dataset episodes ``episodes[i]``): the
    interactions made, whether every live outcome equals the dataset's recorded one, and
    the test accuracy of the SVM on them, scored on the dataset's test episodes."""
    rows = []
    for run in runs:
        a = run.action
        live_on = np.asarray(episodes)[run.interacted]
        mapped = dataclasses.replace(run, interacted=live_on)
        (scored,) = score(mapped, features, test, labels[test, a], [run.n_interactions], C)
        rows.append(
            {
                "action": action_names[a],
                "interactions": run.n_interactions,
                "percepts": run.seen,
                "as_recorded": bool(np.array_equal(run.outcomes, labels[live_on, a])),
                "test_accuracy": scored["test_accuracy"],
            }
        )
    return pd.DataFrame(rows)


def live_metrics(
    episodes: np.ndarray, interactions: int, view: pd.DataFrame, seconds: float
) -> dict:
    """``curiosity.json``'s ``live``: a live run's scenes, its environment steps, whether
    every action's live outcomes equal the recorded ones (``live_table``'s
    ``as_recorded``: the live source and the dataset are one experiment), its wall time."""
    return {
        "scenes": int(np.asarray(episodes).size),
        "interactions": int(interactions),
        "as_recorded": bool(view["as_recorded"].all()),
        "seconds": round(float(seconds), 1),
    }


def budget_within(curve: pd.Series, target: float, tolerance: float = 0.01):
    """The smallest budget (index of ``curve``) whose accuracy is within ``tolerance`` of
    ``target`` (or above it); None when none is."""
    ok = curve.index[curve.to_numpy() >= target - tolerance - 1e-12]
    return int(min(ok)) if len(ok) else None


def curves(table: pd.DataFrame) -> pd.DataFrame:
    """Mean and std over seeds of the accuracy averaged over actions, per learner
    (bootstrap, band) and budget; ``used``: mean interactions actually made."""
    per_seed = (
        table.assign(band=table["band"].fillna(-1.0))
        .groupby(["bootstrap", "learner", "band", "seed", "budget"], sort=True)
        .agg(test_accuracy=("test_accuracy", "mean"), used=("used", "mean"))
        .reset_index()
    )
    out = (
        per_seed.groupby(["bootstrap", "learner", "band", "budget"], sort=True)
        .agg(
            mean=("test_accuracy", "mean"),
            std=("test_accuracy", "std"),
            used=("used", "mean"),
        )
        .reset_index()
    )
    out["band"] = out["band"].where(out["band"] >= 0)
    return out


def curiosity_metrics(table: pd.DataFrame, cp: CuriosityParams, pool_size: int) -> dict:
    """The content of ``reports/metrics/curiosity.json``. The full-data accuracy is the SVM
    on all ``pool_size`` training episodes with the learners' features (the headline
    bootstrap's); ``budget_within_1pt``: the smallest scored budget at which the accuracy,
    averaged over actions and seeds, comes within one point of it, for the headline band
    (``band_widths[0]``) and for random choice (None where never reached)."""

    def r(x, n=4):
        return None if x is None or (isinstance(x, float) and math.isnan(x)) else round(x, n)

    lines = curves(table)
    full = table[(table["learner"] == "random") & (table["used"] == pool_size)]
    configs = []
    head_boot, head_band = cp.bootstrap_sizes[0], cp.band_widths[0]
    headline = {}
    for size in cp.bootstrap_sizes:
        here = full[full["bootstrap"] == size]
        target = float(here["test_accuracy"].mean())
        by_action = here.groupby("action", sort=False)["test_accuracy"].mean()
        rand = lines[(lines["bootstrap"] == size) & (lines["learner"] == "random")]
        random_budget = budget_within(rand.set_index("budget")["mean"], target)
        sub = table[table["bootstrap"] == size]
        for band in cp.band_widths:
            cur = lines[
                (lines["bootstrap"] == size)
                & (lines["learner"] == "curiosity")
                & (lines["band"] == band)
            ]
            runs = sub[(sub["learner"] == "curiosity") & (sub["band"] == band)]
            once = runs.drop_duplicates(["seed", "action"])
            per_action = {}
            for action in by_action.index:

                def action_curve(learner, b=band, action=action, sub=sub):
                    rows = sub[(sub["learner"] == learner) & (sub["action"] == action)]
                    if learner == "curiosity":
                        rows = rows[rows["band"] == b]
                    return rows.groupby("budget")["test_accuracy"].mean()

                per_action[action] = {
                    "full_data_accuracy": r(float(by_action[action])),
                    "budget_within_1pt": {
                        "curiosity": budget_within(action_curve("curiosity"), by_action[action]),
                        "random": budget_within(action_curve("random"), by_action[action]),
                    },
                    "interactions": r(
                        float(once[once["action"] == action]["interactions"].mean()), 1
                    ),
                }
            final = cur.iloc[-1]
            entry = {
                "bootstrap": int(size),
                "band": float(band),
                "full_data_accuracy": r(target),
                "budget_within_1pt": {
                    "curiosity": budget_within(cur.set_index("budget")["mean"], target),
                    "random": random_budget,
                },
                "interactions": {
                    "mean": r(float(once["interactions"].mean()), 1),
                    "std": r(float(once["interactions"].std(ddof=1)), 1),
                },
                "final_accuracy": {"mean": r(float(final["mean"])), "std": r(float(final["std"]))},
                "random_at_same_interactions": r(
                    _random_at(rand, float(once["interactions"].mean()))
                ),
                "per_action": per_action,
            }
            configs.append(entry)
            if size == head_boot and band == head_band:
                headline = entry
    return {
        "full_data_accuracy": headline["full_data_accuracy"],
        "budget_within_1pt": headline["budget_within_1pt"],
        "headline": {"bootstrap": int(head_boot), "band": float(head_band)},
        "pool_size": int(pool_size),
        "seeds": list(cp.seeds),
        "budgets": list(cp.budgets),
        "band_unit": "SVM margin: interact when |w.x + b| < band",
        "configs": configs,
        "learn_s": r(float(table.drop_duplicates(["seed", "bootstrap"])["learn_s"].sum()), 1),
    }


def _random_at(rand: pd.DataFrame, n: float) -> float:
    """Random choice's mean accuracy at ``n`` interactions, linearly between budgets."""
    x, y = rand["budget"].to_numpy(float), rand["mean"].to_numpy(float)
    return float(np.interp(n, x, y))
