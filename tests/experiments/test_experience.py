"""The robot's own experience: walks through training rooms are labeled by the physics
from the very state the robot is in, repeat bit for bit whatever the number of workers,
are split by whole walks, and their models are checked against their parameters."""

import dataclasses
import json

import numpy as np
import pytest

from tests.conftest import PARAMS_YAML
from tests.test_cli import run_cli
from traversa.config import ConfigError, load_params
from traversa.experiments import experience
from traversa.experiments.episodes import generate
from traversa.learning.models import ModelError
from traversa.storage import dataset
from traversa.world.robot import make_actions
from traversa.world.room import sample_room
from traversa.world.sim import World

FILES = ("features.npz", "episodes.parquet", "outcomes.parquet", "meta.json")


@pytest.fixture(scope="module")
def walk_params(tiny_params):
    return experience.experience_params(tiny_params)


def make_walks(tiny_params, out, workers):
    return generate(
        experience.experience_params(tiny_params),
        out_dir=out,
        workers=workers,
        progress=False,
        sampler=experience.walks_of(tiny_params),
    )


def test_walks_are_the_same_bytes_with_1_and_2_workers(tiny_params, tmp_path):
    for workers in (1, 2):
        make_walks(tiny_params, tmp_path / f"w{workers}", workers)
    for name in FILES:
        assert (tmp_path / "w1" / name).read_bytes() == (tmp_path / "w2" / name).read_bytes()
    meta = json.loads((tmp_path / "w1" / "meta.json").read_text())
    e = tiny_params.experience
    assert meta["n_episodes"] == e.n_rooms * e.steps_per_room
    assert meta["scene_sampler"]["sampler"] == "RoomWalks"


def test_a_walk_is_labeled_from_the_state_the_robot_is_in(tiny_params, walk_params):
    """The first state of a walk is the room as drawn: its labels are what each action
    does from a freshly built room. Later states are elsewhere: the robot moved."""
    walks = experience.walks_of(tiny_params)
    runner = walks.make_runner(walk_params)
    seed = 12345
    try:
        states = runner.run_chunk([seed] * walks.steps)
    finally:
        runner.close()
    layout, _ = np.random.SeedSequence(seed).spawn(2)
    room = sample_room(layout, tiny_params.room, tiny_params.robot)
    fresh = []
    with World(tiny_params.world, tiny_params.robot) as world:
        for action in make_actions(tiny_params.actions):
            world.reset(room.objects, room.walls)
            fresh.append(world.run_action(action, tiny_params.actions.success_fraction).success)
    assert states[0].success.tolist() == fresh
    assert [o.x for o in states[0].objects] == [o.x for o in room.objects]  # robot at origin
    moved = [abs(s.objects[0].x - states[0].objects[0].x) > 1e-6 for s in states[1:]]
    assert any(moved)
    assert all(s.seed == seed for s in states)


def test_mixed_moves_take_the_first_success_in_priority_order(tiny_params, walk_params):
    class Outcome:
        def __init__(self, success):
            self.success = success

    runner = experience.WalkRunner(
        walk_params, dataclasses.replace(experience.walks_of(tiny_params), policy="mixed")
    )
    try:
        names = [a.name for a in runner.actions]
        outcomes = [Outcome(n in ("right_20", "left_40")) for n in names]

        class Heads:  # rng.random() < 0.5: the informed move
            def random(self):
                return 0.0

        assert names[runner._next_move(outcomes, Heads())] == "right_20"
        rng = np.random.default_rng(0)
        picks = {names[runner._next_move(outcomes, rng)] for _ in range(200)}
        assert len(picks) == len(names)  # the other half: any action
    finally:
        runner.close()


