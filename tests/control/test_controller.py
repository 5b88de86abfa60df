"""The controller of Fig. 3: priorities and fallbacks, relevant-only perception equal to
the full one bit for bit, its ray and grid counts, and short deterministic wanders."""

import dataclasses

import numpy as np
import pytest

from traversa.config import Params
from traversa.control.controller import (
    Controller,
    InPlaceTurns,
    RelevantPerception,
    default_priorities,
    perceive_full,
    wander,
)
from traversa.experiments.episodes import sample_scene
from traversa.learning.models import ConstantModel
from traversa.perception import scanner
from traversa.perception.features import (
    feature_indices_of_grids,
    feature_layout,
    normal_halo_px,
    pixels_for_grids,
)
from traversa.world.robot import make_actions
from traversa.world.scene import ObjectSpec
from traversa.world.sim import World

ORDER = ["forward", "left_20", "right_20", "left_40", "right_40", "left_60", "right_60"]


class StubModel:
    """A model with chosen features and a fixed decision value; remembers its inputs."""

    def __init__(self, name, feature_indices=(), value=1.0):
        self.name = name
        self.feature_indices = np.asarray(feature_indices, dtype=np.int64)
        self.value = value
        self.seen = []

    def decision(self, x):
        self.seen.append(np.array(x, copy=True))
        return self.value


class StubModels:
    def __init__(self, models):
        self._models = {m.name: m for m in models}

    @property
    def names(self):
        return list(self._models)

    def __getitem__(self, name):
        return self._models[name]


def stubs(values, feature_indices=()):
    return StubModels([StubModel(n, feature_indices, values.get(n, -1.0)) for n in ORDER])


@pytest.fixture(scope="module")
def small(params):
    """Default parameters with a 60 x 60 image of 5 x 5 grids: fast where logic is tested."""
    return dataclasses.replace(
        params, scanner=dataclasses.replace(params.scanner, rows=60, cols=60)
    )


def controller(models, p: Params, rng=0, priorities=None, in_place=None):
    return Controller(
        models,
        make_actions(p.actions),
        p.scanner,
        p.features,
        priorities=priorities,
        rng=rng,
        in_place=in_place,
    )


def test_default_priorities_alternate_sides_from_forward(params):
    assert default_priorities(make_actions(params.actions)) == ORDER


def test_all_afforded_executes_forward_asking_only_it(small, world):
    world.reset([])
    models = stubs(dict.fromkeys(ORDER, 1.0), feature_indices=[5, 100])
    d = controller(models, small).decide(world)
    assert d.requested == ["forward"] and d.executed == "forward" and not d.random_turn
    assert d.afforded == [True] and d.values == [1.0]
    assert [len(models[n].seen) for n in ORDER] == [1, 0, 0, 0, 0, 0, 0]


def test_falls_back_to_the_next_afforded_action(small, world):
    world.reset([])
    models = stubs({"forward": -0.5, "left_20": 0.3, "right_20": 1.0})
    d = controller(models, small).decide(world)
    assert d.requested == ["forward", "left_20"] and d.executed == "left_20"
    assert d.values == [-0.5, 0.3] and d.afforded == [False, True] and not d.random_turn


def test_a_decision_margin_skips_the_unsure(small, world):
    """Above 0 but below the margin is not afforded: the next sure action is taken."""
    models = stubs({"forward": 0.3, "left_20": 0.8})
    sure = Controller(
        models, make_actions(small.actions), small.scanner, small.features, decision_margin=0.5
    )
    d = sure.decide(world)
    assert d.requested == ["forward", "left_20"] and d.afforded == [False, True]
    assert d.executed == "left_20"
    assert controller(models, small).decide(world).executed == "forward"  # the paper's sign


def test_configured_priorities_are_followed(small, world):
    world.reset([])
    models = stubs(dict.fromkeys(ORDER, 1.0))
    d = controller(models, small, priorities=["right_60", "forward"]).decide(world)
    assert d.requested == ["right_60"] and d.executed == "right_60"
    with pytest.raises(ValueError, match="not an action"):
        controller(models, small, priorities=["backward"])


def test_none_afforded_makes_a_reproducible_random_turn(small, world):
    world.reset([])
    models = stubs({})
    draws = []
    for _ in range(2):
        c = controller(models, small, rng=123)
        decisions = [c.decide(world) for _ in range(12)]
        assert all(d.requested == ORDER and d.random_turn for d in decisions)
        assert all(d.afforded == [False] * 7 for d in decisions)
        draws.append([d.executed for d in decisions])
    assert draws[0] == draws[1]
    assert set(draws[0]) <= set(ORDER[1:]) and len(set(draws[0])) > 1
    other = controller(models, small, rng=124)
    assert [other.decide(world).executed for _ in range(12)] != draws[0]
    assert all(d.turn is None for d in decisions)


