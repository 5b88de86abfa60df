"""The seven learned affordance models: evaluation, and a safe JSON file format (no pickle).

A linear model is its feature indices, the min-max scaler fitted on its training data and
LibSVM's ``w`` and ``b``; a controller computes only ``feature_indices`` (perceptual economy).
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from traversa.config import Params
from traversa.errors import TraversaError, clip, read_document
from traversa.fingerprints import fingerprint
from traversa.perception.features import feature_layout
from traversa.storage.atomic import atomic_write
from traversa.storage.dataset import fingerprint as dataset_fingerprint

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "AffordanceModel",
    "ConstantModel",
    "ModelError",
    "ModelSet",
    "load_models",
    "params_fingerprint",
    "save_models",
]

FORMAT = "traversa-affordance-models"
FORMAT_VERSION = 1


class ModelError(TraversaError):
    """A model file that is missing, corrupt, of another version or inconsistent."""


def params_fingerprint(params: Params) -> str:
    """Hash of what makes the models: the dataset's parameters and the learning section."""
    return fingerprint(
        {"dataset": dataset_fingerprint(params), "learning": dataclasses.asdict(params.learning)}
    )


def _subset_2d(model, features_subset) -> tuple[np.ndarray, bool]:
    """The model's features as an (n, k) float64 array, and whether the input was 1-D."""
    x = np.asarray(features_subset, dtype=np.float64)
    single = x.ndim == 1
    x = np.atleast_2d(x)
    k = len(model.feature_indices)
    if x.ndim != 2 or x.shape[1] != k:
        raise ValueError(
            f"model {model.name!r} expects {k} features (its feature_indices), got shape "
            f"{np.shape(features_subset)}"
        )
    return x, single


@dataclass(frozen=True, eq=False)
class AffordanceModel:
    """A linear SVM on min-max scaled relevant features: decision = w . scaled(x) + b.

    ``w`` and ``b`` are LibSVM's (sklearn's ``coef_[0]`` and ``intercept_[0]`` with classes
    ordered False, True), so a positive decision means afforded, as ``SVC.predict``.
    """

    name: str
    heading_deg: float
    feature_indices: np.ndarray
    """Indices into the full feature vector, in the order ``decision`` expects them."""
    scaler_min: np.ndarray
    """Per-feature minimum over the training data."""
    scaler_range: np.ndarray
    """Per-feature max - min over the training data; 1 for constant columns."""
    weights: np.ndarray
    intercept: float

    def scale(self, features_subset) -> np.ndarray:
        x, _ = _subset_2d(self, features_subset)
        return (x - self.scaler_min) / self.scaler_range

    def decision(self, features_subset) -> np.ndarray | float:
        """Signed distance-like value per row of ``features_subset`` (n, k) or (k,)."""
        x, single = _subset_2d(self, features_subset)
        value = ((x - self.scaler_min) / self.scaler_range) @ self.weights + self.intercept
        return float(value[0]) if single else value

    def afforded(self, features_subset) -> np.ndarray | bool:
        value = self.decision(features_subset)
        return bool(value > 0) if np.ndim(value) == 0 else value > 0


@dataclass(frozen=True, eq=False)
class ConstantModel:
    """The model of a one-class training set: no SVM can be trained, so predict that class.

    Needs no features; its decision is +1 (afforded) or -1 everywhere, so that the sign
    convention of :class:`AffordanceModel` holds.
    """

    name: str
    heading_deg: float
    constant: bool
    """The only class seen in training: True = afforded."""

    @property
    def feature_indices(self) -> np.ndarray:
        return np.zeros(0, dtype=np.int64)

    def decision(self, features_subset) -> np.ndarray | float:
        x = np.asarray(features_subset)
        value = 1.0 if self.constant else -1.0
        if x.ndim <= 1:
            return value
        return np.full(x.shape[0], value)

    def afforded(self, features_subset) -> np.ndarray | bool:
        value = self.decision(features_subset)
        return bool(value > 0) if np.ndim(value) == 0 else value > 0


Model = AffordanceModel | ConstantModel


