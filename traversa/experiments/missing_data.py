"""Unknown is not free: what the models answer when a view loses readings.

The learning split's test episodes (unseen by every model) are rescanned in the training
world and read as a real sensor would deliver them: echoes lost at the final 360 x 360
resolution (2% and 5%, with and without 1 cm of range noise; and, for comparison, the
same lost echoes read as misses, as the package read them before it knew unknown
pixels), a dense cloud of the scan decimated at random or to every n-th scan row and
projected back (``pointcloud.cloud_image``), and a depth camera's field of view centred
on the heading (the rest unknown). Each view's features go to the paper's models and the
deployed ones, whose answer is afforded, not afforded or "cannot tell"
(``traversa.learning.known``), scored against the physics' labels (unknown counted as not
afforded, as the controller acts) and against the same models' answer to the dense view.

Every draw is spawned from ``missing_data.seed`` and the episode's place in the study, so
the answers are the same whatever the number of workers.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from traversa import engine
from traversa.config import Params, ScannerParams
from traversa.learning import known
from traversa.learning.training import split_indices
from traversa.perception import scanner
from traversa.perception.clouds import pointcloud
from traversa.perception.features import compute_features, feature_layout

__all__ = ["Condition", "conditions", "run_study", "summary", "metrics", "TARGETS"]

#: Answer codes in the study's arrays.
AFFORDED, NOT_AFFORDED, UNKNOWN = 1, 0, -1


@dataclass(frozen=True)
class Condition:
    """One way of reading the scan: ``kind`` is dense, noise, lost, lost_as_miss, sparse,
    rows or camera; ``share`` the lost or kept share, ``noise`` the range noise (m)."""

    name: str
    kind: str
    share: float = 0.0
    noise: float = 0.0


def conditions(params: Params) -> list[Condition]:
    """The study's conditions, the dense view first."""
    m = params.missing_data
    out = [Condition("dense", "dense")]
    if m.noise_std_m > 0:  # what the noise alone costs, beside the lost echoes with it
        out.append(Condition(f"{m.noise_std_m * 1000:g} mm noise", "noise", 0.0, m.noise_std_m))
    for share in m.lost_shares:
        pct = f"{share:.0%}"
        out.append(Condition(f"lost {pct} read as misses", "lost_as_miss", share))
        out.append(Condition(f"lost {pct}", "lost", share))
        if m.noise_std_m > 0:
            noise = f"{m.noise_std_m * 1000:g} mm"
            out.append(Condition(f"lost {pct} + {noise} noise", "lost", share, m.noise_std_m))
    out.append(Condition(f"cloud, {m.sparse_share:.0%} of its points", "sparse", m.sparse_share))
    out.append(Condition(f"cloud, every {m.row_step}th row", "rows", 1.0 / m.row_step))
    h, v = m.camera_fov_deg
    out.append(Condition(f"depth camera {h:g} x {v:g} deg", "camera"))
    return out


@functools.lru_cache(maxsize=4)
def camera_view(params: ScannerParams, fov_deg: tuple[float, float]) -> np.ndarray:
    """(rows, cols) bool: the pixels whose beam a pinhole camera looking along the
    heading sees, ``fov_deg`` (horizontal, vertical) wide."""
    d = scanner.ray_directions(params)
    with np.errstate(divide="ignore", invalid="ignore"):
        inside = (np.abs(d[..., 1] / d[..., 0]) <= math.tan(math.radians(fov_deg[0] / 2))) & (
            np.abs(d[..., 2] / d[..., 0]) <= math.tan(math.radians(fov_deg[1] / 2))
        )
    inside.setflags(write=False)
    return inside


def _cloud_view(image, keep, params: Params, height_m: float) -> np.ndarray:
    """The range image of a dense scan's hit points where ``keep``, as a cloud reads."""
    sp = params.scanner
    hit = ~scanner.miss_mask(image, sp)
    chosen = hit & keep
    points = image[chosen].astype(np.float64)[:, None] * scanner.ray_directions(sp)[chosen]
    return pointcloud.cloud_image(points, sp, params.features, height_m=height_m)[0]


