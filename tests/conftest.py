"""Shared fixtures: default and tiny parameters, and one reusable world."""

from pathlib import Path

import pytest

from traversa.config import Params, load_params

TINY_PARAMS = Path(__file__).parent / "params_tiny.yaml"


@pytest.fixture(scope="session")
def params() -> Params:
    return Params()


@pytest.fixture(scope="session")
def tiny_params() -> Params:
    return load_params(TINY_PARAMS)
