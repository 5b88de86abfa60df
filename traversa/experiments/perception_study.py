"""Which perception survives a real scanner: the normal estimator and the training
scanner's noise, measured side by side (Sec. V-D's "transferred without modification").

The first ``perception_study.n_episodes`` episodes are rescanned: their scenes rebuilt,
scanned at each training noise level, and turned into features by each variant (the
"central" differences and the "plane" fit at each support). An episode's labels are the
physics' and do not depend on the scanner, so every variant learns and is tested on the
same scenes, labels and splits (a third each for ReliefF, threshold and test). Each
variant's models then meet the Fig. 6 and office placements of notebook 06 in the
reality profile: the same draws (``sim_to_real.placement_rng``), hence the same scans
and outcomes, read by each variant's features.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from traversa import engine
from traversa.config import FeatureParams, Params
from traversa.experiments.study_labels import noise_label
from traversa.perception import scanner
from traversa.perception.features import compute_features, normal_bin_maps

__all__ = [
    "Variant",
    "variants",
    "floor_bin_share",
    "rescan",
    "observe_profiles",
    "placement_features",
    "profiles",
    "default_variant",
    "feature_times",
    "mark_default",
    "noise_label",
    "metrics",
    "read_results",
    "read_variants",
    "run_study",
    "summary",
]


@dataclass(frozen=True)
class Variant:
    """One way of turning a range image into features."""

    name: str
    features: FeatureParams


def variants(params: Params) -> list[Variant]:
    """ "central" and one "plane" variant per support of ``perception_study.supports_m``;
    every other feature parameter as in ``params.features``."""
    base = params.features
    out = [Variant("central", dataclasses.replace(base, normals="central"))]
    for support in params.perception_study.supports_m:
        fp = dataclasses.replace(base, normals="plane", normal_support_m=support)
        out.append(Variant(f"plane {support * 100:g} cm", fp))
    return out


def floor_bin_share(params: Params, fp: FeatureParams, noise_std_m: float, draws: int) -> float:
    """Share of the empty floor's pixels whose normal lands in the floor bin (phi 90) when
    scanned with ``noise_std_m`` of range noise, over ``draws`` scans."""
    from traversa.world.sim import World

    world = World(params.world, params.robot)
    try:
        world.reset([])
        floor = ~scanner.miss_mask(scanner.scan(world, params.scanner), params.scanner)
        noisy = dataclasses.replace(params.scanner, noise_std_m=noise_std_m)
        rng = np.random.default_rng(params.perception_study.seed) if noise_std_m > 0 else None
        hits = 0
        for _ in range(draws):
            image = scanner.scan(world, noisy, rng=rng)
            phi_bin, _ = normal_bin_maps(image, params.scanner, fp)
            hits += int((phi_bin[floor] == fp.bins - 1).sum())
    finally:
        world.close()
    return hits / (draws * int(floor.sum()))


# -- rescanning the episodes' scenes, in worker processes --------------------------------


@dataclass
class _Worker:
    """What a worker process keeps between its tasks: the parameters and one world."""

    params: Params
    feature_sets: list[FeatureParams]
    world: object

    def close(self) -> None:
        self.world.close()


def _make_worker(params: Params, feature_sets: list[FeatureParams]) -> _Worker:
    from traversa.world.sim import World

    return _Worker(params, feature_sets, World(params.world, params.robot))


def _rescan_chunk(worker: _Worker, task) -> dict[int, tuple[list, np.ndarray]]:
    """Per noise level, each variant's features of one chunk of scenes (packed:
    ``dataset.pack_features``, a quarter of the bytes to send back) and seconds. Each
    scene is built and its rays cast once, whatever the number of noise levels."""
    from traversa.storage import dataset
    from traversa.world.scene import scene_from_dict

    scenes, first, noise_levels = task
    params, feature_sets, world = worker.params, worker.feature_sets, worker.world
    seed = params.perception_study.seed
    vectors = {i: [[] for _ in feature_sets] for i, _ in noise_levels}
    seconds = {i: np.zeros(len(feature_sets)) for i, _ in noise_levels}
    for k, scene_json in enumerate(scenes, start=first):
        world.reset(scene_from_dict(json.loads(scene_json)))
        draws = [  # episode k's noise at level i: the spawn key (i, k)
            (noise, np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i, k))))
            for i, noise in noise_levels
        ]
        images = scanner.scan_noise_levels(world, params.scanner, draws)
        for (i, _), image in zip(noise_levels, images, strict=True):
            for v, fp in enumerate(feature_sets):
                start = time.perf_counter()
                vectors[i][v].append(compute_features(image, params.scanner, fp))
                seconds[i][v] += time.perf_counter() - start
    return {
        i: (
            [
                dataset.pack_features(np.stack(r), params.scanner, fp)
                for r, fp in zip(rows, feature_sets, strict=True)
            ],
            seconds[i],
        )
        for i, rows in vectors.items()
    }


def _pool_map(
    params: Params, feature_sets, function, tasks, workers: int, progress, desc, unit, client=None
):
    """``function`` over ``tasks``, results in task order, in ``workers`` processes (or
    this one), on ``params.engine.scheduler`` or on ``client`` (an open dask Client)."""
    return list(
        engine.run(
            _make_worker,
            (params, feature_sets),
            function,
            tasks,
            workers=workers,
            scheduler=params.engine.scheduler,
            progress=progress,
            desc=desc,
            unit=unit,
            client=client,
        )
    )


def rescan(
    params: Params,
    scenes: list[str],
    noise_levels: list[tuple[int, float]],
    feature_sets: list[FeatureParams],
    progress: bool = True,
    chunk: int = 25,
    client=None,
) -> dict[int, tuple[list[tuple[np.ndarray, np.ndarray]], np.ndarray]]:
    """Per (index, noise_std_m) of ``noise_levels``, keyed by the index: (per variant the
    scenes' features scanned with that noise, packed as ``dataset.pack_features`` packs
    them (a quarter of the bytes; ``dataset.unpack_features`` gives the float32 matrix),
    per variant mean seconds per image). Episode k's noise comes from the spawn key
    (index, k), the same whatever the number of workers or of levels rescanned together."""
    tasks = [(scenes[lo : lo + chunk], lo, noise_levels) for lo in range(0, len(scenes), chunk)]
    labels = ", ".join(f"{noise * 1000:g}" for _, noise in noise_levels)
    results = _pool_map(
        params,
        feature_sets,
        _rescan_chunk,
        tasks,
        params.perception_study.workers,
        progress,
        f"rescan {labels} mm",
        "chunk",
        client,
    )
    out = {}
    for i, _ in noise_levels:
        packed = [
            tuple(np.concatenate([r[i][0][v][part] for r in results]) for part in (0, 1))
            for v in range(len(feature_sets))
        ]
        out[i] = packed, np.sum([r[i][1] for r in results], axis=0) / len(scenes)
    return out


def _observe(worker: _Worker, task):
    """A placement's (group, image, truth); with ``scan_only`` the scan alone (truth None),
    its draws those of the full observation's first half."""
    from traversa.experiments import sim_to_real

    group, index, repeat, placement, profile, scan_only = task
    params = worker.params
    rng = sim_to_real.placement_rng(params.sim_to_real.seed, "reality", index, repeat)
    if scan_only:
        *_, image = sim_to_real.scan_placement(worker.world, params, placement, profile, rng)
        return group, image, None
    seen = sim_to_real.observe_placement(worker.world, params, placement, profile, rng)
    return group, seen.image, seen.truth