@dataclass(frozen=True, eq=False)
class ModelSet:
    """One model per action, in the actions' order, for feature vectors of ``n_features``."""

    models: tuple[Model, ...]
    n_features: int
    fingerprint: str = ""
    """``params_fingerprint`` of the parameters the models were learned with."""

    @property
    def names(self) -> list[str]:
        return [m.name for m in self.models]

    @property
    def feature_indices(self) -> np.ndarray:
        """Every feature some model needs: all a controller must compute."""
        parts = [m.feature_indices for m in self.models]
        return np.unique(np.concatenate(parts)) if parts else np.zeros(0, dtype=np.int64)

    def __getitem__(self, name: str) -> Model:
        for m in self.models:
            if m.name == name:
                return m
        raise KeyError(f"no model for action {name!r}; have {self.names}")

    def predict(self, feature_vector) -> dict[str, tuple[bool, float]]:
        """Per action: (afforded, decision value) for one full feature vector.

        Parameters
        ----------
        feature_vector : array_like of shape (n_features,)
            ``perception.compute_features`` of a range image.

        Returns
        -------
        dict of str to (bool, float)
            Action name -> (afforded: the decision value > 0, the SVM's decision value).

        Raises
        ------
        ValueError
            A vector of another length than the models were learned on.
        """
        x = np.asarray(feature_vector)
        if x.shape != (self.n_features,):
            raise ValueError(
                f"expected a feature vector of shape ({self.n_features},), got {x.shape}"
            )
        out = {}
        for m in self.models:
            value = float(m.decision(x[m.feature_indices]))
            out[m.name] = (value > 0, value)
        return out

    def decisions(self, features) -> np.ndarray:
        """(n, n_actions) decision values for a matrix of full feature vectors."""
        x = np.asarray(features)
        if x.ndim != 2 or x.shape[1] != self.n_features:
            raise ValueError(f"expected (n, {self.n_features}) features, got {x.shape}")
        columns = [
            np.broadcast_to(m.decision(x[:, m.feature_indices]), (x.shape[0],)) for m in self.models
        ]
        return np.stack(columns, axis=1) if columns else np.zeros((x.shape[0], 0))


def _model_to_json(m: Model) -> dict:
    if isinstance(m, ConstantModel):
        return {
            "name": m.name,
            "heading_deg": m.heading_deg,
            "kind": "constant",
            "constant": m.constant,
        }
    return {
        "name": m.name,
        "heading_deg": m.heading_deg,
        "kind": "linear_svm",
        "feature_indices": [int(i) for i in m.feature_indices],
        "scaler_min": [stored(v) for v in m.scaler_min],
        "scaler_range": [stored(v) for v in m.scaler_range],
        "weights": [stored(v) for v in m.weights],
        "intercept": stored(m.intercept),
    }


#: Significant digits of every float a learning stage writes. BLAS kernels sum in an order
#: that depends on the CPU, so a weight or threshold computed on another machine differs
#: in its last digits (the 16th, measured); at 10 digits the files are the same bytes.
STORED_DIGITS = 10


def stored(value) -> float:
    """``value`` at ``STORED_DIGITS`` significant digits: what a model file holds."""
    return float(f"{float(value):.{STORED_DIGITS}g}")


def save_models(path: str | Path, model_set: ModelSet) -> None:
    """Write the models as one JSON file, atomically (temp file, then rename).

    Floats are rounded to ``STORED_DIGITS`` significant digits (the same bytes whatever
    the CPU's summation order) and written with ``repr``, so what is read back is exactly
    what was written.
    """
    document = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "n_features": int(model_set.n_features),
        "params_fingerprint": model_set.fingerprint,
        "decision": "w . ((x[feature_indices] - scaler_min) / scaler_range) + intercept > 0",
        "actions": [_model_to_json(m) for m in model_set.models],
    }
    text = json.dumps(document, indent=1, allow_nan=False) + "\n"
    atomic_write(Path(path), lambda tmp: tmp.write_text(text))


def _array(entry: dict, key: str, where: str, dtype) -> np.ndarray:
    value = entry.get(key)
    if not isinstance(value, list):
        raise ModelError(f"{where}: {key!r} missing or not a list")
    try:
        array = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError, OverflowError):
        raise ModelError(f"{where}: {key!r} holds non-numbers") from None
    if array.ndim != 1:
        raise ModelError(f"{where}: {key!r} must be a flat list")
    if dtype is np.float64 and not np.all(np.isfinite(array)):
        raise ModelError(f"{where}: {key!r} holds non-finite values")
    return array


def _indices(entry: dict, where: str, n_features: int) -> np.ndarray:
    """Feature indices as written: integers (a float would be truncated to another
    feature) in [0, n_features), checked before numpy sees them (10**30 overflows it)."""
    value = entry.get("feature_indices")
    if not isinstance(value, list):
        raise ModelError(f"{where}: 'feature_indices' missing or not a list")
    for k, i in enumerate(value):
        if isinstance(i, bool) or not isinstance(i, int):
            raise ModelError(f"{where}: feature_indices[{k}] is {clip(i)}, not an integer")
        if not 0 <= i < n_features:
            raise ModelError(
                f"{where}: feature_indices[{k}] = {clip(i)} is outside [0, {n_features})"
            )
    return np.asarray(value, dtype=np.int64)


