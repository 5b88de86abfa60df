"""Notebook 07 (beyond the paper: curiosity-driven learning, Ugur et al., ICDL 2007): its
figure and tables written from ``curiosity.json`` (its verdicts are the claims ledger's,
``traversa.reporting.claims``)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from traversa.palette import OKABE_ITO

#: Okabe-Ito colours: curiosity's bands, then random choice.
_COLOURS = tuple(OKABE_ITO[k] for k in ("blue", "green", "purple", "orange"))
_RANDOM = OKABE_ITO["vermillion"]


def plot_curves(lines: pd.DataFrame, full: dict[int, float]):
    """Test accuracy (mean over actions, mean +- std over seeds) against the interactions
    executed, one panel per bootstrap size; ``lines`` from ``curiosity.curves``, ``full``:
    bootstrap size -> full-data accuracy (dashed, with its one-point band)."""
    sizes = sorted(lines["bootstrap"].unique())
    fig, axes = plt.subplots(1, len(sizes), figsize=(5.2 * len(sizes), 3.8), squeeze=False)
    for ax, size in zip(axes[0], sizes, strict=True):
        here = lines[lines["bootstrap"] == size]
        groups = [("random", None)] + [
            ("curiosity", b) for b in sorted(here["band"].dropna().unique())
        ]
        for i, (learner, band) in enumerate(groups):
            rows = here[here["learner"] == learner]
            if band is not None:
                rows = rows[rows["band"] == band]
            rows = rows.drop_duplicates("used")  # past its pass, a learner makes no more
            colour = _RANDOM if band is None else _COLOURS[(i - 1) % len(_COLOURS)]
            label = "random choice" if band is None else f"curiosity, band {band:g} x margin"
            ax.plot(rows["used"], rows["mean"], "o-", ms=3, color=colour, label=label)
            ax.fill_between(
                rows["used"],
                rows["mean"] - rows["std"].fillna(0),
                rows["mean"] + rows["std"].fillna(0),
                color=colour,
                alpha=0.15,
                lw=0,
            )
        target = full[size]
        ax.axhline(target, color="0.3", ls="--", lw=1, label="all training episodes")
        ax.axhspan(target - 0.01, target, color="0.5", alpha=0.12, lw=0, label="within one point")
        ax.set_xscale("log")
        ax.set_xlabel("interactions executed per action")
        ax.set_title(f"bootstrap of {size} random interactions")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("test accuracy, mean over actions")
    axes[0][-1].legend(loc="lower right")
    fig.tight_layout()
    return fig


def curves_view(lines: pd.DataFrame) -> pd.DataFrame:
    """``curiosity.curves`` as a table to read: per budget (rows) and bootstrap size and
    learner (columns), the accuracy in percent as "mean ± std" over the seeds."""
    view = lines.assign(
        learner=np.where(
            lines["learner"] == "random", "random", "band " + lines["band"].astype(str)
        ),
        acc=(100 * lines["mean"]).round(1).astype(str)
        + " ± "
        + (100 * lines["std"]).round(1).astype(str),
    )
    return view.pivot_table(
        index="budget", columns=["bootstrap", "learner"], values="acc", aggfunc="first"
    )


def budgets_table(metrics: dict) -> pd.DataFrame:
    """Per configuration of ``curiosity.json``: the full-data accuracy, the budgets within
    one point of it for curiosity and random choice, and the accuracy reached (%)."""
    return pd.DataFrame(
        [
            {
                "bootstrap": c["bootstrap"],
                "band": c["band"],
                "full data %": round(100 * c["full_data_accuracy"], 1),
                "curiosity budget": c["budget_within_1pt"]["curiosity"],
                "random budget": c["budget_within_1pt"]["random"],
                "interactions (mean)": c["interactions"]["mean"],
                "final %": round(100 * c["final_accuracy"]["mean"], 1),
                "random at as many %": round(100 * c["random_at_same_interactions"], 1),
            }
            for c in metrics["configs"]
        ]
    )


def headline_budgets_by_action(metrics: dict) -> pd.DataFrame:
    """The headline configuration's budgets per action (rows)."""
    want = (metrics["headline"]["bootstrap"], metrics["headline"]["band"])
    headline = next(c for c in metrics["configs"] if (c["bootstrap"], c["band"]) == want)
    return pd.DataFrame(
        {
            action: {
                "full data %": round(100 * a["full_data_accuracy"], 1),
                "curiosity budget": a["budget_within_1pt"]["curiosity"],
                "random budget": a["budget_within_1pt"]["random"],
                "interactions": a["interactions"],
            }
            for action, a in headline["per_action"].items()
        }
    ).T
