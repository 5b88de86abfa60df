"""Notebook 04's recording: one controller's run in a room again, with a
``WanderRecorder`` observing it."""

from __future__ import annotations

from traversa import blas
from traversa.config import Params
from traversa.experiments.wandering import LEARNED, run_room
from traversa.storage import wander_views
from traversa.world.robot import make_actions
from traversa.world.room import Room


def controller_margin(name: str, params: Params) -> float:
    """The decision value above which controller ``name`` acts, for the recording's value
    plot: ``wandering.decision_margin`` for a learned controller with the margin (as
    ``wandering.make_controller`` builds it), else 0 (the sign)."""
    with_margin = name in LEARNED and LEARNED[name].margin
    return params.wandering.decision_margin if with_margin else 0.0


def record_run(path, params: Params, models, room: Room, run_seed, name: str = "affordance"):
    """Run one controller again with a ``WanderRecorder`` and write its rerun recording;
    the log is the same as without recording (the recorder only casts rays)."""
    margin = controller_margin(name, params)
    with (
        blas.one_thread(),
        wander_views.open_wander_recording(
            path, f"wander_{name}", params.room.size_m, margin
        ) as rec,
    ):
        observer = wander_views.WanderRecorder(
            rec,
            room.objects,
            room.walls,
            params.robot,
            params.scanner,
            actions=make_actions(params.actions),
            margin=margin,
        )
        log, _ = run_room(params, models, room, run_seed, name, observer=observer)
    return log