def _features_of(worker: _Worker, images) -> list[np.ndarray]:
    """Per feature set, the (n, features) matrix of ``images``."""
    p = worker.params.scanner
    return [np.stack([compute_features(im, p, fp) for im in images]) for fp in worker.feature_sets]


def profiles(params: Params) -> dict:
    """The profiles each variant meets: notebook 06's reality profile, and the same with
    ``perception_study.harsh_range_noise_std_m`` of range noise per reading (a scanner
    whose pixels are as noisy as its readings: no averaging of 720 x 720 to 360 x 360)."""
    harsh = dataclasses.replace(
        params.reality, range_noise_std_m=params.perception_study.harsh_range_noise_std_m
    )
    return {"reality": params.reality, "harsh": harsh}


def observe_profiles(params: Params, progress: bool = True, client=None) -> dict:
    """Per profile of :func:`profiles`, the scans and outcomes of notebook 06's Fig. 6 and
    office placements with 06's draws: a list of (group, image, truth).

    A profile with the physics of an earlier one (``reality.same_physics``: the same draws
    give the same outcomes) is only scanned; its outcomes are the earlier one's.
    """
    from traversa.experiments import reality, sim_to_real

    placements = sim_to_real.fig6_placements(params) + sim_to_real.office_placements(params)
    every = profiles(params)
    seen: dict[str, list] = {}
    for name, profile in every.items():
        twin = next(
            (k for k in seen if reality.same_physics(every[k], profile, params.scanner)), None
        )
        tasks = [  # numbered as notebook 06 numbers them, so the draws are its draws
            (placement.group, i, r, placement, profile, twin is not None)
            for i, placement in enumerate(placements)
            for r in range(params.sim_to_real.repeats)
        ]
        desc = f"{'scans' if twin is not None else 'placements'} {name}"
        done = _pool_map(
            params,
            [],
            _observe,
            tasks,
            params.perception_study.workers,
            progress,
            desc,
            "placement",
            client,
        )
        if twin is not None:
            done = [
                (g, image, t) for (g, image, _), (_, _, t) in zip(done, seen[twin], strict=True)
            ]
        seen[name] = done
    return seen