def _model_from_json(entry, where: str, n_features: int) -> Model:
    if not isinstance(entry, dict):
        raise ModelError(f"{where}: expected an object")
    name, heading = entry.get("name"), entry.get("heading_deg")
    if not isinstance(name, str) or not name:
        raise ModelError(f"{where}: 'name' missing")
    if (
        not isinstance(heading, int | float)
        or isinstance(heading, bool)
        or not math.isfinite(heading)
    ):
        raise ModelError(f"{where}: 'heading_deg' missing or not a number")
    kind = entry.get("kind")
    if kind == "constant":
        if not isinstance(entry.get("constant"), bool):
            raise ModelError(f"{where}: 'constant' must be true or false")
        return ConstantModel(name=name, heading_deg=float(heading), constant=entry["constant"])
    if kind != "linear_svm":
        raise ModelError(f"{where}: unknown kind {clip(kind)}")
    indices = _indices(entry, where, n_features)
    scaler_min = _array(entry, "scaler_min", where, np.float64)
    scaler_range = _array(entry, "scaler_range", where, np.float64)
    weights = _array(entry, "weights", where, np.float64)
    k = indices.size
    if not scaler_min.size == scaler_range.size == weights.size == k:
        raise ModelError(
            f"{where}: {k} feature indices but {scaler_min.size} scaler_min, "
            f"{scaler_range.size} scaler_range and {weights.size} weights"
        )
    if k == 0:
        raise ModelError(f"{where}: a linear model needs at least one feature")
    if np.unique(indices).size != k:
        raise ModelError(f"{where}: repeated feature indices")
    if not np.all(scaler_range > 0):
        raise ModelError(f"{where}: scaler_range must be > 0")
    intercept = entry.get("intercept")
    if (
        not isinstance(intercept, int | float)
        or isinstance(intercept, bool)
        or not math.isfinite(intercept)
    ):
        raise ModelError(f"{where}: 'intercept' missing or not a number")
    return AffordanceModel(
        name=name,
        heading_deg=float(heading),
        feature_indices=indices,
        scaler_min=scaler_min,
        scaler_range=scaler_range,
        weights=weights,
        intercept=float(intercept),
    )


def _check_against(path, params: Params, models: tuple[Model, ...], n_features: int) -> None:
    """Models for exactly the parameters' actions (names, order, headings) and feature
    layout: a model file missing an action would leave it silently unanswered."""
    names, headings = list(params.actions.names), list(params.actions.headings_deg)
    have = [m.name for m in models]
    if have != names:
        raise ModelError(
            f"{path}: models for actions {clip(have)}, the parameters' actions are {names}"
        )
    for m, heading in zip(models, headings, strict=True):
        if m.heading_deg != heading:
            raise ModelError(
                f"{path}: action {m.name!r} has heading {m.heading_deg:g} deg,"
                f" the parameters say {heading:g}"
            )
    expected = feature_layout(params.scanner, params.features).n_features
    if n_features != expected:
        raise ModelError(
            f"{path}: 'n_features' is {n_features}, the parameters' feature layout has {expected}"
        )


def load_models(
    path: str | Path,
    params: Params | None = None,
    expected_fingerprint: str | tuple[str, ...] | None = None,
) -> ModelSet:
    """Read and check a model file; with ``params``, also demand their fingerprint
    (``expected_fingerprint``, or one of several, if given, else
    ``params_fingerprint(params)``).

    With ``params``, the file must hold one model per action of ``params.actions``, in
    order, for their feature layout. Every problem is a one-line :class:`ModelError`
    that names the file.

    Parameters
    ----------
    path : str or Path
        A model file written by ``save_models`` (``traversa learn``).
    params : Params, optional
        The parameters the models must have been learned with.
    expected_fingerprint : str or tuple of str, optional
        The fingerprint(s) accepted instead of ``params_fingerprint(params)``.

    Returns
    -------
    ModelSet
        One model per action; ``ModelSet.predict`` decides a feature vector.

    Raises
    ------
    ModelError
        An unreadable or malformed file, or models learned with other parameters.
    """
    path = Path(path)
    document = read_document(path, ModelError, hint="; run the learning stage")
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise ModelError(f"{path}: not a traversa model file")
    if document.get("format_version") != FORMAT_VERSION:
        raise ModelError(
            f"{path}: format version {clip(document.get('format_version'))}, expected {FORMAT_VERSION}"
        )
    n_features = document.get("n_features")
    if not isinstance(n_features, int) or isinstance(n_features, bool) or n_features < 1:
        raise ModelError(f"{path}: 'n_features' missing or not a positive integer")
    actions = document.get("actions")
    if not isinstance(actions, list) or not actions:
        raise ModelError(f"{path}: 'actions' missing or empty")
    models = tuple(
        _model_from_json(entry, f"{path}: actions[{i}]", n_features)
        for i, entry in enumerate(actions)
    )
    names = [m.name for m in models]
    if len(set(names)) != len(names):
        raise ModelError(f"{path}: repeated action names {clip(names)}")
    if params is not None:
        _check_against(path, params, models, n_features)
    fp = document.get("params_fingerprint", "")
    if not isinstance(fp, str):
        raise ModelError(f"{path}: 'params_fingerprint' must be a string")
    expected = expected_fingerprint or params_fingerprint(params) if params is not None else ()
    if params is not None and fp not in ((expected,) if isinstance(expected, str) else expected):
        raise ModelError(
            f"{path}: learned with other parameters than the given ones; re-run learning"
        )
    return ModelSet(models=models, n_features=n_features, fingerprint=fp)
