"""A simulated scan as a real robot would record it: a scanner at another height and tilt,
a cloud in the scanner's own frame, written in each format real scanners write; and the
study that reads such scans back as ``traversa predict`` does (notebook 06, "Real scans
in").

There is no real robot's scan here, so one is made: the world seen by a scanner
``raise_m`` above the model's and tilted on its mount (``RaisedTiltedScanner``), read
through the reality profile (``traversa.experiments.reality.scan``: range noise, lost
echoes, its per-scan tilt) on the real scanner's own angular grid, and turned into the
points it measured, in its own frame. ``real_scan_study`` writes that cloud in every
format of ``FORMATS``, reads each back with ``read_input`` (no-echo readings dropped,
levelled by the floor, the robot's body dropped, projected, gaps filled) and predicts,
beside the physics' truth and the prediction from the model's own level scan of the same
placement.
"""

from __future__ import annotations

import dataclasses
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

from traversa.config import Params, ScannerParams
from traversa.experiments import reality, sim_to_real
from traversa.learning.models import ModelSet
from traversa.perception import features, scanner
from traversa.perception.clouds.cloud_formats import write_pcd, write_ply, write_uos
from traversa.perception.clouds.inputs import read_input
from traversa.perception.clouds.levelling import ScannerPose, pose_of_floor
from traversa.perception.tilt import tilt_rotation
from traversa.world.robot import make_actions
from traversa.world.sim import World

__all__ = [
    "FORMATS",
    "LEVEL_SCAN",
    "NOT_LEVELLED",
    "RAISE_M",
    "TRUTH",
    "RaisedTiltedScanner",
    "RealScanner",
    "RealScans",
    "afforded_table",
    "formats_agree",
    "real_scan_metrics",
    "real_scan_study",
    "record_cloud",
    "true_pose",
    "write_formats",
]

#: The real scanner's optical centre above the model's, unless told otherwise.
RAISE_M = 0.1

#: Every format a cloud is written in: label -> (file name, writer(path, points)).
FORMATS: dict[str, tuple[str, Callable]] = {
    "uos .3d": ("scan.3d", write_uos),
    "PCD ascii": ("scan_ascii.pcd", partial(write_pcd, binary=False)),
    "PCD binary": ("scan_binary.pcd", write_pcd),
    "PCD binary_compressed": ("scan_compressed.pcd", partial(write_pcd, compressed=True)),
    "PLY ascii": ("scan_ascii.ply", partial(write_ply, binary=False)),
    "PLY binary": ("scan_binary.ply", write_ply),
    ".npy": ("scan.npy", np.save),
}

#: The spawn key of the real scans' own draws (range noise, lost echoes), apart from the
#: experiment's (``sim_to_real.placement_rng``) and the ablation's.
_REAL_SCAN_KEY = 2000


class RaisedTiltedScanner(reality.TiltedScanner):
    """The world seen by a scanner ``raise_m`` above the model's and tilted by ``tilt``
    (a rotation of its frame, as in ``reality.TiltedScanner``)."""

    def __init__(self, world, raise_m: float, tilt: np.ndarray):
        super().__init__(world, tilt)
        self.raise_m = raise_m

    def scanner_pose(self):
        origin, rotation = super().scanner_pose()
        return origin + [0.0, 0.0, self.raise_m], rotation


@dataclass(frozen=True)
class RealScanner:
    """A real robot's scanner: ``raise_m`` above the model's, tilted on its mount by
    ``pitch_deg`` and ``roll_deg`` (``tilt_rotation``'s sense: + looks down, +
    tips the left end up), stepping ``step_deg`` (pitch, fan) between its beams over the
    model's angular span (None: the model's own image grid)."""

    raise_m: float = RAISE_M
    pitch_deg: float = 0.0
    roll_deg: float = 0.0
    step_deg: tuple[float, float] | None = None

    def scanner_params(self, model: ScannerParams) -> ScannerParams:
        """The model's scanner with this scanner's beams: rows and columns of its steps."""
        if self.step_deg is None:
            return model
        pitch_step, fan_step = self.step_deg
        rows = max(2, round(2 * model.pitch_deg / pitch_step))
        cols = max(2, round(model.fan_deg / fan_step))
        return dataclasses.replace(model, rows=rows, cols=cols)

    def mount(self) -> np.ndarray:
        return tilt_rotation(self.pitch_deg, self.roll_deg)


