"""Table I of Ugur et al. (ICRA 2007), Sec. V-C: do affordances learned on some object types
carry over to types never seen? One object ahead of the robot, the forward action only;
the protocol of Sec. V-A trained on each of the 15 non-empty subsets of the four types,
tested on each type alone.

The episodes come from ``traversa.experiments.single_object``; here are the cases, the splits with a
test set per type, and the table beside the paper's.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass

import numpy as np
import pandas as pd

from traversa.config import SHAPES, Params
from traversa.experiments.single_object import GeneralizationData
from traversa.learning.models import ConstantModel
from traversa.learning.training import Split, run_on_split

__all__ = [
    "PAPER_TABLE1",
    "TableResult",
    "comparison_table",
    "lying_cylinder_band",
    "metrics",
    "paper_table",
    "pattern",
    "run_case",
    "run_table",
    "split_for_case",
    "table1",
    "test_sets",
    "training_cases",
]

#: Table I of the paper, as restored in ``paper/NOTES.md``: accuracy (%) per case (rows in
#: the paper's order, see :func:`training_cases`) and test type (columns in ``SHAPES`` order).
PAPER_TABLE1 = np.array(
    [
        [100, 0, 100, 53.4],
        [0, 100, 0, 46.6],
        [100, 0, 100, 53.3],
        [100, 83.8, 100, 94.7],
        [100, 100, 100, 86.4],
        [100, 0, 100, 53.4],
        [100, 83.8, 100, 95.6],
        [99.2, 100, 100, 85.9],
        [100, 100, 100, 93.8],
        [100, 83.8, 100, 94.7],
        [100, 100, 100, 86.4],
        [100, 100, 100, 95.6],
        [100, 83.8, 100, 95.6],
        [100, 100, 100, 94.7],
        [100, 100, 100, 94.7],
    ]
)


def training_cases(shapes=SHAPES) -> list[tuple[str, ...]]:
    """The 15 non-empty subsets of the shapes in the paper's order: by size, then
    lexicographically in the order of ``shapes`` (case 1 is ``(box,)``, case 15 all four)."""
    return [c for k in range(1, len(shapes) + 1) for c in itertools.combinations(shapes, k)]


def test_sets(data: GeneralizationData, seed: int, n_test: int) -> tuple[dict, dict]:
    """Per shape its test episodes and its training pool (the rest), drawn from ``seed``.

    The same test sets serve every case of this seed, so the cases are compared on the
    same episodes; no test episode is ever in a training pool.
    """
    rng = np.random.default_rng(seed)
    test, pool = {}, {}
    for shape in SHAPES:
        rows = data.indices(shape)
        perm = rows[rng.permutation(rows.size)]
        test[shape], pool[shape] = perm[:n_test], perm[n_test:]
    return test, pool


def split_for_case(
    case: tuple[str, ...], number: int, seed: int, test: dict, pool: dict, n_relief, n_select
) -> Split:
    """The protocol's split for one case: ``n_relief + n_select`` training episodes shared
    as equally as possible by the case's shapes (the first of each pool), shuffled, the
    first ``n_relief`` for ReliefF; the test part holds every shape's test set, in
    ``SHAPES`` order."""
    n_train = n_relief + n_select
    counts = [n_train // len(case) + (i < n_train % len(case)) for i in range(len(case))]
    for shape, count in zip(case, counts, strict=True):
        if pool[shape].size < count:
            raise ValueError(f"{shape}: {pool[shape].size} training episodes, case needs {count}")
    train = np.concatenate([pool[s][:c] for s, c in zip(case, counts, strict=True)])
    train = train[np.random.default_rng([seed, number]).permutation(train.size)]
    return Split(
        relief=train[:n_relief],
        select=train[n_relief:],
        test=np.concatenate([test[s] for s in SHAPES]),
    )


def run_case(data: GeneralizationData, split: Split, params: Params, seed=None) -> dict:
    """The protocol on one case's split; per test shape the accuracy of the final model.

    Only the columns that vary over the case's training episodes are passed on: a column
    constant there gets ReliefF weight 0 and SVM weight 0 in any case (many are, with one
    object in view), so the result is the one on all columns (up to the summation order
    of the distances, and the order of zero-weight features) at a fraction of the cost.
    """
    train = split.train
    varies = np.flatnonzero(data.features[train].min(axis=0) != data.features[train].max(axis=0))
    rows = np.concatenate([split.relief, split.select, split.test])
    local = np.cumsum([0, split.relief.size, split.select.size, split.test.size])
    local_split = Split(*(np.arange(local[i], local[i + 1]) for i in range(3)))
    features = data.features[np.ix_(rows, varies)]
    result = run_on_split(
        features, data.labels[rows, None], [data.action], params.learning, local_split, seed
    )
    action = result.actions[0]
    afforded = action.test_afforded
    y_test = data.labels[split.test]
    shapes = data.shape[split.test]
    row = {
        "model": "constant" if isinstance(action.model, ConstantModel) else "linear_svm",
        "n_selected": action.n_selected,
        "n_varying": int(varies.size),
        "selected": varies[action.selected],
        "train_afforded_share": action.train_afforded_share,
    }
    for shape in SHAPES:
        mask = shapes == shape
        row[shape] = float(np.mean(afforded[mask] == y_test[mask]))
        row[f"{shape}_predicted_afforded"] = float(np.mean(afforded[mask]))
    return row


@dataclass(eq=False)
class TableResult:
    runs: pd.DataFrame
    """One row per seed and case: accuracy per test shape (0-1), model kind, selection."""
    mean: pd.DataFrame
    """Per case: mean accuracy (%) over seeds per test shape."""
    std: pd.DataFrame
    """Per case: sample std (ddof=1) of the accuracy (%) over seeds per test shape."""


def run_table(data: GeneralizationData, params: Params, seeds=None) -> TableResult:
    """Every case on every split seed (default ``generalization.split_seeds``)."""
    g = params.generalization
    seeds = list(g.split_seeds if seeds is None else seeds)
    rows = []
    for seed in seeds:
        test, pool = test_sets(data, seed, g.n_test_per_shape)
        for number, case in enumerate(training_cases(), start=1):
            split = split_for_case(case, number, seed, test, pool, g.n_relief, g.n_select)
            row = run_case(data, split, params, seed)
            rows.append({"seed": seed, "case": number, "trained_on": "+".join(case), **row})
    runs = pd.DataFrame(rows)
    grouped = runs.groupby(["case", "trained_on"], sort=True)[list(SHAPES)]
    mean = (100 * grouped.mean()).reset_index()
    std = (100 * grouped.std(ddof=1)).reset_index()
    return TableResult(runs=runs, mean=mean, std=std)


def table1(result: TableResult) -> pd.DataFrame:
    """``reports/table1.csv``: case, trained_on, and the mean accuracy (%) per test shape."""
    return result.mean[["case", "trained_on", *SHAPES]].round(1)


def paper_table() -> pd.DataFrame:
    """The paper's Table I in the layout of :func:`table1`."""
    cases = training_cases()
    return pd.DataFrame(
        {
            "case": np.arange(1, len(cases) + 1),
            "trained_on": ["+".join(c) for c in cases],
            **{s: PAPER_TABLE1[:, i] for i, s in enumerate(SHAPES)},
        }
    )


