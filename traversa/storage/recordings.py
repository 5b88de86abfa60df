"""Rerun recordings (.rrd), written without a viewer: the writer every recording shares.

``open_recording`` gives a stream whose file appears only once its ``with`` block
completes, compacted (few, large chunks) and carrying its blueprint; ``set_time`` puts
the stream at one instant. The timelines and entity paths are named here, for the
drawing modules (``recording_views`` for notebook 01, ``placement_views`` for 06,
``wander_views`` for 04) and for the readers of the tests. Files are written atomically;
they are not byte-for-byte reproducible (rerun stamps chunk and row ids, and the
recording's start time).
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import OptimizationProfile, RrdReader

from traversa.storage.atomic import replacing

APPLICATION_ID = "traversa"
#: Timelines, each named for what it counts: simulated time (an episode's actions laid end
#: to end, or a wander's clock), the controller's decisions (its ``step``, as in the
#: wandering log), the sim-to-real placements.
SIM_TIME = "sim_time"
DECISION = "decision"
PLACEMENT = "placement"
#: Entity paths; everything 3-D lives under WORLD, which is z-up.
WORLD = "/world"
OBJECTS = "/world/objects"
ROBOT = "/world/robot"
ROBOT_BODY = "/world/robot/body"
CLOUD = "/world/cloud"
TRAJECTORIES = "/world/trajectories"
PREDICTIONS = "/world/predictions"
RANGE_IMAGE = "/range_image"
LOG = "/log"
PROGRESS = "/progress_m"
VALUES = "/values"
#: The series under a plot's origin drawn as the zero line.
ZERO = "zero"

#: Clouds are strided down to at most this many points (a 360x360 scan is 129,600).
MAX_CLOUD_POINTS = 20_000
#: The range image's colour scale ends here unless a caller passes its scanner's range:
#: the paper's (and params.yaml's) 4 m. Pixels at the scanner's range are no-returns.
DEFAULT_MAX_RANGE_M = 4.0


# -- writing --------------------------------------------------------------------------


#: Chunk thresholds of the compaction after writing: rerun's object-store profile, the one
#: ``rerun rrd stats`` checks files against.
COMPACTION = OptimizationProfile.OBJECT_STORE


def _write_compacted(
    raw: Path, target: Path, application_id: str, recording_id: str, blueprint
) -> None:
    """``raw``'s recording, compacted (COMPACTION), with ``blueprint``, written to ``target``.

    The SDK's own optimiser (``LazyChunkStream.collect(optimize=...)``, what ``rerun rrd
    optimize`` runs) merges the stream's many small chunks; a fresh stream then saves them
    as they are, after the blueprint (sent active and default, so the viewer shows it
    even where it remembers another layout for the application)."""
    store = RrdReader(raw).stream().drop(content="/__properties/**").collect(optimize=COMPACTION)
    out = rr.RecordingStream(application_id=application_id, recording_id=recording_id)
    try:
        out.set_log_time_enabled(False)
        out.save(target)
        if blueprint is not None:
            out.send_blueprint(blueprint, make_active=True, make_default=True)
        out.send_chunks(store)
        out.flush()
    finally:
        out.disconnect()


@contextmanager
def open_recording(
    path: str | Path,
    recording_id: str | None = None,
    *,
    blueprint: rrb.Blueprint | None = None,
    application_id: str = APPLICATION_ID,
) -> Iterator[rr.RecordingStream]:
    """A stream saving to ``path``, which appears only if the ``with`` block completes.

    The data goes to a scratch file first; once the block completes it is compacted and
    written with ``blueprint`` to a temporary file next to ``path``, renamed onto it, so
    a crash never leaves a half-written file.
    """
    recording_id = recording_id or Path(path).stem
    with (
        tempfile.TemporaryDirectory(prefix="traversa-rrd-") as scratch,
        replacing(path) as tmp,
    ):
        raw = Path(scratch) / "raw.rrd"
        rec = rr.RecordingStream(application_id=application_id, recording_id=recording_id)
        done = False
        try:
            if not rec.is_enabled():
                raise RuntimeError(
                    "rerun logging is disabled (is RERUN=off set?); nothing to record"
                )
            # Wall-clock log times carry no information here.
            rec.set_log_time_enabled(False)
            rec.save(raw)
            rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
            yield rec
            rec.flush()
            rec.disconnect()
            done = True
        finally:
            if not done:
                rec.disconnect()
        _write_compacted(raw, tmp, application_id, recording_id, blueprint)


def set_time(rec: rr.RecordingStream, sim_time_s: float, **sequences: int) -> None:
    """Put the stream at one instant of SIM_TIME and of the sequence timelines named in
    ``sequences`` (e.g. ``decision=3``); the row is on no other timeline."""
    rec.reset_time()
    rec.set_time(SIM_TIME, duration=sim_time_s)
    for name, value in sequences.items():
        rec.set_time(name, sequence=int(value))
