"""Table I: the single-object scenes, the 15 cases in the paper's order, one-class cases,
splits whose test episodes never influence a choice, and the table against the paper's."""

import dataclasses
import math

import numpy as np
import pytest

from tests.conftest import PARAMS_YAML
from traversa.config import SHAPES, ConfigError, load_params
from traversa.experiments import generalization, single_object
from traversa.learning.training import Split, run_on_split
from traversa.reporting import generalization_views
from traversa.storage.dataset import DatasetError


@pytest.fixture(scope="module")
def tiny_root(tmp_path_factory, tiny_params):
    root = tmp_path_factory.mktemp("generalization")
    single_object.generate_all(tiny_params, root=root, progress=False)
    return root


@pytest.fixture(scope="module")
def data(tiny_root, tiny_params):
    return single_object.load_all(tiny_params, tiny_root)


def test_fifteen_cases_in_the_papers_order():
    cases = generalization.training_cases()
    assert len(cases) == 15 == len(set(cases)) == len(generalization.PAPER_TABLE1)
    assert cases[:4] == [("box",), ("sphere",), ("cylinder_upright",), ("cylinder_lying",)]
    assert cases[4] == ("box", "sphere")  # case 5 of the paper: both classes, cylinders novel
    assert cases[5] == ("box", "cylinder_upright")  # case 6: non-traversable types only
    assert cases[9] == ("cylinder_upright", "cylinder_lying")
    assert cases[13] == ("sphere", "cylinder_upright", "cylinder_lying")
    assert cases[14] == SHAPES
    assert [len(c) for c in cases] == [1] * 4 + [2] * 6 + [3] * 4 + [4]
    names = generalization.paper_table()["trained_on"]
    assert names[0] == "box" and names.iloc[-1] == "box+sphere+cylinder_upright+cylinder_lying"


def test_the_sampler_puts_one_object_on_the_path_within_reach(params):
    g = params.generalization
    front = params.robot.length_m / 2
    for shape in SHAPES:
        sampler = single_object.scene_sampler(params, shape)
        rng = np.random.default_rng(5)
        for _ in range(200):
            (o,) = sampler(rng)
            assert o.shape == shape
            assert g.size_min_m <= o.size <= g.size_max_m
            assert 0 <= o.yaw_deg <= 180
            assert abs(o.y) <= g.lateral_max_m  # the centre is inside the robot's corridor
            assert g.lateral_max_m < params.robot.width_m / 2
            gap = o.x - o.footprint_radius() - front
            assert g.gap_min_m - 1e-3 <= gap <= g.gap_max_m + 1e-3
    # Met well before the distance the action needs for success, whatever the shape.
    assert g.gap_max_m + 0.1 < params.actions.success_fraction * params.actions.displacement_m


def test_the_sampler_is_deterministic_and_spreads_its_draws(params):
    sampler = single_object.scene_sampler(params, "cylinder_lying")
    first = [sampler(np.random.default_rng(s))[0] for s in range(100)]
    again = [sampler(np.random.default_rng(s))[0] for s in range(100)]
    assert first == again
    yaws = np.array([o.yaw_deg for o in first])
    assert len(set(first)) == 100  # every seed its own scene
    assert 0.3 < np.mean(np.abs(yaws - 90) < 45) < 0.7  # uniform: about half across the push


def test_one_dataset_per_shape_with_the_action_alone(data, tiny_params, tiny_root):
    g = tiny_params.generalization
    assert data.features.shape[0] == 4 * g.episodes_per_shape
    for shape in SHAPES:
        assert data.indices(shape).size == g.episodes_per_shape
    p = single_object.shape_params(tiny_params, "box")
    assert p.actions.names == ("forward",) and p.actions.headings_deg == (0.0,)
    seeds = single_object.shape_seeds(g.seed)
    assert len(set(seeds.values())) == 4
    # The physics labels the placements as the paper's semantics say.
    share = data.afforded_share()
    assert share["box"] == 0.0 and share["cylinder_upright"] == 0.0
    assert share["sphere"] == 1.0


def test_datasets_made_with_other_scene_ranges_are_refused(tiny_params, tiny_root):
    other = dataclasses.replace(
        tiny_params,
        generalization=dataclasses.replace(tiny_params.generalization, gap_max_m=0.25),
    )
    with pytest.raises(DatasetError, match="other parameters"):
        single_object.load_all(other, tiny_root)


def test_splits_hold_test_sets_apart_and_share_training_equally(data, tiny_params):
    g = tiny_params.generalization
    test, pool = generalization.test_sets(data, 1, g.n_test_per_shape)
    every_test = np.concatenate(list(test.values()))
    for number, case in enumerate(generalization.training_cases(), start=1):
        split = generalization.split_for_case(case, number, 1, test, pool, g.n_relief, g.n_select)
        assert split.relief.size == g.n_relief and split.select.size == g.n_select
        assert np.intersect1d(split.train, every_test).size == 0
        assert np.array_equal(split.test, every_test)
        counts = [np.sum(data.shape[split.train] == s) for s in case]
        assert set(data.shape[split.train]) == set(case)
        assert max(counts) - min(counts) <= 1
    for shape in SHAPES:
        assert np.all(data.shape[test[shape]] == shape)


