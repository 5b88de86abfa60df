"""The room runs: the baselines behave as defined, every controller repeats bit for bit
from the same seed, the veto is an option, each learned run gets its own models, and the
metrics are computed."""

import dataclasses
import math
import sys

import cloudpickle
import numpy as np
import pandas as pd
import pytest

from tests.control.test_controller import ORDER, StubModel, StubModels, stubs
from traversa.control.baselines import (
    ObstacleAvoidanceController,
    RandomController,
    corridor_mask,
)
from traversa.control.controller import Controller, InPlaceTurns, wander
from traversa.experiments import wandering
from traversa.world.robot import make_actions
from traversa.world.room import room_walls
from traversa.world.scene import ObjectSpec
from traversa.world.sim import World

# The workers are other processes: they get the stub models by value.
cloudpickle.register_pickle_by_value(sys.modules[StubModels.__module__])


@pytest.fixture(scope="module")
def small(params):
    """A 60 x 60 image, a 2.5 m room of 6 objects, 6 actions per run, 2 rooms, every run
    in this process."""
    return dataclasses.replace(
        params,
        scanner=dataclasses.replace(params.scanner, rows=60, cols=60),
        room=dataclasses.replace(params.room, size_m=2.5, n_objects=6),
        wandering=dataclasses.replace(params.wandering, n_rooms=2, n_actions=6, workers=1),
    )


def sure(p) -> float:
    """A stub decision value above the margin, whatever params.yaml sets it to."""
    return p.wandering.decision_margin + 1.0


def obstacle_controller(p, rng=0):
    return ObstacleAvoidanceController(
        make_actions(p.actions),
        p.scanner,
        p.robot,
        p.wandering.obstacle_margin_m,
        p.wandering.obstacle_floor_m,
        rng=rng,
    )


def test_corridor_covers_the_arc_and_nothing_behind(params):
    actions = {a.name: a for a in make_actions(params.actions)}
    pts = np.array([[0.85, 0.0], [0.9, 0.45], [-0.5, 0.0], [0.5, -0.6]])
    assert corridor_mask(pts, actions["forward"], params.robot, 0.05).tolist() == [
        True,
        False,
        False,
        False,
    ]
    # left_60 ends about 0.6 m away at +60 deg: its end pose covers that point.
    end = 0.6 * np.array([math.cos(math.pi / 3), math.sin(math.pi / 3)])
    assert corridor_mask(end[None], actions["left_60"], params.robot, 0.05)[0]
    assert not corridor_mask(end[None], actions["forward"], params.robot, 0.05)[0]


def test_obstacle_avoidance_treats_a_sphere_as_an_obstacle(small, world):
    world.reset([ObjectSpec("sphere", 0.3, 0.8, 0.0)])
    d = obstacle_controller(small).decide(world)
    assert d.requested[0] == "forward" and d.afforded[0] is False and d.values[0] < 0
    assert d.executed != "forward" and not d.random_turn
    world.reset([])
    assert obstacle_controller(small).decide(world).executed == "forward"


class Before:
    """Records the object states before each action."""

    def __init__(self):
        self.states = []

    def before_action(self, world, step, decision):
        self.states.append((world.robot_pose(), world.object_states()))

    def after_action(self, world, step, decision, outcome):
        pass


def test_obstacle_avoidance_never_drives_into_a_seen_object(small):
    """Every executed afforded action's corridor ahead of the bumper is free of every
    object's centre (what lies there the scanner sees; beside and behind the robot it
    is blind, and a turn's swinging rear may still touch)."""
    actions = make_actions(small.actions)
    by_name = {a.name: a for a in actions}
    checked = 0
    for room, seed in wandering.rooms(small):
        with World(small.world, small.robot) as w:
            w.reset(room.objects, room.walls)
            before = Before()
            log = wander(w, obstacle_controller(small, seed), actions, 6, 0.9, 0, before)
        for row, (pose, states) in zip(log.steps.itertuples(), before.states, strict=True):
            if row.random_turn:
                continue
            x, y, yaw = pose
            c, s = math.cos(yaw), math.sin(yaw)
            rel = states[:, :2] - [x, y]
            local = np.column_stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]])
            ahead = local[:, 0] > small.robot.length_m / 2
            inside = corridor_mask(local, by_name[row.executed], small.robot, 0.0)
            assert not (ahead & inside).any(), (row.step, row.executed)
            checked += 1
    assert checked >= 3