def test_none_afforded_turns_in_place_by_a_drawn_angle(small, world):
    """With ``in_place``, a random turn is a turn on the spot: angles within the range, to
    both sides, the same for the same seed; an afforded action is still a named one."""
    world.reset([])
    in_place = InPlaceTurns(90.0, 180.0, small.actions.duration_s)
    angles = []
    for _ in range(2):
        c = controller(stubs({}), small, rng=5, in_place=in_place)
        decisions = [c.decide(world) for _ in range(40)]
        assert all(d.random_turn and d.executed == "turn_in_place" for d in decisions)
        angles.append(np.degrees([d.turn.spin_rad for d in decisions]))
    np.testing.assert_array_equal(angles[0], angles[1])
    assert np.all((np.abs(angles[0]) >= 90.0) & (np.abs(angles[0]) <= 180.0))
    assert (angles[0] > 0).any() and (angles[0] < 0).any()
    assert np.ptp(np.abs(angles[0])) > 45.0
    afforded = controller(stubs(dict.fromkeys(ORDER, 1.0)), small, in_place=in_place)
    d = afforded.decide(world)
    assert d.executed == "forward" and d.turn is None and not d.random_turn


def test_wander_runs_the_turn_in_place(small):
    """``wander`` runs a decision's turn in place: the robot turns on the spot."""
    w = World(small.world, small.robot)
    try:
        w.reset([])
        actions = make_actions(small.actions)
        in_place = InPlaceTurns(90.0, 90.0, small.actions.duration_s)
        c = Controller(stubs({}), actions, small.scanner, small.features, rng=1, in_place=in_place)
        log = wander(w, c, actions, 2, small.actions.success_fraction)
    finally:
        w.close()
    steps = log.steps
    assert list(steps["executed"]) == ["turn_in_place"] * 2 and steps["success"].all()
    assert (np.hypot(steps["x1"], steps["y1"]) < 0.05).all()
    turned = np.angle(np.exp(1j * (steps["yaw1"] - steps["yaw0"])), deg=True)
    np.testing.assert_allclose(np.abs(turned), 90.0, atol=15.0)