def test_split_keeps_the_episodes_split_and_holds_out_whole_walks(tiny_params):
    from traversa.learning.training import split_indices

    p = dataclasses.replace(
        tiny_params,
        experience=dataclasses.replace(tiny_params.experience, n_rooms=10, test_share=0.3),
    )
    steps, n_ep, n_states = p.experience.steps_per_room, 12, 10 * p.experience.steps_per_room
    split = experience.combined_split(n_ep, n_states, p)
    every = np.concatenate(split)
    assert np.unique(every).size == every.size == n_ep + n_states
    paper = split_indices(n_ep, p.learning.split_seed, p.learning.n_test, p.learning.n_relief)
    for part, reference in zip(split, paper, strict=True):
        assert np.array_equal(part[part < n_ep], reference)
    parts = experience.test_parts(split, n_ep)
    test_walks = np.unique(parts["walks"] // steps)
    assert test_walks.size == 3
    assert parts["walks"].size == 3 * steps  # every state of a test walk, none other
    train = np.concatenate([split.relief, split.select])
    assert np.intersect1d((train[train >= n_ep] - n_ep) // steps, test_walks).size == 0
    with pytest.raises(ValueError, match="whole walks"):
        experience.combined_split(n_ep, n_states + 1, p)


def test_experienced_models_learn_and_are_checked_against_their_params(tmp_path, monkeypatch):
    from tests.conftest import TINY_PARAMS

    monkeypatch.chdir(tmp_path)
    (tmp_path / "params.yaml").write_text(TINY_PARAMS.read_text())
    for args in (
        ("generate", "--quiet"),
        ("generate", "--section", "experience", "--quiet"),
        ("learn", "--section", "experience", "--timings", "times.json"),
    ):
        proc = run_cli(*args, "--params", "params.yaml")
        assert proc.returncode == 0, proc.stderr
    assert "12 episodes and 12 walk states" in proc.stdout
    times = json.loads((tmp_path / "times.json").read_text())
    assert (
        f"actions in {times['total_s']:.1f} s (ReliefF {times['relieff_s']:.1f} s)" in proc.stdout
    )
    from traversa.config import load_params

    tiny = load_params("params.yaml")
    model_set = experience.load_experienced_models(tiny)
    assert model_set.names == [a.name for a in make_actions(tiny.actions)]
    other = dataclasses.replace(
        tiny, experience=dataclasses.replace(tiny.experience, test_share=0.5)
    )
    with pytest.raises(ModelError, match="other parameters"):
        experience.load_experienced_models(other)
    with pytest.raises(dataset.DatasetError, match="other parameters"):
        experience.load_walks(
            dataclasses.replace(tiny, room=dataclasses.replace(tiny.room, n_objects=5))
        )
    committed = load_params(PARAMS_YAML)
    assert committed.experience.models_path != committed.learning.models_path
    capped = dataclasses.replace(
        tiny, experience=dataclasses.replace(tiny.experience, max_features=2)
    )
    episodes = dataset.load_dataset(tiny.episodes.out_dir, tiny)
    result = experience.learn_with_experience(episodes, experience.load_walks(tiny), capped)
    assert set(result.search_curves()["m"]) <= {1, 2}
    assert max(a.n_selected for a in result.actions) <= 2


def test_accuracy_table_scores_each_model_set_on_each_part():
    from tests.control.test_controller import ORDER
    from traversa.learning.models import ConstantModel, ModelSet

    yes = ModelSet(tuple(ConstantModel(n, 0.0, True) for n in ORDER), n_features=6)
    labels = np.zeros((4, len(ORDER)), dtype=bool)
    labels[:3] = True
    features = np.zeros((4, 6), dtype=np.float32)
    table = experience.accuracy_table({"yes": yes}, {"walks": (features, labels)})
    assert set(table["accuracy"]) == {0.75} and set(table["balanced_accuracy"]) == {0.5}
    assert set(table["afforded_share"]) == {0.75}


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ({"policy": "greedy"}, "experience.policy: unknown 'greedy'"),
        ({"n_rooms": 2}, "experience.n_rooms: must be >= 3"),
        ({"test_share": 1.0}, "experience.test_share: must be in (0, 1)"),
        ({"max_features": 3}, "experience.max_features: 3 is below every"),
    ],
)
def test_bad_experience_params_are_named(section, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        load_params(PARAMS_YAML, overlay={"experience": section})


def test_held_out_parts_take_each_datasets_own_held_out_rows():
    from types import SimpleNamespace

    from traversa.learning.training import Split

    n_ep, n_states = 6, 4
    episodes = SimpleNamespace(
        features=np.arange(n_ep * 2, dtype=np.float32).reshape(n_ep, 2),
        labels=np.arange(n_ep)[:, None] % 2 == 0,
    )
    walks = SimpleNamespace(
        features=100 + np.arange(n_states * 2, dtype=np.float32).reshape(n_states, 2),
        labels=np.arange(n_states)[:, None] % 3 == 0,
    )
    # Combined indices: episodes first, then the walk states (as combined_split numbers them).
    split = Split(np.array([0, 1, 6]), np.array([2, 7]), np.array([9, 4, 3, 8]))
    parts = experience.held_out_parts(episodes, walks, experience.test_parts(split, n_ep))
    assert list(parts) == ["episodes", "walks"]
    np.testing.assert_array_equal(parts["episodes"][0], episodes.features[[3, 4]])
    np.testing.assert_array_equal(parts["episodes"][1], episodes.labels[[3, 4]])
    np.testing.assert_array_equal(parts["walks"][0], walks.features[[2, 3]])
    np.testing.assert_array_equal(parts["walks"][1], walks.labels[[2, 3]])
    episodes.features[:] = -1  # the parts are copies: the full datasets can be freed
    assert parts["episodes"][0].min() >= 0