def placement_features(
    params: Params,
    feature_sets: list[FeatureParams],
    images,
    progress: bool = True,
    client=None,
    chunk: int = 25,
) -> list[np.ndarray]:
    """Per feature set, the (n, features) matrix of ``images``, computed in chunks on the
    engine's workers."""
    chunks = [images[lo : lo + chunk] for lo in range(0, len(images), chunk)]
    results = _pool_map(
        params,
        feature_sets,
        _features_of,
        chunks,
        params.perception_study.workers,
        progress,
        "placement features",
        "chunk",
        client,
    )
    return [np.concatenate([r[k] for r in results]) for k in range(len(feature_sets))]


def _learn(worker: _Worker, task):
    """The protocol on one variant's features; the model set and what the rows need."""
    from traversa.learning import training
    from traversa.storage import dataset
    from traversa.world.robot import make_actions

    (distances, counts), fp, labels, names, protocol, seed = task
    X = dataset.unpack_features(distances, counts, worker.params.scanner, fp)
    result = training.run_protocol(X, labels, names, protocol, seed)
    headings = [a.heading_deg for a in make_actions(worker.params.actions)]
    summary = [
        (r.name, r.test_accuracy, r.balanced_accuracy, r.n_selected, r.train_afforded_share)
        for r in result.actions
    ]
    return result.model_set(headings), summary, result.split.test


# -- the study ---------------------------------------------------------------------------


def _fingerprint(params: Params) -> str:
    from traversa.storage import dataset

    relevant = {
        "dataset": dataset.fingerprint(params),
        "study": dataclasses.asdict(params.perception_study) | {"workers": None},
        "learning": dataclasses.asdict(params.learning),
        "reality": dataclasses.asdict(params.reality),
        "sim_to_real": dataclasses.asdict(params.sim_to_real),
        "features": dataclasses.asdict(params.features),
    }
    return json.dumps(relevant, sort_keys=True, default=str)


def run_study(params: Params, data, progress: bool = True) -> pd.DataFrame:
    """One row per (variant, training noise, action): in-simulation test accuracy, balanced
    and majority accuracy, features kept, the Fig. 6 and office accuracy in the reality
    profile and in its harsh variant (``profiles``), and the feature time; written, all but
    the time, to ``perception_study.out_dir``/results.csv, with the per-variant floor-bin
    shares (variants.csv).

    ``data`` is the loaded episode dataset (``dataset.load_dataset``): its scenes and
    labels are used, never its features. Noise levels already done by an interrupted run
    with the same parameters are kept (``partial/``).
    """
    with engine.session(params.perception_study.workers, params.engine.scheduler) as client:
        return _run_study(params, data, progress, client)  # one cluster for every loop