def comparison_table(result: TableResult) -> pd.DataFrame:
    """Per case and test shape: ours as mean +- std, then the paper's value."""
    paper = paper_table()
    out = result.mean[["case", "trained_on"]].copy()
    for shape in SHAPES:
        out[shape] = [
            f"{m:.1f} ± {s:.1f} ({p:g})"
            for m, s, p in zip(result.mean[shape], result.std[shape], paper[shape], strict=True)
        ]
    return out


def pattern(result: TableResult, data: GeneralizationData) -> dict:
    """The paper's claims, measured: which cases saw one class only and predicted it
    everywhere, and how well the others did on the types they never saw."""
    runs = result.runs
    share = data.afforded_share()
    cases = training_cases()
    one_class, novel = [], []
    for number, case in enumerate(cases, start=1):
        of_case = runs[runs["case"] == number]
        if (of_case["model"] == "constant").all():
            one_class.append(number)
        else:
            for shape in SHAPES:
                if shape not in case:
                    novel.append(100 * of_case[shape].mean())
    return {
        "afforded_share_%": {s: round(100 * v, 1) for s, v in share.items()},
        "one_class_cases": one_class,
        "paper_one_class_cases": [1, 2, 3, 6],
        "novel_type_accuracy_%": {
            "mean": round(float(np.mean(novel)), 1) if novel else None,
            "min": round(float(np.min(novel)), 1) if novel else None,
        },
        "lying_cylinder_alone_%": {
            s: round(float(100 * runs.loc[runs["case"] == 4, s].mean()), 1) for s in SHAPES
        },
    }