def test_oracle_confirms_every_afforded_decision(small):
    runs = wandering.run_rooms(small, None, ["oracle"])
    for run in runs:
        steps = run.log.steps
        afforded = steps[~steps["random_turn"]]
        assert len(afforded) and afforded["success"].all()
        assert run.log.summary["confirmed"] == 1.0
        # A random turn only when the oracle found no action the physics lets through.
        for d in (d for d in run.log.decisions if d.random_turn):
            assert d.requested == ORDER and not any(d.afforded)


def test_random_controller_draws_all_actions(params, world):
    c = RandomController(make_actions(params.actions), rng=4)
    names = [c.decide(world).executed for _ in range(60)]
    assert set(names) == set(ORDER)


def log_columns(log):
    """The log without its timings."""
    return log.steps.drop(
        columns=["decide_s", "decide_cpu_s", "decide_scan_s", "decide_features_s"]
    )


@pytest.mark.parametrize("name", ["affordance", "oracle", "obstacle_avoidance", "random"])
def test_same_seed_gives_the_same_wander_log(small, name):
    models = stubs({"forward": -1.0, "left_20": -1.0, "right_20": sure(small)}, [5, 300])
    room, seed = wandering.rooms(small)[0]
    a, final_a = wandering.run_room(small, models, room, seed, name)
    b, final_b = wandering.run_room(small, models, room, seed, name)
    assert log_columns(a).equals(log_columns(b))
    np.testing.assert_array_equal(a.trajectory, b.trajectory)
    np.testing.assert_array_equal(final_a, final_b)


def test_a_plain_controller_that_affords_forward_stays_stuck_against_a_box(small, world):
    """What the veto option is for: without it, forward afforded forever means forward
    stopped by the box again and again, and the stuck streak says so."""
    box = [ObjectSpec("box", 0.4, 0.75, 0.0)]
    actions = make_actions(small.actions)
    models = stubs(dict.fromkeys(ORDER, sure(small)), [5])
    world.reset(box, room_walls(small.room))
    c = Controller(models, actions, small.scanner, small.features, rng=0)
    log = wander(world, c, actions, 4, small.actions.success_fraction)
    assert list(log.steps["executed"]) == ["forward"] * 4 and log.steps["stopped"].sum() >= 3
    assert log.summary["repeat_stops"] >= 2
    (episode,) = wandering.stuck_episodes(log)
    assert (
        episode["length"] >= 3 and episode["objects"] == [0] and episode["executed"] == ["forward"]
    )


def test_each_learned_controller_runs_its_own_models_and_veto(small):
    """A mapping gives each learned controller its model set; a plain model set serves
    every one; the default runs take the variants whose models are given."""
    yes = stubs(dict.fromkeys(ORDER, sure(small)), [5])
    no = stubs(dict.fromkeys(ORDER, -1.0), [5])
    mapping = {"experienced": yes, "scenes_only": no}
    for name, kept in wandering.LEARNED.items():
        assert kept.name == name
        assert wandering.models_for(name, mapping) is mapping[kept.model_set]
        assert wandering.models_for(name, yes) is yes
        controller = wandering.make_controller(name, small, mapping, 0)
        assert controller.veto_stopped is kept.veto
        margin = small.wandering.decision_margin if kept.margin else 0.0
        assert controller.decision_margin == margin
        assert (controller.in_place is not None) is kept.turns
    assert wandering.LEARNED["affordance"].model_set == "experienced"
    assert wandering.LEARNED["affordance_as_paper"].model_set == "scenes_only"
    runs = wandering.run_rooms(small, mapping, ["affordance", "affordance_as_paper"])
    turns = {r.controller: set(r.log.steps["random_turn"]) for r in runs}
    assert turns == {"affordance": {False}, "affordance_as_paper": {True}}
    default = [r.controller for r in wandering.run_rooms(small, yes) if r.room_index == 0]
    assert default == [
        *wandering.CONTROLLERS,
        "affordance_sign",
        "affordance_memoryless",
        "affordance_action_turns",
        "affordance_as_paper_plus_experience",
    ]
    with pytest.raises(ValueError, match="unknown 'greedy'"):
        wandering.make_controller("greedy", small, yes, 0)


