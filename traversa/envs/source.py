"""The live world as a source of interactions for the curiosity learner
(``traversa.experiments.curiosity.InteractionSource``): percept i is the scan of the
scene ``reset(seed=seeds[i])`` builds, an interaction is one ``step`` in that scene."""

from __future__ import annotations

import numpy as np

from traversa.envs.world_envs import SceneEnv


class EnvSource:
    """Percepts and outcomes from a :class:`SceneEnv`, each scene rebuilt from its seed
    (the env's one interaction per scene); every interaction is logged in ``reads``."""

    def __init__(self, env: SceneEnv, seeds):
        self.env = env
        self.seeds = [int(s) for s in seeds]
        self.n_actions = int(env.action_space.n)
        self._features: dict[int, np.ndarray] = {}
        self.reads: list[tuple[int, int]] = []
        self.steps = 0

    def _perceive(self, item: int) -> np.ndarray:
        self.env.reset(seed=self.seeds[item])
        return np.asarray(self.env.features, dtype=np.float64)

    def percepts(self, items, columns=None) -> np.ndarray:
        rows = []
        for item in np.asarray(items, dtype=np.int64):
            if int(item) not in self._features:
                self._features[int(item)] = self._perceive(int(item))
            rows.append(self._features[int(item)])
        X = np.stack(rows) if rows else np.zeros((0, 0))
        return X if columns is None else X[:, np.asarray(columns, dtype=np.int64)]

    def interact(self, item: int, action: int) -> bool:
        item, action = int(item), int(action)
        self._perceive(item)
        _, reward, terminated, _, _ = self.env.step(action)
        assert terminated
        self.reads.append((item, action))
        self.steps += 1
        return reward > 0.5
