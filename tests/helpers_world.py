"""Checks' reads of the physics world beyond what the package needs."""

from __future__ import annotations

from traversa.world.sim import World


def object_dynamics(world: World, index: int) -> dict:
    """Mass, friction and inertia Bullet holds for scene object ``index``."""
    info = world.bullet.getDynamicsInfo(world.object_ids[index], -1)
    return {
        "mass_kg": info[0],
        "friction": info[1],
        "inertia": tuple(info[2]),
        "rolling_friction": info[6],
    }