def test_trained_on_spheres_only_predicts_traversable_everywhere(data, tiny_params):
    g = tiny_params.generalization
    test, pool = generalization.test_sets(data, 1, g.n_test_per_shape)
    split = generalization.split_for_case(("sphere",), 2, 1, test, pool, g.n_relief, g.n_select)
    row = generalization.run_case(data, split, tiny_params)
    assert row["model"] == "constant" and row["n_selected"] == 0
    for shape in SHAPES:
        assert row[f"{shape}_predicted_afforded"] == 1.0
    assert row["sphere"] == 1.0 and row["box"] == 0.0 and row["cylinder_upright"] == 0.0
    lying = data.labels[test["cylinder_lying"]]
    assert row["cylinder_lying"] == pytest.approx(lying.mean())


def test_dropping_columns_constant_in_training_changes_nothing(data, tiny_params):
    g = tiny_params.generalization
    test, pool = generalization.test_sets(data, 2, g.n_test_per_shape)
    split = generalization.split_for_case(SHAPES, 15, 2, test, pool, g.n_relief, g.n_select)
    row = generalization.run_case(data, split, tiny_params)
    full = run_on_split(
        data.features, data.labels[:, None], ["forward"], tiny_params.learning, split
    ).actions[0]
    assert row["model"] == "linear_svm"
    assert row["n_varying"] < data.features.shape[1]
    assert np.array_equal(row["selected"], full.selected)
    for shape in SHAPES:
        mask = data.shape[split.test] == shape
        expected = np.mean(full.test_afforded[mask] == data.labels[split.test][mask])
        assert row[shape] == expected


def test_test_episodes_never_influence_any_choice(data, tiny_params):
    """Leak detector: scramble every test episode's features and labels; the chosen
    features and models of every case are unchanged, only the scores move."""
    g = tiny_params.generalization
    test, pool = generalization.test_sets(data, 1, g.n_test_per_shape)
    every_test = np.concatenate(list(test.values()))
    rng = np.random.default_rng(4)
    leaked = dataclasses.replace(data, features=data.features.copy(), labels=data.labels.copy())
    leaked.features[every_test] = rng.random((every_test.size, data.features.shape[1])) * 5
    leaked.labels[every_test] = ~data.labels[every_test]
    changed = False
    for number, case in enumerate(generalization.training_cases(), start=1):
        split = generalization.split_for_case(case, number, 1, test, pool, g.n_relief, g.n_select)
        a = generalization.run_case(data, split, tiny_params)
        b = generalization.run_case(leaked, split, tiny_params)
        assert a["model"] == b["model"] and a["n_varying"] == b["n_varying"]
        assert np.array_equal(a["selected"], b["selected"])
        assert a["train_afforded_share"] == b["train_afforded_share"]
        changed |= any(a[s] != b[s] for s in SHAPES)
    assert changed


def test_table_is_deterministic_and_shaped_like_the_papers(data, tiny_params):
    first = generalization.run_table(data, tiny_params)
    second = generalization.run_table(data, tiny_params)
    table = generalization.table1(first)
    assert list(table.columns) == ["case", "trained_on", *SHAPES]
    assert table["case"].tolist() == list(range(1, 16))
    assert table.equals(generalization.table1(second))
    assert first.runs.drop(columns="selected").equals(second.runs.drop(columns="selected"))
    assert len(first.runs) == 15 * len(tiny_params.generalization.split_seeds)
    values = table[list(SHAPES)].to_numpy()
    assert np.all((0 <= values) & (values <= 100))
    # Trained on boxes only: a constant "not afforded" that is right on every box.
    assert table.loc[0, "box"] == 100.0 and table.loc[0, "sphere"] == 0.0
    metrics = generalization.metrics(first, data, tiny_params)
    assert set(metrics["pattern"]["one_class_cases"]) >= {1, 2, 3, 6}
    assert len(metrics["cases"]) == 15
    assert not math.isnan(metrics["mean_abs_difference_to_paper_pct_points"])
    band = generalization.lying_cylinder_band(data)
    assert band["episodes"].sum() == tiny_params.generalization.episodes_per_shape
    shares = band["afforded_share"].dropna()
    assert ((0 <= shares) & (shares <= 1)).all()
    text = generalization_views.table1_markdown(first, data, tiny_params)
    assert "(53.4)" in text and "± " in text


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ({"action": "jump"}, "generalization.action: 'jump' is not one of actions.names"),
        ({"episodes_per_shape": 10}, "generalization.episodes_per_shape: 10 is fewer than"),
        ({"gap_max_m": 0.01}, "generalization.gap_max_m: must be >= gap_min_m"),
        ({"split_seeds": [1]}, "generalization.split_seeds: needs at least two seeds"),
    ],
)
def test_bad_generalization_params_name_the_field(section, message):
    with pytest.raises(ConfigError, match=message):
        load_params(PARAMS_YAML, overlay={"generalization": section})


def test_split_of_the_wrong_kind_is_refused(data, tiny_params):
    bad = Split(np.array([0, 1]), np.array([1]), np.array([2]))
    with pytest.raises(ValueError, match="disjoint"):
        run_on_split(data.features, data.labels[:, None], ["forward"], tiny_params.learning, bad)
