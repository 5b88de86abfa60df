"""Learning while wandering: the learners wander the training rooms only, the one-outcome
robot reads no outcome but its executed action's, the curves are the same bits on one
worker and on two, and the stage runs under the tiny parameters."""

import contextlib
import dataclasses
import inspect
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.conftest import TINY_PARAMS
from traversa.cli import main
from traversa.config import ConfigError, load_params
from traversa.experiments import learning_while_wandering as lww
from traversa.experiments import wander_learning, wandering
from traversa.experiments.episodes import generate
from traversa.experiments.experience import (
    load_experienced_models,
    load_walks,
    training_rooms,
)
from traversa.learning.models import load_models
from traversa.learning.protocol_files import load_protocol
from traversa.learning.training import run_on_split, split_indices
from traversa.reporting import lww_views
from traversa.storage.dataset import load_dataset
from traversa.world.sim import World


@pytest.fixture(scope="module")
def workspace(tmp_path_factory, tiny_params):
    """The tiny episodes, the paper's and the deployed models, as the stage reads them."""
    root = tmp_path_factory.mktemp("lww")
    shutil.copy(TINY_PARAMS, root / "params.yaml")
    (root / "dvc.yaml").write_text("stages: {}\n")
    generate(tiny_params, out_dir=root / tiny_params.episodes.out_dir, workers=1, progress=False)
    with contextlib.chdir(root):
        assert main(["learn", "--params", "params.yaml"]) == 0
        experience = ["--params", "params.yaml", "--section", "experience"]
        assert main(["generate", *experience, "--quiet"]) == 0
        assert main(["learn", *experience]) == 0
    return root


def inputs(root: Path, params):
    episodes = load_dataset(root / params.episodes.out_dir, params)
    paper = root / params.learning.models_path
    weights = load_protocol(paper.parent)[0]
    return episodes, load_models(paper, params), load_experienced_models(params, root), weights


def same_model(m, n) -> bool:
    a, b = dataclasses.asdict(m), dataclasses.asdict(n)
    return a.keys() == b.keys() and all(
        a[k] == b[k] if isinstance(a[k], str) else np.array_equal(a[k], b[k], equal_nan=True)
        for k in a
    )


def with_workers(params, workers: int):
    section = dataclasses.replace(params.learning_while_wandering, workers=workers)
    return dataclasses.replace(params, learning_while_wandering=section)


def test_a_round_never_labels_a_state_of_the_evaluation_rooms(workspace, monkeypatch):
    params = load_params(workspace / "params.yaml")
    wandered = []
    real = lww.wander_training

    def spy(world, p, chain, models, room, key):
        wandered.append((chain, room))
        return real(world, p, chain, models, room, key)

    monkeypatch.setattr(lww, "wander_training", spy)
    study = lww.run_study(params, *inputs(workspace, params))
    lw = params.learning_while_wandering
    chains = [c for c, _ in wandered]
    assert chains.count("privileged") == lw.rounds * lw.rooms_per_round
    assert chains.count("one_outcome") == lw.one_outcome_steps // lw.steps_per_room
    training = training_rooms(params)
    final = [room for room, _ in wandering.rooms(lww.with_rooms(params, lw.final_rooms))]
    assert lw.final_rooms > params.wandering.n_rooms
    for _, room in wandered:
        assert any(lww.same_room(room, t) for t in training)
        assert not any(lww.same_room(room, e) for e in final)
    # ... and the scoring runs are the evaluation rooms', from notebook 04's seeds: every
    # point in 04's rooms, the last point of each curve in the final rooms too.
    runs = study.runs
    assert sorted(runs["room"].unique()) == list(range(lw.final_rooms))
    beyond = runs[runs["room"] >= params.wandering.n_rooms]
    assert set(beyond["curve"]) == {"oracle", "deployed", *lww.CHAINS}
    for curve, rows in beyond.groupby("curve"):
        assert set(rows["step"]) == {runs[runs["curve"] == curve]["step"].max()}
        assert sorted(rows["room"]) == list(range(params.wandering.n_rooms, lw.final_rooms))


