"""An honest "cannot tell": a model's answer from features some of which are unknown.

A grid with too few known pixels has NaN features (``traversa.perception.features``).
Each model reads only its relevant grids, so what it can say depends on how many of
those are known: its *known share*, the share of its relevant grids with features.

The rule, per action, fixed before any number was measured:

- known share below ``KNOWN_SHARE_MIN``: unknown (``afforded`` None), whatever the
  decision; a view of almost nothing is no view;
- otherwise the decision is bounded over every value the unknown features could take
  within the model's training range (its min-max scaler maps that range to [0, 1]):
  ``w . s + b`` is smallest with each unknown scaled feature at 0 where its weight is
  positive and at 1 where it is negative, largest the other way. Afforded when even the
  smallest value is above the margin, not afforded when even the largest is at or below
  it, and unknown when the unknown features could tip it either way.

With every relevant feature known both bounds are the model's own decision, bit for bit,
so the simulator's answers are unchanged. A controller treats unknown as not afforded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Below this share of its relevant grids known, an action is unknown: half its grids.
#: Measured in the missing-data study (``traversa.experiments.missing_data``): a cloud
#: decimated to 15% of its points keeps every grid known, a depth camera's field of view
#: the grids ahead and none of the wide turns'.
KNOWN_SHARE_MIN = 0.5


@dataclass(frozen=True)
class Answer:
    """One action's answer to one view."""

    name: str
    afforded: bool | None
    """True, False, or None: cannot tell."""
    decision: float | None
    """The model's decision value where every relevant feature is known, else None."""
    bounds: tuple[float, float]
    """The smallest and largest decision the unknown features allow (both ``decision``
    where every feature is known; NaN where the known share is too small to bound)."""
    known_share: float
    """The share of the model's relevant grids that are known."""

    def to_dict(self) -> dict:
        def rounded(v):
            return None if v is None or not np.isfinite(v) else round(float(v), 6)

        return {
            "name": self.name,
            "afforded": self.afforded,
            "decision": rounded(self.decision),
            "decision_bounds": [rounded(b) for b in self.bounds],
            "known_share": round(self.known_share, 4),
        }


def known_share(model, features_subset, per_grid: int) -> float:
    """The share of ``model``'s relevant grids whose features (``features_subset``, in
    the model's feature order) are known; 1 for a model that reads no feature."""
    indices = np.asarray(model.feature_indices)
    if indices.size == 0:
        return 1.0
    x = np.asarray(features_subset, dtype=np.float64)
    grids, where = np.unique(indices // per_grid, return_inverse=True)
    unknown_grid = np.zeros(len(grids), dtype=bool)
    np.logical_or.at(unknown_grid, where, np.isnan(x))
    return float(1.0 - unknown_grid.mean())


def decision_bounds(model, features_subset) -> tuple[float, float]:
    """(smallest, largest) decision of a linear model over the values its NaN features
    could take within its training range; the decision twice where none is NaN."""
    unknown = np.isnan(np.asarray(features_subset))
    if not unknown.any():
        value = float(model.decision(features_subset))
        return value, value
    x = np.asarray(features_subset, dtype=np.float64)
    scaled = (x - model.scaler_min) / model.scaler_range
    known_part = float(scaled[~unknown] @ model.weights[~unknown]) + model.intercept
    w = model.weights[unknown]
    return known_part + float(np.minimum(w, 0).sum()), known_part + float(np.maximum(w, 0).sum())


def answer(model, features_subset, per_grid: int, margin: float = 0.0) -> Answer:
    """The rule of the module docstring, for one model and its relevant features."""
    share = known_share(model, features_subset, per_grid)
    if share < KNOWN_SHARE_MIN:
        return Answer(model.name, None, None, (float("nan"), float("nan")), share)
    low, high = decision_bounds(model, features_subset)
    afforded = True if low > margin else False if high <= margin else None
    decision = low if low == high else None
    return Answer(model.name, afforded, decision, (low, high), share)


def cautious_decision(model, features_subset, per_grid: int) -> float:
    """The value a controller acts on: the smallest decision the unknown features allow
    (the model's own decision where all are known), NaN where too little is known, so
    that ``value > margin`` is True only where the action is afforded whatever the
    unknown holds."""
    if not np.isnan(np.asarray(features_subset)).any():
        return float(model.decision(features_subset))
    if known_share(model, features_subset, per_grid) < KNOWN_SHARE_MIN:
        return float("nan")
    return decision_bounds(model, features_subset)[0]


def answers(model_set, feature_vector, per_grid: int, margin: float = 0.0) -> list[Answer]:
    """Every action's :class:`Answer` to one full feature vector (NaN where unknown)."""
    x = np.asarray(feature_vector)
    if x.shape != (model_set.n_features,):
        raise ValueError(
            f"expected a feature vector of shape ({model_set.n_features},), got {x.shape}"
        )
    return [answer(m, x[m.feature_indices], per_grid, margin) for m in model_set.models]


def cautious_decisions(model_set, feature_vector, per_grid: int) -> np.ndarray:
    """(actions,) ``cautious_decision`` of every model for one full feature vector: the
    model set's own ``decisions`` where nothing is unknown (the same bits)."""
    x = np.asarray(feature_vector)
    if not np.isnan(x).any():
        return model_set.decisions(x[None, :])[0]
    return np.array(
        [cautious_decision(m, x[m.feature_indices], per_grid) for m in model_set.models]
    )
