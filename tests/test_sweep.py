"""The scene-reach sweep: one dataset per reach, drawn to that reach, evaluated per seed,
reused when complete, and refused when the reach is impossible."""

import dataclasses
import json
import math

import numpy as np
import pytest

from tests.conftest import PARAMS_YAML
from traversa.config import ConfigError, load_params
from traversa.experiments import sweep
from traversa.storage import dataset


@pytest.fixture(scope="module")
def swept(tiny_params, tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    params = dataclasses.replace(
        tiny_params,
        scene_sweep=dataclasses.replace(tiny_params.scene_sweep, out_dir=str(root / "sweep")),
    )
    return params, sweep.run_sweep(params, workers=1, progress=False)


def test_one_row_per_reach_seed_and_action(swept):
    params, results = swept
    s = params.scene_sweep
    assert len(results) == len(s.distance_max_m) * len(s.seeds) * len(params.actions.names)
    assert sorted(results.distance_max_m.unique()) == list(s.distance_max_m)
    on_disk = sweep.dataset_dir(params, s.distance_max_m[0]).parent / "results.csv"
    assert on_disk.exists() and on_disk.read_text().count("\n") == len(results) + 1
    assert results.test_accuracy.between(0, 1).all()


def test_each_dataset_is_drawn_to_its_reach(swept):
    params, _ = swept
    for d in params.scene_sweep.distance_max_m:
        p = sweep.sweep_params(params, d)
        data = dataset.load_dataset(sweep.dataset_dir(params, d), p)
        assert data.features.shape[0] == params.scene_sweep.n_episodes
        reach = max(
            math.hypot(o["x"], o["y"])
            for scene in data.episodes["scene"]
            for o in json.loads(scene)["objects"]
        )
        assert reach <= d + 1e-3


def test_a_second_run_reuses_the_datasets(swept, monkeypatch):
    params, first = swept

    def no_generation(*args, **kwargs):
        raise AssertionError("a complete sweep dataset was generated again")

    monkeypatch.setattr("traversa.experiments.episodes.generate", no_generation)
    again = sweep.run_sweep(params, workers=1, progress=False)
    np.testing.assert_array_equal(again.test_accuracy, first.test_accuracy)


def test_summary_has_one_row_per_reach(swept):
    params, results = swept
    table = sweep.summary(results)
    assert list(table.distance_max_m) == list(params.scene_sweep.distance_max_m)
    assert table.majority_accuracy.between(0.5, 1).all()


def test_a_reach_inside_the_inner_radius_is_refused(tmp_path):
    bad = tmp_path / "params.yaml"
    bad.write_text("scene_sweep:\n  distance_max_m: [0.2, 1.0]\n")
    with pytest.raises(ConfigError, match="scene_sweep.distance_max_m"):
        load_params(PARAMS_YAML, overlay=bad)
