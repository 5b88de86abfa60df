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


def table1_markdown(result: TableResult, data: GeneralizationData, params: Params) -> str:
    """``reports/table1.md``: Table I, ours (mean +- std over splits) beside the paper's."""
    g = params.generalization
    share = data.afforded_share()
    n_seeds = result.runs["seed"].nunique()
    lines = [
        "# Table I: generalization to novel objects (paper Sec. V-C)",
        "",
        f"Accuracy (%) of the `{g.action}` model on each test type alone: ours as mean ± std "
        f"over {n_seeds} random splits, the paper's in brackets. Rows: the types trained on "
        f"({g.n_relief} ReliefF + {g.n_select} threshold episodes per case, shared equally by "
        f"the case's types); {g.n_test_per_shape} held-out test episodes per type and split.",
        "",
        comparison_table(result).to_markdown(index=False),
        "",
        f"Afforded share of the `{g.action}` action over each type's episodes: "
        + ", ".join(f"{s} {100 * v:.1f}%" for s, v in share.items())
        + " (the paper's lying cylinders: 46.6%, from its cases 1 and 2).",
        "",
        "Made by `notebooks/05_generalization.ipynb` (DVC stage `05_generalization`).",
        "",
    ]
    return "\n".join(lines)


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


def band_sentence(band: pd.DataFrame, afforded_share: float) -> str:
    """Notebook 05's reading of ``lying_cylinder_band``, in a sentence from its numbers."""
    rolls = band[band["afforded_share"] >= 0.5]["off_axis_deg"].tolist()
    span = f"{rolls[0].split('-')[0]}-{rolls[-1].split('-')[1]} deg" if rolls else "no band"
    return (
        f"Our lying cylinders roll (half or more traversable) within {span} off the normal to"
        f" the push; {100 * afforded_share:.1f}% of them are traversable against the"
        f" paper's 46.6% (cases 1 and 2 of its Table I): "
        + (
            "more of ours roll, which moves the lying-cylinder column of the one-class cases"
            " (a constant model scores the share of its class)."
            if afforded_share > 0.466
            else "no more of ours roll than the paper's."
        )
    )


def discussion(result: TableResult, data: GeneralizationData, params: Params) -> str:
    """Notebook 05's discussion as markdown, every number from ``result`` (our Table I
    over the split seeds) beside the paper's, every claim worded by the numbers."""
    shapes = list(SHAPES)
    ours, paper = result.mean, paper_table()
    p = pattern(result, data)
    cases = training_cases()
    one = p["one_class_cases"]
    lying = "cylinder_lying"
    text = [
        "**One class seen, one class predicted.** "
        + (
            f"Cases {one} saw one class only (the paper: {p['paper_one_class_cases']}): the"
            " protocol falls back to a constant model, which scores 100% on the types of its"
            " class and 0% on the others. On the lying cylinders it scores "
            + ", ".join(
                f"{ours.loc[ours['case'] == c, lying].iloc[0]:.1f}%"
                f" (paper {paper.loc[paper['case'] == c, lying].iloc[0]:g}%)"
                for c in one
            )
            + ": the share of its class, set by how many of them roll (above)."
            if one
            else "No case saw one class only."
        )
    ]
    novel_cells = [
        (n, s, float(ours.loc[ours["case"] == n, s].iloc[0]))
        for n, case in enumerate(cases, start=1)
        if n not in one
        for s in shapes
        if s not in case
    ]
    if novel_cells:
        low = sorted(novel_cells, key=lambda x: x[2])[:3]
        text.append(
            "**Both classes seen: the novel types.** Over the other cases the accuracy on the"
            f" types left out of training is {p['novel_type_accuracy_%']['mean']:.1f}% on"
            f" average and {p['novel_type_accuracy_%']['min']:.1f}% at the lowest; the lowest"
            " cells: "
            + "; ".join(
                f"case {n}, {s.replace('_', ' ')} {v:.1f}%"
                f" (paper {paper.loc[paper['case'] == n, s].iloc[0]:g}%)"
                for n, s, v in low
            )
            + "."
        )
    alone = p["lying_cylinder_alone_%"]
    text.append(
        "**The lying cylinder alone (case 4).** Trained only on lying cylinders, the model"
        " scores "
        + ", ".join(
            f"{s.replace('_', ' ')} {alone[s]:.1f}% (paper {paper.loc[3, s]:g}%)" for s in shapes
        )
        + (
            ": it generalizes to the types it never met."
            if min(alone[s] for s in shapes if s != lying) >= 80
            else ": it does not carry over to every type here."
        )
    )
    diff = (ours[shapes] - paper[shapes]).abs()
    cells = [
        (int(ours["case"].iloc[i]), s, float(diff.iloc[i][s]))
        for i in range(len(ours))
        for s in shapes
    ]
    worst = sorted(cells, key=lambda x: -x[2])[:4]
    text.append(
        "**Where we differ.** Over all cells the mean absolute difference to the paper is"
        f" {round(float(diff.to_numpy().mean()), 2):.1f} points (as in the metrics); the largest: "
        + "; ".join(
            f"case {n} {s.replace('_', ' ')}: ours"
            f" {ours.loc[ours['case'] == n, s].iloc[0]:.1f}%, paper"
            f" {paper.loc[paper['case'] == n, s].iloc[0]:g}%"
            for n, s, _ in worst
        )
        + "."
    )
    by_case = result.runs.groupby("case")[["n_selected", "n_varying"]].mean()
    with_lying = [n for n, case in enumerate(cases, start=1) if lying in case]
    kept_lying = by_case.loc[with_lying, "n_selected"]
    kept_other = by_case.drop(index=with_lying + one, errors="ignore")["n_selected"]
    n_features = data.features.shape[1]
    text.append(
        "**Features kept.** The cases with lying cylinders keep"
        f" {kept_lying.min():.0f}-{kept_lying.max():.0f} features on average over the splits"
        f" (at most {100 * kept_lying.max() / n_features:.2f}% of {n_features})"
        + (
            f", the others (with both classes) {kept_other.min():.0f}-{kept_other.max():.0f}"
            if len(kept_other)
            else ""
        )
        + (
            ": above the paper's 400 (1.1%); the paper's Table I gives no counts per case"
            " to compare."
            if kept_lying.max() > 400
            else ": below the paper's 100."
            if kept_lying.max() < 100
            else ": within the paper's 100-400."
        )
    )
    return "\n\n".join(text)
