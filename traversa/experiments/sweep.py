"""The scenes' reach, swept: what the paper's "within a certain distance" does to the
numbers.

The farther out the 10 objects are scattered, the fewer lie in an action's way: the
afforded share rises, and with it the plain accuracy, whether or not the models learned
more. Each reach gets its own dataset (same root seed, ``scene_sweep.n_episodes``
episodes) and the protocol at a third of the dataset per part, over a few random splits;
the table holds accuracy, balanced accuracy and the majority answer's accuracy side by
side, so the two effects can be told apart.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd

from traversa import engine
from traversa.config import Params


def sweep_params(params: Params, distance_max_m: float) -> Params:
    """``params`` with the scenes' outer radius and the sweep's dataset size."""
    sweep = params.scene_sweep
    return dataclasses.replace(
        params,
        scenes=dataclasses.replace(params.scenes, distance_max_m=distance_max_m),
        episodes=dataclasses.replace(params.episodes, n_episodes=sweep.n_episodes),
    )


def dataset_dir(params: Params, distance_max_m: float) -> Path:
    return Path(params.scene_sweep.out_dir) / f"distance_max_{distance_max_m:.2f}m"


def evaluate(data, params: Params, distance_max_m: float) -> pd.DataFrame:
    """The protocol on one sweep dataset, once per sweep seed; one row per action and seed."""
    from traversa.learning import training

    n = data.features.shape[0]
    protocol = dataclasses.replace(params.learning, n_test=n // 3, n_relief=n // 3)
    rows = []
    for seed in params.scene_sweep.seeds:
        result = training.run_protocol(data.features, data.labels, data.actions, protocol, seed)
        test = result.split.test
        for a, r in enumerate(result.actions):
            majority = r.train_afforded_share >= 0.5
            rows.append(
                {
                    "distance_max_m": distance_max_m,
                    "seed": seed,
                    "action": r.name,
                    "afforded_share": float(np.mean(data.labels[:, a])),
                    "test_accuracy": r.test_accuracy,
                    "balanced_accuracy": r.balanced_accuracy,
                    "majority_accuracy": float(np.mean(data.labels[test, a] == majority)),
                    "n_selected": r.n_selected,
                }
            )
    return pd.DataFrame(rows)


def main_dataset_head(params: Params, p: Params):
    """The main dataset's first episodes if the sweep point ``p`` makes exactly them (the
    same scenes and seed, no more episodes), else None: episode seeds are spawned by index,
    so that reach is never generated twice. None too if the main dataset is not there."""
    from traversa.storage import dataset

    if dataset.fingerprint(p) != dataset.fingerprint(params):
        return None
    if p.episodes.n_episodes > params.episodes.n_episodes:
        return None
    try:
        main = dataset.load_dataset(params.episodes.out_dir, params)
    except dataset.DatasetError:
        return None
    return main.head(p.episodes.n_episodes)


def run_sweep(params: Params, workers: int | None = None, progress: bool = True) -> pd.DataFrame:
    """Make (or finish) every sweep dataset, evaluate each, write ``results.csv``.

    Datasets already complete are loaded, not regenerated; an interrupted generation
    resumes from its chunks, as ``traversa generate`` does. A reach equal to the main
    scenes' takes the main dataset's first episodes (``main_dataset_head``).
    """
    from traversa.experiments.episodes import generate
    from traversa.storage import dataset

    tables = []
    workers = workers or params.episodes.workers
    with engine.session(workers, params.engine.scheduler) as client:  # one cluster, every reach
        for d in params.scene_sweep.distance_max_m:
            p = sweep_params(params, d)
            out = dataset_dir(params, d)
            data = main_dataset_head(params, p)
            if data is not None:
                if progress:
                    print(f"scenes out to {d} m: the main dataset's first episodes")
                tables.append(evaluate(data, params, d))
                continue
            try:
                data = dataset.load_dataset(out, p)
                if data.features.shape[0] != p.episodes.n_episodes:
                    raise dataset.DatasetError("other size")
            except dataset.DatasetError:
                if progress:
                    print(f"scenes out to {d} m: generating {p.episodes.n_episodes} episodes")
                generate(p, out_dir=out, workers=workers, progress=progress, client=client)
                data = dataset.load_dataset(out, p)
            tables.append(evaluate(data, params, d))
    results = pd.concat(tables, ignore_index=True)
    target = Path(params.scene_sweep.out_dir) / "results.csv"
    dataset.atomic_write(target, lambda t: results.to_csv(t, index=False))
    return results


def summary(results: pd.DataFrame) -> pd.DataFrame:
    """Per reach, over actions and seeds: mean of each measure, std of the accuracies."""
    g = results.groupby("distance_max_m")
    return pd.DataFrame(
        {
            "afforded_share": g["afforded_share"].mean(),
            "majority_accuracy": g["majority_accuracy"].mean(),
            "test_accuracy": g["test_accuracy"].mean(),
            "test_accuracy_std": g["test_accuracy"].std(ddof=1),
            "balanced_accuracy": g["balanced_accuracy"].mean(),
            "balanced_accuracy_std": g["balanced_accuracy"].std(ddof=1),
            "n_selected": g["n_selected"].mean(),
        }
    ).reset_index()
