"""The Gymnasium environments (conventions of panda-gym's test/envs_test.py): registered on
import, passing Gymnasium's checker, deterministic by seed, and true to the dataset."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import traversa.envs  # noqa: F401  (registers the environments)
from traversa.envs.registration import ENV_IDS, register_envs
from traversa.envs.source import EnvSource
from traversa.envs.world_envs import RoomEnv, SceneEnv
from traversa.experiments.episodes import EpisodeRunner, episode_seeds


@pytest.fixture(scope="module")
def tiny(tiny_params):
    return tiny_params


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env(env_id, tiny):
    env = gymnasium.make(env_id, params=tiny)
    try:
        check_env(env.unwrapped, skip_render_check=True)
    finally:
        env.close()


def test_registration_is_idempotent():
    register_envs()
    assert all(env_id in gymnasium.registry for env_id in ENV_IDS)


def test_spaces(tiny):
    env = SceneEnv(tiny)
    try:
        assert env.action_space == gymnasium.spaces.Discrete(len(tiny.actions.names))
        space = env.observation_space
        assert space.shape == (tiny.scanner.rows, tiny.scanner.cols)
        assert space.dtype == np.float32 and space.high.max() == tiny.scanner.max_range_m
    finally:
        env.close()


def rollout(env, seed, actions):
    observations, rewards = [], []
    obs, _ = env.reset(seed=seed)
    observations.append(obs)
    for a in actions:
        obs, reward, terminated, truncated, _ = env.step(a)
        observations.append(obs)
        rewards.append(reward)
        if terminated:
            obs, _ = env.reset()
            observations.append(obs)
    return observations, rewards


@pytest.mark.parametrize("cls", [SceneEnv, RoomEnv])
def test_same_seed_same_observations_and_rewards(cls, tiny):
    actions = [0, 3, 6, 1]
    runs = []
    for _ in range(2):
        env = cls(tiny)
        try:
            runs.append(rollout(env, 11, actions))
        finally:
            env.close()
    (obs_a, rew_a), (obs_b, rew_b) = runs
    assert rew_a == rew_b
    assert all(np.array_equal(a, b) for a, b in zip(obs_a, obs_b, strict=True))
    env = cls(tiny)
    try:
        other, _ = rollout(env, 12, actions)
    finally:
        env.close()
    assert not np.array_equal(other[0], obs_a[0])


def test_scene_terminates_after_one_interaction(tiny):
    env = SceneEnv(tiny)
    try:
        env.reset(seed=1)
        _, reward, terminated, truncated, info = env.step(0)
        assert terminated and not truncated and reward in (0.0, 1.0)
        with pytest.raises(RuntimeError):
            env.step(0)
    finally:
        env.close()


def test_room_continues_and_truncates(tiny):
    env = RoomEnv(tiny, max_steps=3)
    try:
        env.reset(seed=2)
        flags = [env.step(0)[2:4] for _ in range(3)]
        assert flags == [(False, False), (False, False), (False, True)]
    finally:
        env.close()


def test_the_live_scene_is_the_dataset_episode_of_its_seed(tiny):
    """reset(seed=s) then step(a) gives episode s's scan and action a's recorded outcome."""
    seed = int(episode_seeds(tiny.episodes.seed, 2)[1])
    runner = EpisodeRunner(tiny)
    try:
        episode = runner.run(seed)
    finally:
        runner.close()
    env = SceneEnv(tiny)
    try:
        for a in range(len(tiny.actions.names)):
            obs, info = env.reset(seed=seed)
            assert info["scene_seed"] == seed
            np.testing.assert_array_equal(obs, episode.range_image.astype(np.float32))
            np.testing.assert_array_equal(env.features, episode.features)
            _, reward, *_ = env.step(a)
            assert reward == float(episode.success[a])
    finally:
        env.close()


def test_env_source_logs_each_interaction(tiny):
    seeds = [int(s) for s in episode_seeds(tiny.episodes.seed, 3)]
    env = SceneEnv(tiny)
    try:
        source = EnvSource(env, seeds)
        X = source.percepts(np.arange(3))
        assert X.shape[0] == 3
        outcome = source.interact(2, 1)
        assert source.reads == [(2, 1)] and isinstance(outcome, bool)
    finally:
        env.close()
