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


def test_a_reach_of_the_main_scenes_is_the_main_datasets_head(tiny_params, tmp_path, monkeypatch):
    """A sweep point that makes the main dataset's episodes is not generated again: its
    rows are the main dataset's first ones, equal to a generation of its own."""
    from traversa.experiments.episodes import generate

    reach = tiny_params.scenes.distance_max_m
    params = dataclasses.replace(
        tiny_params,
        episodes=dataclasses.replace(tiny_params.episodes, out_dir=str(tmp_path / "main")),
        scene_sweep=dataclasses.replace(
            tiny_params.scene_sweep,
            distance_max_m=(reach,),
            n_episodes=tiny_params.episodes.n_episodes - 4,
            out_dir=str(tmp_path / "sweep"),
        ),
    )
    generate(params, out_dir=params.episodes.out_dir, workers=1, progress=False)
    p = sweep.sweep_params(params, reach)
    own = tmp_path / "own"
    generate(p, out_dir=own, workers=1, progress=False)
    head = sweep.main_dataset_head(params, p)
    generated = dataset.load_dataset(own, p)
    np.testing.assert_array_equal(head.features, generated.features)
    np.testing.assert_array_equal(head.labels, generated.labels)
    assert head.episodes["episode"].tolist() == generated.episodes["episode"].tolist()

    def no_generation(*args, **kwargs):
        raise AssertionError("the main dataset's reach was generated again")

    monkeypatch.setattr("traversa.experiments.episodes.generate", no_generation)
    results = sweep.run_sweep(params, workers=1, progress=False)
    assert not sweep.dataset_dir(params, reach).exists()
    expected = sweep.evaluate(generated, params, reach)
    np.testing.assert_array_equal(results.test_accuracy, expected.test_accuracy)
    other = dataclasses.replace(p, scenes=dataclasses.replace(p.scenes, distance_max_m=reach - 0.1))
    assert sweep.main_dataset_head(params, other) is None