def metrics(result: TableResult, data: GeneralizationData, params: Params) -> dict:
    """``reports/metrics/generalization.json``: the protocol, Table I beside the paper's,
    the measured pattern."""
    g = params.generalization
    paper = paper_table()
    diff = np.abs(result.mean[list(SHAPES)].to_numpy() - paper[list(SHAPES)].to_numpy())
    by_case = result.runs.groupby("case")
    return {
        "action": g.action,
        "episodes_per_shape": g.episodes_per_shape,
        "n_test_per_shape": g.n_test_per_shape,
        "n_train_per_case": g.n_relief + g.n_select,
        "n_relief": g.n_relief,
        "n_select": g.n_select,
        "split_seeds": list(g.split_seeds),
        "mean_abs_difference_to_paper_pct_points": round(float(diff.mean()), 2),
        "pattern": pattern(result, data),
        "lying_cylinder_band": lying_cylinder_band(data).round(4).to_dict(orient="records"),
        "cases": [
            {
                "case": int(m.case),
                "trained_on": m.trained_on,
                "model": sorted(set(by_case.get_group(m.case)["model"])),
                "n_selected_mean": round(float(by_case.get_group(m.case)["n_selected"].mean()), 1),
                "accuracy_%": {
                    s: {
                        "mean": round(float(getattr(m, s)), 2),
                        "std": round(float(result.std.loc[i, s]), 2),
                        "paper": float(paper.loc[i, s]),
                    }
                    for s in SHAPES
                },
            }
            for i, m in enumerate(result.mean.itertuples())
        ],
    }


def lying_cylinder_band(data: GeneralizationData, bin_deg: float = 15.0) -> pd.DataFrame:
    """Afforded share of the lying-cylinder episodes by the angle between their axis and the
    normal to the push (|yaw - 90| deg): where the physics lets them roll."""
    rows = data.indices("cylinder_lying")
    scenes = data.episodes["scene"].to_numpy()[rows]
    yaw = np.array([json.loads(s)["objects"][0]["yaw_deg"] for s in scenes])
    edges = np.arange(0.0, 90.0 + bin_deg, bin_deg)
    which = np.clip(np.digitize(np.abs(yaw - 90.0), edges) - 1, 0, len(edges) - 2)
    labels = data.labels[rows]
    bins = range(len(edges) - 1)
    return pd.DataFrame(
        {
            "off_axis_deg": [f"{edges[b]:.0f}-{edges[b + 1]:.0f}" for b in bins],
            "episodes": [int(np.sum(which == b)) for b in bins],
            "afforded_share": [
                float(labels[which == b].mean()) if np.any(which == b) else float("nan")
                for b in bins
            ],
        }
    )