class SpyWorld(World):
    """A world that counts its snapshots and logs every action it runs."""

    def __init__(self, *args):
        super().__init__(*args)
        self.snapshots, self.ran = 0, []

    def save_state(self):
        self.snapshots += 1
        return super().save_state()

    def run_action(self, action, success_fraction, record_every=0):
        outcome = super().run_action(action, success_fraction, record_every)
        self.ran.append((action.name, bool(outcome.success)))
        return outcome


def test_the_one_outcome_learner_cannot_read_another_outcome(workspace):
    params = load_params(workspace / "params.yaml")
    params = dataclasses.replace(
        params,
        learning_while_wandering=dataclasses.replace(params.learning_while_wandering, epsilon=0.5),
    )
    _, scenes_only, _, _ = inputs(workspace, params)
    room = training_rooms(params)[0]
    names = list(params.actions.names)
    with SpyWorld(params.world, params.robot) as world:
        got = lww.wander_training(world, params, "one_outcome", scenes_only, room, (1, 0, 0))
        # No snapshot: nothing but the executed action was ever run from a state.
        assert world.snapshots == 0
        assert len(world.ran) == 3
        executed = [(n, s) for n, s in world.ran if n in names]
        assert [(names[a], bool(s)) for a, s in zip(got.action, got.success, strict=True)] == (
            executed
        )
        assert got.features.shape == (len(executed), scenes_only.n_features)
        # The privileged learner, by contrast, snapshots every state it labels.
        world.ran.clear()
        labelled = lww.wander_training(world, params, "privileged", scenes_only, room, (0, 0, 0))
        assert world.snapshots == 3 and labelled.labels.shape == (3, len(names))
    # The learner's input holds one outcome per state and nothing else to read.
    fields = [f.name for f in dataclasses.fields(wander_learning.Outcomes)]
    assert fields == ["features", "action", "success"]
    learner = inspect.signature(wander_learning.learn_one_outcome).parameters
    assert list(learner) == ["episodes", "outcomes", "weights", "params"]