def test_decision_economy_times_the_same_run_beside_the_full_perception(small):
    """The replay with the timer is the run without it, one row per decision, with the
    decision's own rays and grids (each once) and both perceptions' times."""
    models = stubs({"forward": -1.0, "left_20": -1.0, "right_20": sure(small)}, [5, 300])
    room_list = wandering.rooms(small)
    table, logs = wandering.decision_economy(small, models, room_list)
    for (room, seed), log in zip(room_list, logs, strict=True):
        plain, _ = wandering.run_room(small, models, room, seed, "affordance")
        assert log_columns(log).equals(log_columns(plain))
    assert len(table) == 2 * small.wandering.n_actions
    steps = pd.concat([log.steps for log in logs], ignore_index=True)
    np.testing.assert_array_equal(table["rays"], steps["rays"])
    np.testing.assert_array_equal(table["requests"], steps["requested"].map(len))
    assert (table["full_scan_ms"] > 0).all() and (table["full_features_ms"] > 0).all()
    assert (table["scan_ms"] + table["features_ms"] <= table["decision_ms"] + 1e-9).all()
    summary = wandering.decision_economy_summary(table)
    assert summary["decisions"] == len(table)
    assert summary["mean_rays"] == round(table["rays"].mean(), 1)
    # A measured figure: on tiny images a loaded machine may make it negative; only its
    # definition is checked here (benchmarks/bench_decision.py measures it).
    assert math.isfinite(summary["scan_time_saving"]) and summary["scan_time_saving"] < 1.0


def test_metrics_have_mean_and_std_per_controller(small):
    models = StubModels([StubModel(n, [5], sure(small) if n == "forward" else -1.0) for n in ORDER])
    runs = wandering.run_rooms(small, models)
    metrics = wandering.wandering_metrics(small, runs)
    assert list(metrics["controllers"]) == list(wandering.CONTROLLERS)
    assert list(metrics["variants"]) == [
        "affordance_sign",
        "affordance_memoryless",
        "affordance_action_turns",
        "affordance_as_paper_plus_experience",
    ]
    assert "deviations" not in metrics  # the scenes-only variants were not run
    assert set(metrics["stuck"]) == {"affordance", *metrics["variants"]}
    for entry in metrics["controllers"].values():
        for key in ("distance_m", "actions", "stops", "pushes", "random_turns", "confirmed"):
            assert set(entry[key]) == {"mean", "std"}
        assert entry["actions"] == {"mean": 6.0, "std": 0.0}
    assert metrics["room"]["n_objects"] == 6 and metrics["wandering"]["n_rooms"] == 2
    assert metrics["controllers"]["oracle"]["confirmed"]["mean"] == 1.0


def test_veto_remedy_never_asks_an_action_stopped_since_the_last_success(small, world):
    """With ``veto_stopped``, once forward and then left_20 are stopped neither is asked
    again until an action succeeds; off by default."""
    box = [ObjectSpec("box", 0.4, 0.75, 0.0), ObjectSpec("box", 0.4, 0.6, 0.45)]
    actions = make_actions(small.actions)
    models = stubs(dict.fromkeys(ORDER, sure(small)), [5])
    world.reset(box, room_walls(small.room))
    c = Controller(models, actions, small.scanner, small.features, rng=0, veto_stopped=True)
    log = wander(world, c, actions, 6, small.actions.success_fraction)
    s = log.steps
    vetoed = set()
    rows = zip(s["requested"], s["executed"], s["success"], strict=True)
    for requested, executed, success in rows:
        assert vetoed.isdisjoint(requested) and executed not in vetoed
        vetoed = set() if success else vetoed | {executed}
    assert list(s["executed"][:2]) == ["forward", "left_20"] and not s["success"][:2].any()
    assert s["requested"].iloc[2][0] == "right_20"
    assert Controller(models, actions, small.scanner, small.features).veto_stopped is False
    assert wandering.make_controller("affordance", small, models, 0).veto_stopped