def view(condition: Condition, clean, noisy, rng, params: Params, height_m: float):
    """The range image ``condition`` makes of one scan (``noisy``: with the study's noise)."""
    sp = params.scanner
    if condition.kind == "dense":
        return clean
    if condition.kind == "noise":
        return noisy
    if condition.kind in ("lost", "lost_as_miss"):
        image = (noisy if condition.noise > 0 else clean).copy()
        lost = (rng.random(image.shape) < condition.share) & ~scanner.miss_mask(image, sp)
        image[lost] = np.float32(sp.max_range_m)
        if condition.kind == "lost":
            image = scanner.mark_unknown(image, sp, height_m)
        return image
    if condition.kind == "sparse":
        return _cloud_view(clean, rng.random(clean.shape) < condition.share, params, height_m)
    if condition.kind == "rows":
        step = round(1 / condition.share)
        keep = np.zeros(clean.shape, dtype=bool)
        keep[::step] = True
        return _cloud_view(clean, keep, params, height_m)
    if condition.kind == "camera":
        image = clean.copy()
        image[~camera_view(sp, tuple(params.missing_data.camera_fov_deg))] = np.nan
        return image
    raise ValueError(f"unknown condition kind {condition.kind!r}")


# -- the rescans, in worker processes -----------------------------------------------------


@dataclass
class _Worker:
    params: Params
    model_sets: list
    world: object

    def close(self) -> None:
        self.world.close()


def _make_worker(params: Params, model_paths: tuple[str, ...]) -> _Worker:
    from traversa.learning.models import load_models
    from traversa.world.sim import World

    model_sets = [load_models(p) for p in model_paths]
    # The compiled plane fit loads before any image is timed (a first call reads its cache).
    warm = np.ones((params.scanner.rows, params.scanner.cols), dtype=np.float32)
    warm[0, 0] = np.nan
    compute_features(warm, params.scanner, params.features)
    return _Worker(params, model_sets, World(params.world, params.robot))


def _rescan_chunk(worker: _Worker, task):
    """Per scene of the chunk: each condition's answer codes and known shares for every
    model set and action, and each condition's feature seconds summed."""
    from traversa.world.scene import scene_from_dict

    scenes, first = task
    params, world = worker.params, worker.world
    m, sp, fp = params.missing_data, params.scanner, params.features
    per_grid = feature_layout(sp, fp).per_grid
    conds = conditions(params)
    n_actions = len(worker.model_sets[0].models)
    shape = (len(conds), len(scenes), len(worker.model_sets), n_actions)
    codes = np.zeros(shape, dtype=np.int8)
    shares = np.zeros(shape, dtype=np.float32)
    seconds = np.zeros(len(conds))
    for s, scene_json in enumerate(scenes):
        k = first + s
        world.reset(scene_from_dict(json.loads(scene_json)))
        noise_rng = np.random.default_rng(np.random.SeedSequence(m.seed, spawn_key=(k, 0)))
        clean, noisy = scanner.scan_noise_levels(
            world, sp, [(0.0, None), (m.noise_std_m, noise_rng)]
        )
        height = float(world.scanner_pose()[0][2])
        for c, condition in enumerate(conds):
            rng = np.random.default_rng(np.random.SeedSequence(m.seed, spawn_key=(k, 1, c)))
            image = view(condition, clean, noisy, rng, params, height)
            start = time.perf_counter()
            vector = compute_features(image, sp, fp)
            seconds[c] += time.perf_counter() - start
            for j, model_set in enumerate(worker.model_sets):
                for a, answer in enumerate(known.answers(model_set, vector, per_grid)):
                    codes[c, s, j, a] = {True: AFFORDED, False: NOT_AFFORDED, None: UNKNOWN}[
                        answer.afforded
                    ]
                    shares[c, s, j, a] = answer.known_share
    return codes, shares, seconds


def test_scenes(params: Params, data) -> np.ndarray:
    """The episodes the study rescans: the first ``n_scenes`` of the learning split's test
    part (held out from every model)."""
    lp = params.learning
    test = split_indices(len(data.labels), lp.split_seed, lp.n_test, lp.n_relief).test
    return test[: params.missing_data.n_scenes]