def _run_study(params: Params, data, progress: bool, client) -> pd.DataFrame:
    from traversa.storage import dataset

    study = params.perception_study
    n = study.n_episodes
    if data.labels.shape[0] < n:
        raise dataset.DatasetError(
            f"perception_study.n_episodes is {n}, the dataset holds {data.labels.shape[0]}"
        )
    out = Path(study.out_dir)
    partial = out / "partial"
    stamp = partial / "fingerprint.json"
    fp = _fingerprint(params)
    if partial.exists() and (not stamp.exists() or stamp.read_text() != fp):
        for old in partial.glob("*"):
            old.unlink()
    partial.mkdir(parents=True, exist_ok=True)
    dataset.atomic_write(stamp, lambda t: t.write_text(fp))

    kinds = variants(params)
    feature_sets = [v.features for v in kinds]
    scenes = data.episodes["scene"].tolist()[:n]
    labels = data.labels[:n]
    names = data.actions
    protocol = dataclasses.replace(params.learning, n_test=n // 3, n_relief=n // 3)

    def done(noise_index: int) -> Path:
        return partial / f"noise_{noise_index}.csv"

    pending = [(i, noise) for i, noise in enumerate(study.noise_std_m) if not done(i).exists()]
    if pending:
        met = observe_profiles(params, progress, client)  # per profile: (group, image, truth)
        met_vectors = {  # per profile and variant: the same images whatever the noise
            k: placement_features(
                params, feature_sets, [image for _, image, _ in seen], progress, client
            )
            for k, seen in met.items()
        }
        rescanned = rescan(params, scenes, pending, feature_sets, progress, client=client)
    variant_rows = []
    tables = []
    for noise_index, noise in enumerate(study.noise_std_m):
        if done(noise_index).exists():
            tables.append(pd.read_csv(done(noise_index)))
            continue
        packed, seconds = rescanned.pop(noise_index)
        tasks = [
            (features, fp, labels, names, protocol, study.split_seed)
            for features, fp in zip(packed, feature_sets, strict=True)
        ]
        learned = _pool_map(
            params, [], _learn, tasks, study.workers, progress, "protocols", "variant", client
        )
        del packed, tasks
        rows = []
        for k, (variant, (models, summary_rows, test), sec) in enumerate(
            zip(kinds, learned, seconds, strict=True)
        ):
            accuracy = {}
            for profile, seen in met.items():
                groups = np.array([g for g, _, _ in seen])
                truth = np.stack([t for _, _, t in seen])
                vectors = met_vectors[profile][k]
                right = (models.decisions(vectors) > 0) == truth
                for group in ("fig6", "office"):
                    accuracy[f"{group}_{profile}_accuracy"] = right[groups == group].mean(axis=0)
            for a, (name, test_acc, balanced, n_selected, afforded) in enumerate(summary_rows):
                majority = afforded >= 0.5
                row = {
                    "variant": variant.name,
                    "normals": variant.features.normals,
                    "support_m": (
                        variant.features.normal_support_m
                        if variant.features.normals == "plane"
                        else np.nan
                    ),
                    "train_noise_m": noise,
                    "action": name,
                    "test_accuracy": test_acc,
                    "balanced_accuracy": balanced,
                    "majority_accuracy": float(np.mean(labels[test, a] == majority)),
                    "n_selected": n_selected,
                    "feature_ms": 1000 * sec,
                }
                row.update({k: float(v[a]) for k, v in accuracy.items()})
                rows.append(row)
        table = pd.DataFrame(rows)
        dataset.atomic_write(done(noise_index), lambda t, table=table: table.to_csv(t, index=False))
        tables.append(table)

    for variant in kinds:
        variant_rows.append(
            {
                "variant": variant.name,
                "floor_bin_share_1cm": floor_bin_share(
                    params, variant.features, 0.01, study.floor_draws
                ),
                "floor_bin_share_noiseless": floor_bin_share(params, variant.features, 0.0, 1),
            }
        )
    results = pd.concat(tables, ignore_index=True)
    out.mkdir(parents=True, exist_ok=True)
    # Without the feature times (``feature_times`` reads them off the returned frame): the
    # same parameters give the same bytes, so DVC keeps the stages that read the study.
    kept = results.drop(columns=["feature_ms"])
    dataset.atomic_write(out / "results.csv", lambda t: kept.to_csv(t, index=False))
    shares = pd.DataFrame(variant_rows)
    dataset.atomic_write(out / "variants.csv", lambda t: shares.to_csv(t, index=False))
    for old in partial.glob("*"):
        old.unlink()
    partial.rmdir()
    return results


def read_variants(params: Params) -> pd.DataFrame:
    """The per-variant table (floor-bin shares) a finished study wrote."""
    return pd.read_csv(Path(params.perception_study.out_dir) / "variants.csv")


def read_results(params: Params) -> pd.DataFrame:
    """The per-(variant, noise, action) table a finished study wrote."""
    return pd.read_csv(Path(params.perception_study.out_dir) / "results.csv")


def default_variant(params: Params) -> str:
    """The name of the variant that ``params.features`` is (KeyError if none is)."""
    for v in variants(params):
        if v.features == params.features:
            return v.name
    raise KeyError(f"features {params.features} are none of the study's variants")


def mark_default(table: pd.DataFrame, params: Params) -> pd.DataFrame:
    """``table`` with a ``default`` column: the row of the pipeline's own perception
    (``features`` and ``scanner.noise_std_m`` of ``params``)."""
    name = default_variant(params)
    out = table.copy()
    out.insert(
        0,
        "default",
        (out["variant"] == name) & np.isclose(out["train_noise_m"], params.scanner.noise_std_m),
    )
    return out


def feature_times(results: pd.DataFrame) -> dict:
    """Milliseconds per image of each variant at each training noise, from ``run_study``'s
    frame: ``{"ms_per_image": {variant: {"5 mm": ms}}}`` (``reports/metrics``'s
    perception_study_times.json)."""
    first = results.groupby(["variant", "train_noise_m"], sort=False)["feature_ms"].first()
    out: dict = {}
    for (variant, noise), ms in first.items():
        out.setdefault(variant, {})[noise_label(noise)] = round(float(ms), 2)
    return {"ms_per_image": out}


def summary(results: pd.DataFrame, shares: pd.DataFrame) -> pd.DataFrame:
    """One row per (variant, training noise): accuracies averaged over the actions, the
    worst action's test accuracy, the reality accuracies, floor-bin share, and the feature
    time when ``results`` holds it (``run_study``'s frame; results.csv does not)."""
    times = {"feature_ms": ("feature_ms", "first")} if "feature_ms" in results else {}
    table = (
        results.groupby(["variant", "train_noise_m"], sort=False)
        .agg(
            test_accuracy=("test_accuracy", "mean"),
            worst_test_accuracy=("test_accuracy", "min"),
            balanced_accuracy=("balanced_accuracy", "mean"),
            majority_accuracy=("majority_accuracy", "mean"),
            fig6_reality_accuracy=("fig6_reality_accuracy", "mean"),
            office_reality_accuracy=("office_reality_accuracy", "mean"),
            fig6_harsh_accuracy=("fig6_harsh_accuracy", "mean"),
            office_harsh_accuracy=("office_harsh_accuracy", "mean"),
            n_selected=("n_selected", "mean"),
            **times,
        )
        .reset_index()
    )
    return table.merge(shares, on="variant", how="left")


def metrics(table: pd.DataFrame) -> dict:
    """The metrics file's view of the study: the default row, and every row."""
    columns = [
        "variant",
        "train_noise_m",
        "test_accuracy",
        "worst_test_accuracy",
        "balanced_accuracy",
        "majority_accuracy",
        "fig6_reality_accuracy",
        "office_reality_accuracy",
        "fig6_harsh_accuracy",
        "office_harsh_accuracy",
        "floor_bin_share_1cm",
        "feature_ms",
    ]
    columns = [c for c in columns if c in table]

    def row(r) -> dict:
        return {c: (r[c] if isinstance(r[c], str) else round(float(r[c]), 4)) for c in columns}

    rows = [row(r) for _, r in table.iterrows()]
    (default,) = [row(r) for _, r in table.iterrows() if r["default"]]
    return {"default": default, "variants": rows}
