"""Notebook 02 (Sec. IV-B, V-A): per-action accuracy beside the paper's, the threshold
search and learning curves, the ablation, the scene sweep."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from traversa.palette import OKABE_ITO
from traversa.reporting.style import (
    outside_legend,
    zoomed_limits,
)

#: The paper's Sec. V-A: accuracy range over the 7 actions and selected features per action.
PAPER_ACCURACY_RANGE = (0.930, 0.951)


PAPER_SELECTED_RANGE = (100, 400)


PAPER_MAX_SHARE = 0.011


def paper_learning_claims() -> dict:
    """The paper's Sec. V-A figures, as ``learning.json`` keeps them beside ours."""
    return {
        "accuracy_range": list(PAPER_ACCURACY_RANGE),
        "n_selected_range": list(PAPER_SELECTED_RANGE),
        "max_share_selected": PAPER_MAX_SHARE,
    }


def by_heading(names, headings) -> list[int]:
    """Action indices from the leftmost heading to the rightmost (+ is left)."""
    return sorted(range(len(names)), key=lambda i: -headings[i])


def learning_table(summary: pd.DataFrame, headings) -> pd.DataFrame:
    """Per action our test accuracy and selection beside the paper's ranges."""
    lo, hi = PAPER_ACCURACY_RANGE
    return pd.DataFrame(
        {
            "action": summary["action"],
            "heading_deg": list(headings),
            "test_accuracy_%": (100 * summary["test_accuracy"]).round(1),
            "paper_accuracy_%": f"{100 * lo:.1f}-{100 * hi:.1f}",
            "balanced_accuracy_%": (100 * summary["balanced_accuracy"]).round(1),
            "n_selected": summary["n_selected"],
            "share_selected_%": (100 * summary["share_selected"]).round(2),
            "paper_n_selected": f"{PAPER_SELECTED_RANGE[0]}-{PAPER_SELECTED_RANGE[1]}",
            "tn": summary["tn"],
            "fp": summary["fp"],
            "fn": summary["fn"],
            "tp": summary["tp"],
        }
    )


def plot_search_curves(curves: pd.DataFrame, chosen: pd.DataFrame, ax=None):
    """Selection-part accuracy against the number of features kept, per action."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4))
    for name, rows in curves.groupby("action", sort=False):
        line = ax.plot(rows["m"], 100 * rows["selection_accuracy"], marker="o", ms=3, label=name)[0]
        m = int(chosen.loc[chosen["action"] == name, "n_selected"].iloc[0])
        pick = rows[rows["m"] == m]
        ax.plot(pick["m"], 100 * pick["selection_accuracy"], "*", ms=12, color=line.get_color())
    ax.set_xscale("log")
    ax.set_xlabel("features kept (top m by ReliefF weight)")
    ax.set_ylabel("accuracy on the selection part (%)")
    ax.set_title("threshold search (stars: chosen)")
    outside_legend(ax, title="action")
    ax.grid(alpha=0.3)
    return ax


def plot_learning_curve(curve: pd.DataFrame, ax=None, majority: float | None = None):
    """Test accuracy against training episodes, per action and their mean; the paper's
    range and (given) the majority answer's accuracy for scale."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    for name, rows in curve.groupby("action", sort=False):
        ax.plot(rows["size"], 100 * rows["test_accuracy"], marker="o", ms=3, lw=1, label=name)
    mean = curve.groupby("size")["test_accuracy"].mean()
    ax.plot(mean.index, 100 * mean.values, "k-", lw=2.5, label="mean")
    lo, hi = PAPER_ACCURACY_RANGE
    ax.axhspan(100 * lo, 100 * hi, color=OKABE_ITO["green"], alpha=0.2, label="paper")
    if majority is not None:
        ax.axhline(100 * majority, color="k", ls="--", lw=1, label="majority answer")
    ax.set_xscale("log")
    sizes = sorted(curve["size"].unique())
    ax.set_xticks(sizes, [f"{int(n)}" for n in sizes])
    ax.minorticks_off()
    ax.set_xlabel("training episodes (half ReliefF, half threshold)")
    ax.set_ylabel("test accuracy (%)")
    outside_legend(ax)
    ax.grid(alpha=0.3)
    return ax


