"""Notebook 04's recording: one controller's run in a room again, with a
``WanderRecorder`` observing it."""

from __future__ import annotations

from traversa import blas
from traversa.config import Params
from traversa.experiments.wandering import run_room
from traversa.storage import wander_views
from traversa.world.robot import make_actions
from traversa.world.room import Room


def record_run(path, params: Params, models, room: Room, run_seed, name: str = "affordance"):
    """Run one controller again with a ``WanderRecorder`` and write its rerun recording;
    the log is the same as without recording (the recorder only casts rays)."""
    with (
        blas.one_thread(),
        wander_views.open_wander_recording(path, f"wander_{name}", params.room.size_m) as rec,
    ):
        observer = wander_views.WanderRecorder(
            rec,
            room.objects,
            room.walls,
            params.robot,
            params.scanner,
            actions=make_actions(params.actions),
        )
        log, _ = run_room(params, models, room, run_seed, name, observer=observer)
    return log