def test_two_workers_make_the_runs_of_one_and_the_timed_runs_stay_here(small):
    """The untimed runs on a 2-process cluster are the bits of the runs made here, in the
    same order; the ``affordance`` runs are made in this process, after the others: only
    they asked this process's models (a worker asks its own copy)."""
    names = ["oracle", "affordance", "random", "affordance_sign", "obstacle_avoidance"]
    values = {"forward": -1.0, "left_20": -1.0, "right_20": sure(small)}
    one = wandering.run_rooms(small, stubs(values, [5, 300]), names)
    two_params = dataclasses.replace(
        small, wandering=dataclasses.replace(small.wandering, workers=2)
    )
    models, called = stubs(values, [5, 300]), []
    two = wandering.run_rooms(two_params, models, names, lambda i, n: called.append((i, n)))
    keys = [(i, n) for i in range(2) for n in names]
    assert [(r.room_index, r.controller) for r in one] == keys
    assert [(r.room_index, r.controller) for r in two] == keys
    for a, b in zip(one, two, strict=True):
        # Exact reprs: a NaN in a tuple (the random controller's values) equals itself
        # only as the same object, which a pickled copy is not.
        same = log_columns(a.log).map(repr).equals(log_columns(b.log).map(repr))
        assert same, (a.room_index, a.controller)
        np.testing.assert_array_equal(a.log.trajectory, b.log.trajectory)
        np.testing.assert_array_equal(a.final_states, b.final_states)
    untimed = [wandering.run_table(r).drop(columns="mean_decide_ms") for r in (one, two)]
    assert untimed[0].equals(untimed[1])
    timed = [k for k in keys if k[1] in wandering.TIMED]
    assert called == [k for k in keys if k not in timed] + timed
    asked = sum(len(models[n].seen) for n in models.names)
    here = [r for r in two if r.controller in wandering.TIMED]
    assert asked == sum(r.log.steps["requested"].map(len).sum() for r in here) > 0
    assert wandering.decision_times(two)["decisions"] == 2 * small.wandering.n_actions


#: The learned controllers as they were written before ``deviations``: name -> (model
#: set, veto, margin, turns in place). The flags must build these very controllers.
LEGACY = {
    "affordance": ("experienced", True, True, True),
    "affordance_sign": ("experienced", True, False, True),
    "affordance_memoryless": ("experienced", False, True, True),
    "affordance_scenes_only": ("scenes_only", True, True, True),
    "affordance_action_turns": ("experienced", True, True, False),
    "affordance_as_paper": ("scenes_only", False, False, False),
}


@pytest.mark.parametrize("name", list(LEGACY))
def test_deviation_flags_build_the_controllers_the_names_stood_for(small, world, name):
    """Each named controller, built from its ``Deviations``, decides bit for bit as the
    controller its legacy tuple built by hand, in a tiny room; forward's value sits
    between 0 and the margin, so the margin changes the run, and the two model sets
    differ, so the model set does."""
    between = small.wandering.decision_margin / 2
    mapping = {
        "experienced": stubs({"forward": between, "left_20": sure(small)}, [5, 300]),
        "scenes_only": stubs({"forward": sure(small), "right_20": between}, [5, 300]),
    }
    model_set, veto, margin, in_place = LEGACY[name]
    room, run_seed = wandering.rooms(small)[0]
    w = small.wandering
    by_hand = Controller(
        mapping[model_set],
        make_actions(small.actions),
        small.scanner,
        small.features,
        rng=np.random.default_rng(run_seed),
        veto_stopped=veto,
        decision_margin=w.decision_margin if margin else 0.0,
        in_place=InPlaceTurns(*w.turn_in_place_deg, small.actions.duration_s) if in_place else None,
    )
    world.reset(room.objects, room.walls)
    args = (make_actions(small.actions), w.n_actions, small.actions.success_fraction)
    expected = wander(world, by_hand, *args, w.record_every)
    log, _ = wandering.run_room(small, mapping, room, run_seed, name, world)
    assert log_columns(log).map(repr).equals(log_columns(expected).map(repr))
    np.testing.assert_array_equal(log.trajectory, expected.trajectory)


def test_the_added_deviations_run_beside_the_others_and_fill_the_table(small):
    """With both model sets, the default runs hold each deviation added alone, and the
    metrics' ``deviations`` holds each one's deltas against the robot it changes."""
    mapping = {
        "experienced": stubs({"left_20": sure(small)}, [5]),
        "scenes_only": stubs({"forward": sure(small)}, [5]),
    }
    quick = dataclasses.replace(small, wandering=dataclasses.replace(small.wandering, n_actions=2))
    runs = wandering.run_rooms(quick, mapping)
    metrics = wandering.wandering_metrics(quick, runs)
    added = [f"affordance_as_paper_plus_{n}" for n in ("experience", "margin", "veto", "turns")]
    assert list(metrics["variants"])[-4:] == added
    d = metrics["deviations"]
    means = {**metrics["controllers"], **metrics["variants"]}
    veto = d["veto"]["added_to_paper"]
    assert veto["stops"] == means["affordance_as_paper_plus_veto"]["stops"]["mean"]
    assert veto["stops_delta"] == round(
        veto["stops"] - means["affordance_as_paper"]["stops"]["mean"], 4
    )