def test_the_one_outcome_learner_reads_an_action_only_where_it_was_executed(workspace):
    """Flipping the outcome of states where an action was not executed cannot exist; flipping
    those where it was changes only that action's training data."""
    params = load_params(workspace / "params.yaml")
    episodes, _, _, weights = inputs(workspace, params)
    rng = np.random.default_rng(1)
    n = 12
    outcomes = wander_learning.Outcomes(
        rng.random((n, episodes.features.shape[1])).astype(np.float32),
        np.repeat([0, 1], n // 2),
        rng.random(n) < 0.5,
    )
    a = wander_learning.learn_one_outcome(episodes, outcomes, weights, params)
    flipped = dataclasses.replace(
        outcomes, success=np.where(outcomes.action == 1, ~outcomes.success, outcomes.success)
    )
    b = wander_learning.learn_one_outcome(episodes, flipped, weights, params)
    # Actions never executed learn from the episodes alone: the same models.
    names = params.actions.names
    for name in (names[0], *names[2:]):
        assert same_model(a[name], b[name])


def test_one_seed_gives_the_same_curves_on_one_worker_and_on_two(workspace):
    params = load_params(workspace / "params.yaml")
    given = inputs(workspace, params)
    one = lww.run_study(with_workers(params, 1), *given)
    two = lww.run_study(with_workers(params, 2), *given)
    pd.testing.assert_frame_equal(one.runs, two.runs, check_exact=True)
    assert lww.study_metrics(params, one) == lww.study_metrics(params, two)
    for chain in lww.CHAINS:
        x, y = one.models[chain], two.models[chain]
        assert all(same_model(m, n) for m, n in zip(x.models, y.models, strict=True))
    assert one.wandered == two.wandered


def test_the_stage_runs_under_tiny_params(workspace):
    times = "reports/metrics/learning_while_wandering_times.json"
    with contextlib.chdir(workspace):
        assert main(["wander-learn", "--params", "params.yaml", "--quiet", "--timings", times]) == 0
    seconds = json.loads((workspace / times).read_text())
    assert set(seconds) == {
        "engine_s",
        "relearn_privileged_s",
        "tuning_s",
        "relearn_one_outcome_s",
        "final_rooms_s",
    }
    assert all(v >= 0 for v in seconds.values()) and seconds["engine_s"] > 0
    params = load_params(workspace / "params.yaml")
    lw = params.learning_while_wandering
    metrics = json.loads(
        (workspace / "reports" / "metrics" / "learning_while_wandering.json").read_text()
    )
    rounds = metrics["privileged"]["rounds"]
    assert [r["labelled_states"] for r in rounds] == [
        i * lw.rooms_per_round * lw.steps_per_room for i in range(lw.rounds + 1)
    ]
    steps = [c["steps"] for c in metrics["one_outcome"]["checkpoints"]]
    assert steps == list(range(0, lw.one_outcome_steps + 1, lw.relearn_every))
    assert [c["steps"] for c in metrics["random_walks"]["checkpoints"]] == steps
    for point in (*rounds, *metrics["one_outcome"]["checkpoints"]):
        assert point["stops"] >= 0 and point["distance_m"] >= 0
    assert metrics["oracle"]["stops"] >= 0 and "distance_m" in metrics["deployed"]
    # Beside each privileged round, as many states of today's random walks.
    beside = metrics["random_walks_privileged"]["rounds"]
    assert [r["labelled_states"] for r in beside] == [r["labelled_states"] for r in rounds]
    table = pd.read_csv(workspace / "reports" / "tables" / "learning_while_wandering.csv")
    assert set(table["curve"]) == {"oracle", "deployed", "round_0", *lww.CHAINS, lww.WALKS}
    # The curves are means over 04's rooms; the final points over the final rooms, and
    # the targets are judged on those.
    n, final = params.wandering.n_rooms, metrics["final"]
    last = table[(table["curve"] == "privileged") & (table["step"] == lw.rounds)]
    assert rounds[-1]["stops"] == round(last[last["room"] < n]["stops"].mean(), 4)
    assert final["rooms"] == lw.final_rooms == len(last)
    assert final["privileged"]["stops"] == round(last["stops"].mean(), 4)
    oracle = table[table["curve"] == "oracle"]
    assert final["oracle"]["stops"] == round(oracle["stops"].mean(), 4) and len(oracle) == len(last)
    assert metrics["targets"] == lww.targets(final)
    view = lww_views.final_table(metrics).set_index("learner")
    assert set(view.index) == {*lww.CHAINS, lww.WALKS, "oracle", "deployed"}
    assert view.loc["privileged", f"stops, {lw.final_rooms} rooms"] == final["privileged"]["stops"]
    assert view.loc["privileged", f"stops, {n} rooms"] == rounds[-1]["stops"]
    assert view.loc["oracle", f"stops, {n} rooms"] == metrics["oracle"]["stops"]
    load_models(
        workspace / lw.models_path, params, lww.models_fingerprint(params)
    )  # the last round's models, checked against their parameters


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"rounds": 7, "rooms_per_round": 5, "steps_per_room": 100}, "over max_labelled_states"),
        ({"relearn_every": 5, "steps_per_room": 3}, "not whole wanders"),
        ({"one_outcome_steps": 10, "relearn_every": 6, "steps_per_room": 3}, "not a multiple"),
        ({"rooms_per_round": 1}, "rooms_per_round"),
        ({"steps_per_room": 5, "relearn_every": 10, "one_outcome_steps": 10}, "the experience's"),
        ({"margins": [1.5, 1.0]}, "strictly increasing"),
        ({"band": -1}, "band"),
        ({"final_rooms": 1}, "fewer than wandering.n_rooms"),
    ],
)
def test_the_section_refuses_what_the_rounds_cannot_do(change, message):
    with pytest.raises(ConfigError, match=message):
        load_params(TINY_PARAMS, overlay={"learning_while_wandering": change})


def test_the_random_walks_beside_are_their_first_states(workspace):
    params = load_params(workspace / "params.yaml")
    walks = load_walks(params, workspace)
    e = params.experience
    got = wander_learning.walks_like(walks, 2, 3, e.steps_per_room)
    rows = [0, 1, 2, e.steps_per_room, e.steps_per_room + 1, e.steps_per_room + 2]
    assert np.array_equal(got.features, walks.features[rows])
    assert np.array_equal(got.labels, walks.labels[rows])
    with pytest.raises(ValueError, match="walks"):
        wander_learning.walks_like(walks, e.n_rooms + 1, 3, e.steps_per_room)


