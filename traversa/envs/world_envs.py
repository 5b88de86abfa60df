"""The paper's world as Gymnasium environments (conventions of panda-gym's ``core.py``:
the task and the simulation built once in ``__init__``, everything random drawn from
``self.np_random``, which only ``reset(seed=...)`` seeds).

``SceneEnv`` (``traversa/Scene-v0``): ``reset`` draws a scene of the episodes' kind and
scans it; the observation is the range image (rows x cols, float32 in [0, max_range]);
one of the ``Discrete(7)`` actions runs from the scene's start state, reward 1 when it
succeeds (0 otherwise), and the episode terminates. ``reset(seed=s)`` gives exactly the
scene, scan and outcomes of the dataset's episode of seed ``s``
(``EpisodeRunner.run(s)``); a later ``reset()`` draws the next scene's seed from
``self.np_random``.

``RoomEnv`` (``traversa/Room-v0``): ``reset`` draws a room like ``room`` in params.yaml
with the robot at its centre; every step runs the action from wherever the robot is (the
world is never reset) and scans again; never terminated, truncated after
``max_steps`` actions (default ``wandering.n_actions``).
"""

from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium import spaces

from traversa.config import Params, load_params
from traversa.experiments.episodes import EpisodeRunner
from traversa.perception import scanner
from traversa.world.robot import make_actions
from traversa.world.room import sample_room

#: Seeds drawn for scenes and rooms after the first: 63 bits, as numpy's generators take.
_SEED_HIGH = 2**63


def _params(params: Params | str | None) -> Params:
    return load_params(params or "params.yaml") if not isinstance(params, Params) else params


class _WorldEnv(gymnasium.Env):
    metadata = {"render_modes": []}

    def __init__(self, params: Params | str | None = None):
        self.params = _params(params)
        p = self.params.scanner
        self.observation_space = spaces.Box(
            0.0, float(p.max_range_m), shape=(p.rows, p.cols), dtype=np.float32
        )
        self.actions = make_actions(self.params.actions)
        self.action_space = spaces.Discrete(len(self.actions))
        self.runner = EpisodeRunner(self.params)
        self._image: np.ndarray | None = None

    def _observation(self, image: np.ndarray) -> np.ndarray:
        limit = self.params.scanner.max_range_m
        return np.clip(np.asarray(image, dtype=np.float32), 0.0, limit)

    def _next_seed(self, seed: int | None) -> int:
        """The seed of the scene (room) to build: ``seed`` itself when given, so that
        ``reset(seed=s)`` is the dataset's episode ``s``; else drawn from np_random."""
        super().reset(seed=seed)
        if seed is not None:
            return int(seed)
        return int(self.np_random.integers(_SEED_HIGH))

    def close(self):
        self.runner.close()


class SceneEnv(_WorldEnv):
    """One random scene per episode, one interaction (see the module docstring)."""

    def __init__(self, params: Params | str | None = None):
        super().__init__(params)
        self._objects = None
        self.scene_seed: int | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self.scene_seed = self._next_seed(seed)
        rng = np.random.default_rng(self.scene_seed)
        self._objects = self.runner.sample(rng)
        image, self.features = self.runner.perceive(self._objects, rng)
        self._image = self._observation(image)
        self._done = False
        return self._image.copy(), {"scene_seed": self.scene_seed}

    def step(self, action):
        if self._objects is None or self._done:
            raise RuntimeError("SceneEnv.step: call reset() first (one interaction per scene)")
        # The world is as perceive built it (a scan steps nothing): the scene's start
        # state, bit for bit the one each of the episode's actions starts from.
        outcome = self.runner.world.run_action(
            self.actions[int(action)], self.params.actions.success_fraction
        )
        self._done = True
        reward = 1.0 if outcome.success else 0.0
        info = {"success": bool(outcome.success), "progress_m": float(outcome.progress_m)}
        # The scene is over: the observation stays the scan the decision was made on.
        return self._image.copy(), reward, True, False, info


class RoomEnv(_WorldEnv):
    """The room of Sec. V-B, continuing (see the module docstring)."""

    def __init__(self, params: Params | str | None = None, max_steps: int | None = None):
        super().__init__(params)
        self.max_steps = int(max_steps or self.params.wandering.n_actions)
        self.room = None
        self._steps = 0
        self._scan_rng: np.random.Generator | None = None

    def _scan(self) -> np.ndarray:
        image = scanner.scan(self.runner.world, self.params.scanner, rng=self._scan_rng)
        return self._observation(image)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        room_seed = self._next_seed(seed)
        self.room = sample_room(room_seed, self.params.room, self.params.robot)
        self._scan_rng = np.random.default_rng([room_seed, 1])
        self.runner.world.reset(self.room.objects, self.room.walls)
        self._steps = 0
        return self._scan(), {"room_seed": room_seed}

    def step(self, action):
        if self.room is None:
            raise RuntimeError("RoomEnv.step: call reset() first")
        outcome = self.runner.world.run_action(
            self.actions[int(action)], self.params.actions.success_fraction
        )
        self._steps += 1
        reward = 1.0 if outcome.success else 0.0
        x, y, yaw = self.runner.world.robot_pose()
        info = {"success": bool(outcome.success), "pose": (x, y, yaw)}
        return self._scan(), reward, False, self._steps >= self.max_steps, info