def run_study(
    params: Params,
    data,
    model_paths: dict[str, str],
    progress: bool = True,
    chunk: int = 20,
    client=None,
) -> tuple[pd.DataFrame, dict]:
    """One row per (model set, condition, action): the answers' counts against the
    labels and against the dense view's answer, and the mean known share; and apart
    (a time is no result: it differs on every run) each condition's feature time."""
    episodes = test_scenes(params, data)
    scenes = data.episodes["scene"].to_numpy()[episodes].tolist()
    labels = data.labels[episodes]
    tasks = [(scenes[lo : lo + chunk], lo) for lo in range(0, len(scenes), chunk)]
    results = list(
        engine.run(
            _make_worker,
            (params, tuple(model_paths.values())),
            _rescan_chunk,
            tasks,
            workers=params.missing_data.workers,
            scheduler=params.engine.scheduler,
            progress=progress,
            desc="missing data",
            unit="chunk",
            client=client,
        )
    )
    codes = np.concatenate([r[0] for r in results], axis=1)
    shares = np.concatenate([r[1] for r in results], axis=1)
    seconds = np.sum([r[2] for r in results], axis=0) / len(scenes)
    times = {
        "feature_ms_per_image": {
            c.name: round(float(t * 1000), 3)
            for c, t in zip(conditions(params), seconds, strict=True)
        }
    }
    return _table(params, codes, shares, labels, list(model_paths), data.actions), times


def _table(params, codes, shares, labels, set_names, actions) -> pd.DataFrame:
    rows = []
    conds = conditions(params)
    for j, set_name in enumerate(set_names):
        dense = codes[0, :, j]
        for c, condition in enumerate(conds):
            for a, action in enumerate(actions):
                code, truth, base = codes[c, :, j, a], labels[:, a], dense[:, a]
                said = code == AFFORDED
                rows.append(
                    {
                        "models": set_name,
                        "condition": condition.name,
                        "kind": condition.kind,
                        "action": action,
                        "n": len(code),
                        "true_pos": int((said & truth).sum()),
                        "true_neg": int((~said & ~truth).sum()),
                        "false_pos": int((said & ~truth).sum()),
                        "false_neg": int((~said & truth).sum()),
                        "afforded_labels": int(truth.sum()),
                        "unknown": int((code == UNKNOWN).sum()),
                        "same_as_dense": int((code == base).sum()),
                        "afforded_where_dense_not": int(
                            ((code == AFFORDED) & (base == NOT_AFFORDED)).sum()
                        ),
                        "known_share": float(shares[c, :, j, a].mean()),
                    }
                )
    return pd.DataFrame(rows)


# -- what the table says --------------------------------------------------------------


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per (model set, condition), over its actions: accuracy (unknown counted as not
    afforded), balanced accuracy (mean of the per-action ones), the majority answer's
    accuracy, the unknown share (mean and worst action), the share of answers equal to
    the dense view's or unknown, and the share afforded where the dense view is not."""
    t = table.copy()
    t["accuracy"] = (t.true_pos + t.true_neg) / t.n
    t["balanced"] = 0.5 * (
        t.true_pos / (t.true_pos + t.false_neg).clip(lower=1)
        + t.true_neg / (t.true_neg + t.false_pos).clip(lower=1)
    )
    t["majority"] = np.maximum(t.afforded_labels, t.n - t.afforded_labels) / t.n
    t["unknown_share"] = t.unknown / t.n
    t["dense_or_unknown"] = (t.same_as_dense + np.where(t.kind == "dense", 0, t.unknown)) / t.n
    t["afforded_where_dense_not_share"] = t.afforded_where_dense_not / t.n
    order = {name: i for i, name in enumerate(dict.fromkeys(t.condition))}
    out = (
        t.groupby(["models", "condition"], sort=False)
        .agg(
            kind=("kind", "first"),
            accuracy=("accuracy", "mean"),
            worst_accuracy=("accuracy", "min"),
            balanced_accuracy=("balanced", "mean"),
            majority_accuracy=("majority", "mean"),
            unknown_share=("unknown_share", "mean"),
            worst_unknown_share=("unknown_share", "max"),
            dense_or_unknown=("dense_or_unknown", "mean"),
            afforded_where_dense_not=("afforded_where_dense_not_share", "mean"),
            known_share=("known_share", "mean"),
        )
        .reset_index()
    )
    out["_order"] = out.condition.map(order)
    return out.sort_values(["models", "_order"], kind="stable").drop(columns="_order")


