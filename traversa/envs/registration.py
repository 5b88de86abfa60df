"""Registers ``traversa/Scene-v0`` and ``traversa/Room-v0`` with Gymnasium (on import)."""

from __future__ import annotations

import gymnasium

ENV_IDS = ("traversa/Scene-v0", "traversa/Room-v0")


def register_envs() -> None:
    """Register both environments; a second call changes nothing."""
    entry = {
        "traversa/Scene-v0": "traversa.envs.world_envs:SceneEnv",
        "traversa/Room-v0": "traversa.envs.world_envs:RoomEnv",
    }
    for env_id in ENV_IDS:
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry[env_id])


register_envs()