def record_cloud(
    world,
    params: Params,
    real: RealScanner,
    profile=reality.OFF,
    rng: np.random.Generator | None = None,
    jitter_deg: tuple[float, float] = (0.0, 0.0),
) -> tuple[np.ndarray, np.ndarray]:
    """What the real scanner records of the world as it stands: (N, 3) points of its
    echoes in its own frame (x forward, y left, z up, metres), read through ``profile``
    (``reality.scan``) with the per-scan tilt ``jitter_deg`` on top of the mount's; and
    the total tilt (3, 3) of its frame against level (mount, then jitter)."""
    sp = real.scanner_params(params.scanner)
    seen = RaisedTiltedScanner(world, real.raise_m, real.mount())
    image = reality.scan(seen, sp, profile, rng, tilt_deg=jitter_deg)
    return scanner.scan_points(image, sp), real.mount() @ tilt_rotation(*jitter_deg)


def true_pose(height_m: float, tilt: np.ndarray) -> ScannerPose:
    """The pose the floor fit should find for a scanner ``height_m`` above the floor whose
    frame is turned by ``tilt`` from level: the floor's normal in its frame is tilt's
    third row (a turn about the vertical is not seen in the floor, and not needed)."""
    return pose_of_floor(np.asarray(tilt)[2], height_m)