def test_a_ranking_made_before_stands_in_for_relieff(workspace):
    """``run_on_split(weights=...)``, the one-outcome learner's: the ranking given is the
    ranking used (the same models as ReliefF's own, another ranking other weights)."""
    params = load_params(workspace / "params.yaml")
    walks = load_walks(params, workspace)
    split = split_indices(len(walks.features), 1, 4, 4)
    args = (walks.features, walks.labels, walks.actions, params.learning, split, 1)
    plain = run_on_split(*args)
    given = run_on_split(*args, weights=plain.weights)
    assert np.array_equal(given.weights, plain.weights)
    assert all(
        same_model(a.model, b.model) for a, b in zip(plain.actions, given.actions, strict=True)
    )
    other = run_on_split(*args, weights=-plain.weights)
    assert np.array_equal(other.weights, -plain.weights) and plain.weights.any()


def test_every_walk_learned_again_is_the_deployed_models(workspace):
    """Where the random walks beside a round are every walk, whole, the study scores the
    deployed models in their place (``is_every_walk``): they are the same models."""
    params = load_params(workspace / "params.yaml")
    e = params.experience
    lw = dataclasses.replace(
        params.learning_while_wandering,
        steps_per_room=e.steps_per_room,
        relearn_every=e.steps_per_room,
        one_outcome_steps=e.steps_per_room,
    )
    params = dataclasses.replace(params, learning_while_wandering=lw)
    episodes, _, deployed, _ = inputs(workspace, params)
    walks = load_walks(params, workspace)
    every = wander_learning.walks_like(walks, e.n_rooms, e.steps_per_room, e.steps_per_room)
    assert lww.is_every_walk(every, walks, params)
    again = wander_learning.learn_privileged(episodes, every, params)
    assert all(same_model(m, n) for m, n in zip(again.models, deployed.models, strict=True))
    fewer = wander_learning.walks_like(walks, e.n_rooms - 1, e.steps_per_room, e.steps_per_room)
    assert not lww.is_every_walk(fewer, walks, params)


def test_curious_exploration_acts_only_on_an_action_its_models_are_unsure_of(workspace):
    params = load_params(workspace / "params.yaml")
    _, scenes_only, _, _ = inputs(workspace, params)
    names = list(params.actions.names)
    room = training_rooms(params)[0]
    inner = wandering.make_controller("affordance", params, scenes_only, 3)
    with World(params.world, params.robot) as world:
        world.reset(room.objects, room.walls)
        # The band's members are the actions whose full-scan decision lies inside it.
        for band, want in ((1e9, names), (1e-9, [])):
            exploring = lww.Exploring(inner, names, 1.0, np.random.default_rng(0), band)
            assert exploring.unsure(world) == want
        exploring = lww.Exploring(inner, names, 1.0, np.random.default_rng(1), 1.0)
        seen = []
        real = exploring.unsure
        exploring.unsure = lambda w: seen.append(real(w)) or seen[-1]
        executed = [exploring.decide(world).executed for _ in range(12)]
        for name, unsure in zip(executed, seen, strict=True):
            assert name in (unsure or names)
        # Uniform exploration (band 0) never perceives for its choice.
        uniform = lww.Exploring(inner, names, 1.0, np.random.default_rng(1), 0.0)
        uniform.unsure = lambda w: pytest.fail("perceived with band 0")
        assert all(uniform.decide(world).executed in names for _ in range(5))


def test_the_margin_chosen_is_the_most_cautious_that_keeps_the_distance():
    margins = (1.0, 1.25, 1.5)
    # Fewer stops at a larger margin win while the distance holds ...
    assert lww.choose_margin(margins, [8, 5, 3], [40.0, 39.0, 38.5], 0.95) == 1.5
    # ... and lose once it drops below the share kept.
    assert lww.choose_margin(margins, [8, 5, 3], [40.0, 39.0, 20.0], 0.95) == 1.25
    assert lww.choose_margin(margins, [8, 5, 3], [40.0, 39.0, 20.0], 0.999) == 1.0
    # Ties in stops go to the smaller margin.
    assert lww.choose_margin(margins, [4, 4, 4], [40.0, 40.0, 40.0], 0.95) == 1.0