def corner_and_border_features(p: Params) -> np.ndarray:
    """Half the features of each corner grid, of border grids and of an interior one,
    shuffled: the windows clipped at the image's edges are where a subset could differ."""
    layout = feature_layout(p.scanner, p.features)
    r, c = layout.grid_rows, layout.grid_cols
    grids = [0, c - 1, (r - 1) * c, r * c - 1, 3, 2 * c, 3 * c - 1, (r - 1) * c + 2, c + 1]
    every = feature_indices_of_grids(np.array(grids), p.scanner, p.features).reshape(len(grids), -1)
    rng = np.random.default_rng(5)
    half = [rng.choice(per_grid, size=per_grid.size // 2, replace=False) for per_grid in every]
    return rng.permutation(np.concatenate(half))


@pytest.mark.parametrize("which", ["small", "params"])
def test_relevant_perception_equals_the_full_one_bit_for_bit(which, small, params, world):
    p = small if which == "small" else params
    indices = corner_and_border_features(p)
    models = StubModels([StubModel(n, indices, -1.0) for n in ORDER])
    c = controller(models, p, priorities=["forward", "left_20"])
    rng = np.random.default_rng(11)
    for _ in range(4):
        world.reset(sample_scene(rng, p.scenes, p.robot))
        full = perceive_full(world, p.scanner, p.features)
        d = c.decide(world)
        assert d.random_turn
        for name in ("forward", "left_20"):
            seen = models[name].seen[-1]
            assert seen.dtype == np.float32
            np.testing.assert_array_equal(seen, full[indices])
        assert (full[indices] < p.scanner.max_range_m).any()  # not an empty view


def test_relevant_perception_of_real_models_order(params, world):
    """A model's own (unsorted) order is kept, and sorted or not the values agree."""
    rng = np.random.default_rng(3)
    world.reset(sample_scene(rng, params.scenes, params.robot))
    full = perceive_full(world, params.scanner, params.features)
    indices = np.array([34000, 12, 20000, 13, 7, 35099])
    x = RelevantPerception(indices, params.scanner, params.features).perceive(world)
    np.testing.assert_array_equal(x, full[indices])


def test_rays_and_grids_counted(params, small, world):
    world.reset([])
    g = params.features.grid_px
    layout = feature_layout(params.scanner, params.features)
    interior = 5 * layout.grid_cols + 7
    one = RelevantPerception(interior * 39 + np.array([0, 4, 30]), params.scanner, params.features)
    h = normal_halo_px(params.features)  # each grid is cast with the ring its normals read
    assert (one.n_grids, one.n_rays, one.n_features) == (1, (g + 2 * h) ** 2, 3)
    assert (one.full_rays, one.full_grids) == (360 * 360, 900)
    corner = RelevantPerception([0, 1], params.scanner, params.features)
    assert (corner.n_grids, corner.n_rays) == (1, (g + h) ** 2)
    adjacent = RelevantPerception(
        [interior * 39, (interior + 1) * 39], params.scanner, params.features
    )
    assert (adjacent.n_grids, adjacent.n_rays) == (2, (g + 2 * h) * (2 * g + 2 * h))
    # A decision sums its requests' counts; a constant model costs nothing.
    models = StubModels(
        [ConstantModel("forward", 0.0, False), StubModel("left_20", [7 * 39], 1.0)]
        + [StubModel(n) for n in ORDER[2:]]
    )
    d = controller(models, small).decide(world)
    assert d.requested == ["forward", "left_20"] and d.executed == "left_20"
    assert d.rays_per_request == [0, (g + 2 * h) ** 2] and d.rays == (g + 2 * h) ** 2
    assert d.grids_per_request == [0, 1] and d.grids == 1 and d.time_s > 0


def test_a_decision_casts_each_pixel_and_computes_each_grid_once(params, small, world):
    """The second request reuses the pixels the first one cast and the grid it computed:
    it casts and computes only its other grid, and still sees what its own perception
    would."""
    rng = np.random.default_rng(5)
    world.reset(sample_scene(rng, small.scenes, small.robot))
    g = small.features.grid_px
    layout = feature_layout(small.scanner, small.features)
    a, b = 2 * layout.grid_cols + 1, 2 * layout.grid_cols + 2  # side by side
    forward = StubModel("forward", [a * 39 + 4], -1.0)
    left = StubModel("left_20", [a * 39 + 4, b * 39 + 30], 1.0)
    models = StubModels([forward, left] + [StubModel(n) for n in ORDER[2:]])
    d = controller(models, small).decide(world)
    assert d.requested == ["forward", "left_20"]
    both = len(pixels_for_grids([a, b], small.scanner, small.features))
    first = len(pixels_for_grids([a], small.scanner, small.features))
    assert first >= g * g and both > first
    assert d.rays_per_request == [first, both - first] and d.rays == both
    assert d.grids_per_request == [1, 1] and d.grids == 2
    alone = RelevantPerception(left.feature_indices, small.scanner, small.features)
    np.testing.assert_array_equal(left.seen[0], alone.perceive(world))


def test_constant_model_casts_no_ray(small, world, monkeypatch):
    world.reset([])

    def no_scan(*args, **kwargs):
        raise AssertionError("a constant model must not scan")

    monkeypatch.setattr(scanner, "scan", no_scan)
    models = StubModels([ConstantModel(n, 0.0, n == "left_20") for n in ORDER])
    d = controller(models, small).decide(world)
    assert d.executed == "left_20" and d.rays == 0 and d.grids == 0


def run_wander(p, objects, models, seed, n_steps, record_every=0):
    w = World(p.world, p.robot)
    try:
        w.reset(objects)
        actions = make_actions(p.actions)
        c = Controller(models, actions, p.scanner, p.features, rng=seed)
        return wander(w, c, actions, n_steps, p.actions.success_fraction, record_every)
    finally:
        w.close()


def test_wander_in_an_empty_scene_goes_forward(small):
    log = run_wander(small, [], stubs({"forward": 1.0}, [5]), 0, 3, record_every=16)
    s = log.summary
    assert s["actions"] == 3 and s["stops"] == 0 and s["random_turns"] == 0
    assert s["confirmed"] == 1.0 and s["pushes"] == 0
    assert 3 * 0.6 * 0.9 <= s["distance_m"] <= 3 * 0.6 * 1.1
    steps = log.steps
    assert list(steps["executed"]) == ["forward"] * 3
    # Each step starts where the last ended: the world is not reset.
    np.testing.assert_allclose(steps["x0"].to_numpy()[1:], steps["x1"].to_numpy()[:-1])
    assert steps["x1"].iloc[-1] > 1.5
    np.testing.assert_allclose(log.trajectory[0, 1:3], [0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(log.trajectory[-1, 1:], steps[["x1", "y1", "yaw1"]].iloc[-1])
    assert np.all(np.diff(log.trajectory[:, 0]) > 0)


def test_wander_counts_stops_at_a_box_and_is_deterministic(small):
    box = [ObjectSpec("box", 0.4, 0.75, 0.0)]
    models = stubs({"forward": 1.0}, [5])
    log = run_wander(small, box, models, 0, 3)
    s = log.summary
    assert s["actions"] == 3 and s["stops"] >= 1 and s["confirmed"] < 1.0
    assert s["touches"] >= 1 and log.steps["stopped"].sum() == s["stops"]
    # Nothing afforded: random turns, their outcomes recorded, the same for the same seed.
    a = run_wander(small, box, stubs({}), 7, 4)
    b = run_wander(small, box, stubs({}), 7, 4)
    assert a.summary["random_turns"] == 4 and np.isnan(a.summary["confirmed"])
    assert a.steps["confirmed"].isna().all() and a.steps["success"].notna().all()
    cols = ["executed", "x1", "y1", "yaw1", "success", "n_touched"]
    assert a.steps[cols].equals(b.steps[cols])
    np.testing.assert_array_equal(a.trajectory, b.trajectory)
