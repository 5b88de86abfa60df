"""Shared fixtures: default and tiny parameters, and one reusable world."""

from pathlib import Path

import pytest

from traversa.config import Params, load_params
from traversa.sim import World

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
