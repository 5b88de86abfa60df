"""The label-noise measurements: a replay without jitter flips nothing, jitter stays in its
bounds, and the scene classifier learns a rule that the scene decides."""

import math

import numpy as np
import pytest

from traversa.experiments import label_noise
from traversa.experiments.episodes import EpisodeRunner, sample_scene
from traversa.world.scene import ObjectSpec


@pytest.fixture(scope="module")
def tiny_episodes(tiny_params):
    rng = np.random.default_rng(11)
    scenes = [sample_scene(rng, tiny_params.scenes, tiny_params.robot) for _ in range(4)]
    runner = EpisodeRunner(tiny_params)
    labels = np.array([[o.success for o in runner.try_actions(s)] for s in scenes])
    runner.close()
    return scenes, labels


def test_a_replay_without_jitter_flips_no_label(tiny_params, tiny_episodes):
    scenes, labels = tiny_episodes
    table = label_noise.label_stability(
        tiny_params, scenes, labels, np.random.default_rng(0), 0.0, 0.0
    )
    assert list(table.action) == list(tiny_params.actions.names)
    assert (table.flip_rate == 0).all()
    # Wrong labels are caught as flips: the comparison is real.
    flipped = label_noise.label_stability(
        tiny_params, scenes, ~labels, np.random.default_rng(0), 0.0, 0.0
    )
    assert (flipped.flip_rate == 1).all()


def test_jitter_stays_within_its_bounds_and_refuses_overlaps(tiny_params, tiny_episodes):
    scenes, labels = tiny_episodes
    rng = np.random.default_rng(5)
    for objs in scenes:
        moved = label_noise.jittered(objs, rng, 0.005, 0.5)
        for o, m in zip(objs, moved, strict=True):
            assert abs(m.x - o.x) <= 0.005 and abs(m.y - o.y) <= 0.005
            assert abs(m.yaw_deg - o.yaw_deg) <= 0.5
            assert (m.shape, m.size) == (o.shape, o.size)
        assert any(m.x != o.x for o, m in zip(objs, moved, strict=True))
    with pytest.raises(ValueError, match="overlap"):
        label_noise.label_stability(tiny_params, scenes, labels, rng, 0.05, 0.0)


def test_scene_descriptor_is_in_the_heading_frame_sorted_by_path_offset():
    on_path = ObjectSpec("sphere", 0.3, x=math.cos(math.radians(40)), y=math.sin(math.radians(40)))
    aside = ObjectSpec("box", 0.2, x=1.0, y=0.0, yaw_deg=40.0)
    d = label_noise.scene_descriptor([aside, on_path], heading_deg=40.0).reshape(2, -1)
    # Along the 40-degree heading, the sphere is straight ahead and comes first.
    np.testing.assert_allclose(d[0, :2], [1.0, 0.0], atol=1e-12)
    assert d[0, 5 + 1] == 1.0  # sphere one-hot
    # The box's yaw equals the heading: relative doubled yaw 0 -> cos 1, sin 0.
    np.testing.assert_allclose(d[1, 3:5], [1.0, 0.0], atol=1e-12)


def test_scene_classifier_learns_a_rule_the_scene_decides():
    rng = np.random.default_rng(2)
    scenes, labels = [], []
    for _ in range(300):
        shape = ["box", "sphere"][int(rng.integers(2))]
        y = float(rng.uniform(-1, 1))
        scenes.append([ObjectSpec(shape, 0.3, x=0.8, y=y)])
        labels.append([shape == "sphere" or abs(y) > 0.4])
    labels = np.array(labels)
    idx = np.arange(300)
    table = label_noise.scene_classifier(
        scenes, labels, [0.0], ["forward"], idx[:200], idx[200:], 0
    )
    assert table.scene_accuracy.iloc[0] > 0.95


def test_hardness_sets_each_actions_label_noise_beside_its_accuracy():
    import pandas as pd

    stability = pd.DataFrame(
        {"action": ["forward", "left_20", "right_20"], "stable": [0.9, 0.8, 0.7]}
    )
    ceiling = pd.DataFrame(
        {"action": ["left_20", "forward", "right_20"], "ceiling": [0.85, 0.95, 0.6]}
    )
    summary = pd.DataFrame(
        {
            "action": ["forward", "left_20"],
            "test_accuracy": [0.88, 0.81],
            "balanced_accuracy": [0.8, 0.7],
            "n_selected": [10, 20],
        }
    )
    table = label_noise.hardness(stability, ceiling, summary)
    assert list(table.columns) == [
        "action",
        "stable",
        "ceiling",
        "test_accuracy",
        "balanced_accuracy",
    ]
    assert table["action"].tolist() == ["forward", "left_20"]  # only actions in all three
    row = table.set_index("action").loc["left_20"]
    assert (row["stable"], row["ceiling"], row["test_accuracy"]) == (0.8, 0.85, 0.81)


def test_two_workers_replay_the_jittered_scenes_of_one_loop(
    tiny_params, tiny_episodes, monkeypatch
):
    """The jitter drawn in scene order from one generator, then replayed on a 2-process
    cluster, one scene per task: every outcome the bit of a plain sequential loop (the
    loop's outcomes as labels flip nothing), and the generator left where it leaves it."""
    scenes, _ = tiny_episodes
    rng = np.random.default_rng(3)
    runner = EpisodeRunner(tiny_params)
    loop = np.array(
        [
            [o.success for o in runner.try_actions(label_noise.jittered(s, rng, 0.005, 0.5))]
            for s in scenes
        ]
    )
    runner.close()
    monkeypatch.setattr(label_noise, "REPLAY_CHUNK", 1)
    drawn = np.random.default_rng(3)
    table = label_noise.label_stability(tiny_params, scenes, loop, drawn, 0.005, 0.5, workers=2)
    assert (table.flip_rate == 0).all()
    assert drawn.bit_generator.state == rng.bit_generator.state
    one = label_noise.label_stability(
        tiny_params, scenes, ~loop, np.random.default_rng(3), 0.005, 0.5, workers=1
    )
    assert (one.flip_rate == 1).all()
