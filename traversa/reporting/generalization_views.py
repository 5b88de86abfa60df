"""Notebook 05's prose and markdown (Sec. V-C, Table I): Table I as markdown beside the
paper's, the lying cylinders' band in a sentence, and the discussion, every number from
the results and every claim worded by them."""

from __future__ import annotations

import pandas as pd

from traversa.config import SHAPES, Params
from traversa.experiments.generalization import (
    TableResult,
    comparison_table,
    paper_table,
    pattern,
    training_cases,
)
from traversa.experiments.single_object import GeneralizationData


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