def majority_share(summary: pd.DataFrame) -> float:
    """Mean over the actions of the test accuracy of answering each action's majority
    class (from the confusion counts of ``summary``)."""
    n = summary[["tn", "fp", "fn", "tp"]].sum(axis=1)
    afforded = (summary["tp"] + summary["fn"]) / n
    return float(np.maximum(afforded, 1 - afforded).mean())


ABLATION_LABELS = {
    "linear_svc": "linear SVM",
    "linear_svm": "linear SVM",
    "rbf_svc": "RBF SVM",
    "logistic_regression": "logistic regression",
    "random_forest": "random forest",
}


def ablation_label(features: str, classifier: str) -> str:
    """``("relieff_selected", "linear_svc")`` as "ReliefF-selected features, linear SVM"."""
    words = features.replace("_", " ").replace("relieff selected", "ReliefF-selected")
    if not words.endswith("features"):
        words += " features"
    key = classifier.replace(" ", "_")
    return f"{words}, {ABLATION_LABELS.get(key, classifier.replace('_', ' '))}"


def plot_ablation(ablation_pct: pd.DataFrame, majority: float, ax=None):
    """Mean test accuracy per (features, classifier), a dot each with its value written
    beside it, with the paper's range and the majority answer's accuracy; the axis spans
    the data (``zoomed_limits``), so that half a point between two rows shows."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.5))
    labels = [ablation_label(f, c) for f, c in ablation_pct.index]
    y = np.arange(len(labels))
    means = ablation_pct["mean"].to_numpy(dtype=float)
    ax.plot(means, y, "o", color=OKABE_ITO["blue"], label="ours")
    for yi, m in zip(y, means, strict=True):
        ax.annotate(f"{m:.1f}", (m, yi), xytext=(5, 0), textcoords="offset points", va="center")
    ax.set_yticks(y, labels)
    ax.invert_yaxis()
    lo, hi = PAPER_ACCURACY_RANGE
    ax.axvspan(100 * lo, 100 * hi, color=OKABE_ITO["green"], alpha=0.3, label="paper")
    ax.axvline(100 * majority, color="k", ls="--", lw=1, label="majority answer")
    ax.set_xlabel("mean test accuracy over the actions (%)")
    ax.set_xlim(*zoomed_limits([*means, 100 * majority, 100 * lo, 100 * hi], right_pad=1.5))
    ax.grid(axis="x", alpha=0.3)
    outside_legend(ax)
    return ax


def ablation_table(ablation: pd.DataFrame) -> pd.DataFrame:
    """Feature set and classifier against action: test accuracy in percent."""
    table = ablation.pivot_table(
        index=["features", "classifier"], columns="action", values="test_accuracy", sort=False
    )
    table["mean"] = table.mean(axis=1)
    return (100 * table).round(1)


def plot_scene_sweep(table: pd.DataFrame, chosen_m: float, ax=None):
    """Accuracy, balanced accuracy and the majority answer against the scenes' reach."""
    ax = ax or plt.gca()
    x = table["distance_max_m"]
    ax.errorbar(
        x,
        100 * table["test_accuracy"],
        yerr=100 * table["test_accuracy_std"],
        marker="o",
        capsize=3,
        label="accuracy",
    )
    ax.errorbar(
        x,
        100 * table["balanced_accuracy"],
        yerr=100 * table["balanced_accuracy_std"],
        marker="s",
        capsize=3,
        label="balanced accuracy",
    )
    ax.plot(x, 100 * table["majority_accuracy"], "k--", marker=".", label="majority answer")
    lo, hi = PAPER_ACCURACY_RANGE
    ax.axhspan(100 * lo, 100 * hi, color=OKABE_ITO["green"], alpha=0.2, label="paper's accuracy")
    ax.axvline(chosen_m, color="0.5", lw=0.8, ls=":", label="main dataset")
    ax.set_xlabel("objects scattered out to (m): scenes.distance_max_m")
    ax.set_ylabel("test accuracy (%, mean over actions and splits)")
    outside_legend(ax)
    return ax
