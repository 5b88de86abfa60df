"""Shared fixtures: default and tiny parameters, one reusable world, a hand-made model file."""

from pathlib import Path

import numpy as np
import pytest

from traversa.config import Params, load_params
from traversa.learning.models import AffordanceModel, ModelSet, params_fingerprint, save_models
from traversa.perception import features
from traversa.world.sim import World

TINY_PARAMS = Path(__file__).parent / "params_tiny.yaml"


@pytest.fixture(scope="session")
def params() -> Params:
    return Params()


@pytest.fixture(scope="session")
def tiny_params() -> Params:
    return load_params(TINY_PARAMS)


@pytest.fixture(scope="module")
def world(params):
    """A Bullet world with the default parameters, one per test module."""
    w = World(params.world, params.robot)
    yield w
    w.close()


@pytest.fixture(scope="session")
def model_file(tmp_path_factory):
    """Two hand-made models on the mean range of the central grid ahead: 'forward' is
    afforded when that grid is far (>1.5 m), 'never' never is."""
    p = Params()
    table = features.feature_index_table(p.scanner, p.features)
    # The grid straight ahead and a little below the horizon: where a box 0.8 m ahead is.
    row, col = 17, 14
    mean_index = int(
        table.index[(table.grid_row == row) & (table.grid_col == col) & (table.kind == "mean")][0]
    )
    one = np.array([mean_index])
    models = (
        AffordanceModel("forward", 0.0, one, np.zeros(1), np.ones(1), np.array([1.0]), -1.5),
        AffordanceModel("never", 20.0, one, np.zeros(1), np.ones(1), np.array([0.0]), -1.0),
    )
    path = tmp_path_factory.mktemp("models") / "affordances.json"
    save_models(path, ModelSet(models, len(table), params_fingerprint(p)))
    return path
