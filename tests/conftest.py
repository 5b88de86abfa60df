"""Shared fixtures: the committed and the tiny parameters, one reusable world, a hand-made
model file.

The tests read the committed params.yaml, whatever it holds, and compute what they expect
from it; params_tiny.yaml is an overlay on it that makes every stage run in seconds.
"""

import atexit
import functools
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, settings

from traversa.config import Params, load_params, merge, read_yaml
from traversa.learning.models import AffordanceModel, ModelSet, params_fingerprint, save_models
from traversa.perception import features
from traversa.world.sim import World

# The fuzz tests' budget: `ci` (the default, the whole fuzz file in well under a minute)
# or, by hand, HYPOTHESIS_PROFILE=long. No deadline: the machine is shared, so one slow
# example is no failure; a hang is bounded by the examples' sizes.
_FUZZ = {"deadline": None, "suppress_health_check": [HealthCheck.function_scoped_fixture]}
settings.register_profile("ci", max_examples=25, derandomize=True, **_FUZZ)
settings.register_profile("long", max_examples=2000, **_FUZZ)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

PARAMS_YAML = Path(__file__).parent.parent / "params.yaml"
TINY_OVERLAY = Path(__file__).parent / "params_tiny.yaml"


@functools.cache
def committed_params() -> Params:
    """params.yaml, for module-level constants (fixtures take ``params``)."""
    return load_params(PARAMS_YAML)


def committed_models_current(section: str = "learning") -> None:
    """Skip unless the committed models of ``section`` (learning or experience) were learned
    with params.yaml as it stands: after an edit of params.yaml they are stale until
    ``dvc repro``, and a test of what they decide has nothing to test."""
    from traversa.experiments.experience import models_fingerprint
    from traversa.learning.models import ModelError, load_models, params_fingerprint

    params = committed_params()
    fingerprint = (
        models_fingerprint(params) if section == "experience" else params_fingerprint(params)
    )
    path = Path(__file__).parent.parent / getattr(params, section).models_path
    try:
        load_models(path, params, fingerprint)
    except ModelError as error:
        pytest.skip(f"the committed models are stale for params.yaml ({error}); run dvc repro")


def write_params(path: Path, overlay_text: str) -> Path:
    """A complete params file at ``path``: params.yaml with the YAML ``overlay_text`` merged
    over it, for the command line and the notebooks, which read one file."""
    merged = merge(read_yaml(PARAMS_YAML), yaml.safe_load(overlay_text) or {})
    path.write_text(yaml.safe_dump(merged, sort_keys=False))
    return path


_TINY_DIR = Path(tempfile.mkdtemp(prefix="traversa-tiny-"))
atexit.register(shutil.rmtree, _TINY_DIR, ignore_errors=True)
#: The tiny parameters as one complete file (params.yaml + params_tiny.yaml).
TINY_PARAMS = write_params(_TINY_DIR / "params.yaml", TINY_OVERLAY.read_text())


@pytest.fixture(scope="session")
def params() -> Params:
    return committed_params()


@pytest.fixture(scope="session")
def tiny_params() -> Params:
    return load_params(PARAMS_YAML, overlay=TINY_OVERLAY)


@pytest.fixture(scope="module")
def world(params):
    """A Bullet world with the committed parameters, one per test module."""
    w = World(params.world, params.robot)
    yield w
    w.close()


@pytest.fixture(scope="session")
def model_file(tmp_path_factory, params):
    """Hand-made models, one per action, on the mean range of the central grid ahead:
    'forward' is afforded when that grid is far (>1.5 m), the other actions never are."""
    p = params
    table = features.feature_index_table(p.scanner, p.features)
    # The grid straight ahead and a little below the horizon: where a box 0.8 m ahead is.
    row, col = 17, 14
    mean_index = int(
        table.index[(table.grid_row == row) & (table.grid_col == col) & (table.kind == "mean")][0]
    )
    one = np.array([mean_index])
    forward, *others = zip(p.actions.names, p.actions.headings_deg, strict=True)
    models = (
        AffordanceModel(*forward, one, np.zeros(1), np.ones(1), np.array([1.0]), -1.5),
        *(
            AffordanceModel(name, heading, one, np.zeros(1), np.ones(1), np.array([0.0]), -1.0)
            for name, heading in others
        ),
    )
    path = tmp_path_factory.mktemp("models") / "affordances.json"
    save_models(path, ModelSet(models, len(table), params_fingerprint(p)))
    return path