def write_formats(points: np.ndarray, folder: str | Path) -> dict[str, Path]:
    """The cloud written once in every format of ``FORMATS`` into ``folder`` (made if
    missing)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = {}
    for label, (name, write) in FORMATS.items():
        paths[label] = folder / name
        write(paths[label], points)
    return paths


# -- the study of notebook 06 ---------------------------------------------------------

#: The sources of ``RealScans.decisions`` besides the formats: the physics, the model's
#: own scanner, and the real scan's cloud read as if it were the model's (no pose).
TRUTH, LEVEL_SCAN, NOT_LEVELLED = "truth (physics)", "level scan", "not levelled"


@dataclass
class RealScans:
    """What ``real_scan_study`` measured."""

    table: pd.DataFrame
    """One row per placement and format: the pose read_input used against the true one,
    the coverage, and how many decisions agree with the truth and with the level scan."""
    decisions: pd.DataFrame
    """One row per placement, source (``TRUTH``, ``LEVEL_SCAN``, each format, then
    ``NOT_LEVELLED``) and action: the decision value (NaN for the truth) and afforded."""
    images: dict[int, dict[str, np.ndarray]] = field(default_factory=dict)
    """Per placement index: the level scan's image, the real scan's read without a pose,
    and read as the study did (levelled, filled)."""


def real_scan_study(
    params: Params,
    model_set: ModelSet,
    placements: list[sim_to_real.Placement],
    indices,
    real: RealScanner,
    pose: ScannerPose | None = None,
    folder: str | Path | None = None,
) -> RealScans:
    """Per placement ``indices``: the reality profile's first draw of it (the generator of
    ``sim_to_real.run_experiment``, so the experiment's level scan and physics: the truth),
    then the same scene recorded by ``real`` (``record_cloud``, with the same per-scan
    tilt), written in every format of ``FORMATS`` into ``folder`` (a temporary one if
    None), read back with ``read_input`` levelled by the floor (``--level``; with
    ``pose``, at that pose instead, as ``--scanner-*``) and predicted by ``model_set``.

    The pose used is compared with the scanner's true one (``true_pose``: the mount's and
    the scan's tilt together), the image with the level scan's, the decisions with the
    physics' and the level scan's. The level scan is the model's scanner's, at its height
    and level on its mount; the profile's per-scan tilt is in it, as in the experiment.
    """
    names = [a.name for a in make_actions(params.actions)]
    if model_set.names != names:
        raise ValueError(f"models are for {model_set.names}, actions are {names}")
    rows, decisions, images = [], [], {}
    world = World(params.world, params.robot)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            root = Path(tmp if folder is None else folder)
            for i in indices:
                seen, points, truth_pose = _observe_and_record(world, params, placements, i, real)
                paths = write_formats(points, root / f"placement_{i:03d}")
                read = {
                    fmt: read_input(path, params, pose, level=pose is None)
                    for fmt, path in paths.items()
                }
                read[NOT_LEVELLED] = read_input(paths[".npy"], params)  # as if level
                values = {LEVEL_SCAN: _decisions(model_set, seen.image, params)}
                values |= {src: _decisions(model_set, r.image, params) for src, r in read.items()}
                p = placements[i]
                key = {
                    "placement": i,
                    "label": f"{p.kind} at {p.distance_m:g} m, {p.bearing_deg:+g} deg",
                    "kind": p.kind,
                }
                decisions += _decision_rows(key, names, seen.truth, values)
                level_hit = ~scanner.miss_mask(seen.image, params.scanner) & ~np.isnan(seen.image)
                for fmt in FORMATS:
                    rows.append(
                        _table_row(
                            key,
                            fmt,
                            len(points),
                            read[fmt],
                            truth_pose,
                            level_hit,
                            params,
                            agree_truth=(values[fmt] > 0) == seen.truth,
                            agree_level=(values[fmt] > 0) == (values[LEVEL_SCAN] > 0),
                        )
                    )
                how = "levelled" if pose is None else "posed"
                images[i] = {
                    LEVEL_SCAN: seen.image,
                    "real scan, no pose": read[NOT_LEVELLED].image,
                    f"real scan, {how} and filled": read[".npy"].image,
                }
    finally:
        world.close()
    return RealScans(pd.DataFrame(rows), pd.DataFrame(decisions), images)


def _observe_and_record(world, params: Params, placements, i: int, real: RealScanner):
    """The experiment's reality-profile observation of placement ``i`` (its first draw),
    then the scene as it stood for that scan recorded by the real scanner with the
    scan's own tilt on its mount's; and the real scanner's true pose."""
    profile = params.reality
    rng = sim_to_real.placement_rng(params.sim_to_real.seed, "reality", i, 0)
    seen = sim_to_real.observe_placement(world, params, placements[i], profile, rng)
    world.reset(seen.scan_objects)
    own = np.random.default_rng(
        np.random.SeedSequence(params.sim_to_real.seed, spawn_key=(_REAL_SCAN_KEY, i))
    )
    points, tilt = record_cloud(world, params, real, profile, own, seen.tilt_deg)
    return seen, points, true_pose(params.robot.scanner_height_m + real.raise_m, tilt)


def _decisions(model_set: ModelSet, image: np.ndarray, params: Params) -> np.ndarray:
    vector = features.compute_features(image, params.scanner, params.features)
    return model_set.decisions(vector[None, :])[0]


def _decision_rows(key: dict, names, truth: np.ndarray, values: dict) -> list[dict]:
    rows = [
        {**key, "source": TRUTH, "action": n, "decision": np.nan, "afforded": bool(t)}
        for n, t in zip(names, truth, strict=True)
    ]
    for source, v in values.items():
        rows += [
            {**key, "source": source, "action": n, "decision": float(d), "afforded": bool(d > 0)}
            for n, d in zip(names, v, strict=True)
        ]
    return rows