#: The issue's targets, fixed before the study ran; each a rule that can fail.
TARGETS = {
    "lost echoes + noise": "accuracy >= 90% and within 3 points of the dense view",
    "lost echoes, the largest share": "accuracy >= 88%",
    "sparse clouds": "the dense answer or unknown on >= 95% of actions, unknown on <= 10%,"
    " afforded where the dense view is not on <= 1%",
    "depth camera": "every action the dense answer or unknown on >= 95% of views; those"
    " whose relevant grids all lie in the view the dense answer on >= 95%",
}


def verdicts(summary_table: pd.DataFrame, per_action: pd.DataFrame, models: str) -> dict:
    """Each target of ``TARGETS`` judged on one model set's rows: holds or fails, with
    the numbers it was judged on."""
    s = summary_table[summary_table.models == models].set_index("condition")
    dense = float(s.loc["dense", "accuracy"])
    out = {}
    noisy = s[(s.kind == "lost") & s.index.str.contains("noise")]
    if len(noisy):
        worst = float(noisy.accuracy.min())
        out["lost echoes + noise"] = {
            "accuracy": round(worst, 4),
            "dense_accuracy": round(dense, 4),
            "holds": bool(worst >= 0.90 and worst >= dense - 0.03),
        }
    lost = s[(s.kind == "lost") & ~s.index.str.contains("noise")]
    if len(lost):
        largest = lost.index[-1]
        out["lost echoes, the largest share"] = {
            "condition": largest,
            "accuracy": round(float(lost.loc[largest, "accuracy"]), 4),
            "holds": bool(lost.loc[largest, "accuracy"] >= 0.88),
        }
    sparse = s[s.kind.isin(["sparse", "rows"])]
    out["sparse clouds"] = {
        "dense_or_unknown": round(float(sparse.dense_or_unknown.min()), 4),
        "unknown_share": round(float(sparse.unknown_share.max()), 4),
        "afforded_where_dense_not": round(float(sparse.afforded_where_dense_not.max()), 4),
        "holds": bool(
            (sparse.dense_or_unknown >= 0.95).all()
            and (sparse.unknown_share <= 0.10).all()
            and (sparse.afforded_where_dense_not <= 0.01).all()
        ),
    }
    cam = per_action[(per_action.models == models) & (per_action.kind == "camera")]
    cam = cam.assign(
        dense_or_unknown=(cam.same_as_dense + cam.unknown) / cam.n,
        same=cam.same_as_dense / cam.n,
    )
    inside = cam[cam.known_share == 1.0]
    out["depth camera"] = {
        "dense_or_unknown": round(float(cam.dense_or_unknown.min()), 4),
        "unknown_share": {r.action: round(r.unknown / r.n, 4) for r in cam.itertuples()},
        "actions_inside_the_view": inside.action.tolist(),
        "inside_same_as_dense": round(float(inside.same.min()), 4) if len(inside) else None,
        "holds": bool((cam.dense_or_unknown >= 0.95).all() and (inside.same >= 0.95).all()),
    }
    return out


def metrics(table: pd.DataFrame) -> dict:
    """The study's metrics JSON: per model set, its conditions' summary and verdicts."""
    s = summary(table)
    out = {"targets": TARGETS, "known_share_min": known.KNOWN_SHARE_MIN, "models": {}}
    for models in dict.fromkeys(table.models):  # in the study's order: the paper's first
        rows = s[s.models == models]
        out["models"][models] = {
            "conditions": {
                r.condition: {
                    k: (round(float(v), 4) if isinstance(v, float | np.floating) else v)
                    for k, v in r._asdict().items()
                    if k not in ("Index", "models", "condition")
                }
                for r in rows.itertuples()
            },
            "verdicts": verdicts(s, table, models),
        }
    return out


def with_params(params: Params, **changes) -> Params:
    """``params`` with ``missing_data`` fields changed (the CLI's --workers)."""
    return dataclasses.replace(
        params, missing_data=dataclasses.replace(params.missing_data, **changes)
    )