def _table_row(key, fmt, n_points, given, truth_pose, level_hit, params, agree_truth, agree_level):
    c = given.coverage
    n_pixels = params.scanner.rows * params.scanner.cols
    return {
        **key,
        "format": fmt,
        "points": n_points,
        "height_error_mm": 1e3 * (given.pose.height_m - truth_pose.height_m),
        "pitch_error_deg": given.pose.pitch_deg - truth_pose.pitch_deg,
        "roll_error_deg": given.pose.roll_deg - truth_pose.roll_deg,
        "empty_px_before_fill": round((1.0 - c.sampled_share) * n_pixels),
        "empty_px_after_fill": c.empty_pixels,
        "level_hits_unknown": int((np.isnan(given.image) & level_hit).sum()),
        "level_hits_read_as_miss": int(
            (scanner.miss_mask(given.image, params.scanner) & level_hit).sum()
        ),
        "agree_truth": int(agree_truth.sum()),
        "agree_level_scan": int(agree_level.sum()),
        "actions": len(agree_truth),
    }


def formats_agree(result: RealScans) -> bool:
    """Whether every format gave the same decisions (afforded or not), placement by
    placement and action by action."""
    d = result.decisions[result.decisions["source"].isin(list(FORMATS))]
    return bool((d.groupby(["placement", "action"])["afforded"].nunique() == 1).all())


def afforded_table(result: RealScans) -> pd.DataFrame:
    """Per placement and source, each action afforded ("+") or not ("-"): the truth, the
    level scan, the real scan levelled (one row "every format" when they all agree,
    else one per format) and not levelled; columns in the actions' order."""
    d = result.decisions
    if formats_agree(result):
        d = d[~d["source"].isin(list(FORMATS)[1:])].replace(
            {"source": {next(iter(FORMATS)): "every format"}}
        )
    actions = list(dict.fromkeys(d["action"]))
    sources = list(dict.fromkeys(d["source"]))
    wide = d.pivot(index=["placement", "label", "source"], columns="action", values="afforded")
    wide = wide.reset_index()
    wide["source"] = pd.Categorical(wide["source"], sources, ordered=True)
    wide = wide.sort_values(["placement", "source"]).drop(columns="placement")
    marks = wide[actions].replace({True: "+", False: "-"})
    return pd.concat([wide[["label", "source"]], marks], axis=1).set_index(["label", "source"])


def real_scan_metrics(result: RealScans) -> dict:
    """The numbers of the metrics file: the largest errors of the pose used, the coverage,
    and the shares of decisions agreeing with the truth and with the level scan (the
    level scan's and the not-levelled cloud's beside them)."""
    t, d = result.table, result.decisions

    def afforded(source):
        return d[d["source"] == source].set_index(["placement", "action"])["afforded"].sort_index()

    truth, level, unlevelled = afforded(TRUTH), afforded(LEVEL_SCAN), afforded(NOT_LEVELLED)
    n = t["actions"].sum()
    return {
        "placements": int(t["placement"].nunique()),
        "formats": list(dict.fromkeys(t["format"])),
        "points_mean": round(float(t["points"].mean()), 1),
        "every_format_same_decisions": formats_agree(result),
        "max_abs_height_error_mm": round(float(t["height_error_mm"].abs().max()), 4),
        "max_abs_pitch_error_deg": round(float(t["pitch_error_deg"].abs().max()), 4),
        "max_abs_roll_error_deg": round(float(t["roll_error_deg"].abs().max()), 4),
        "empty_px_before_fill_mean": round(float(t["empty_px_before_fill"].mean()), 1),
        "empty_px_after_fill_mean": round(float(t["empty_px_after_fill"].mean()), 1),
        "level_hits_read_as_miss_mean": round(float(t["level_hits_read_as_miss"].mean()), 1),
        "level_hits_unknown_mean": round(float(t["level_hits_unknown"].mean()), 1),
        "agreement_with_truth": round(float(t["agree_truth"].sum() / n), 4),
        "agreement_with_level_scan": round(float(t["agree_level_scan"].sum() / n), 4),
        "level_scan_agreement_with_truth": round(float((level == truth).mean()), 4),
        "not_levelled_agreement_with_level_scan": round(float((unlevelled == level).mean()), 4),
    }
