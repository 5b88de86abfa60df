"""Notebook 05 (Sec. V-C, Table I): Table I as a heat map beside the paper's, and the
single-object scenes."""

from __future__ import annotations

import json

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from traversa.config import RobotParams
from traversa.reporting.drawing import draw_object, draw_robot
from traversa.reporting.style import (
    AFFORDED_COLOUR,
    STOPPED_COLOUR,
    outside_legend,
)

SHAPE_SHORT = {
    "box": "box",
    "sphere": "sphere",
    "cylinder_upright": "upright cyl.",
    "cylinder_lying": "lying cyl.",
}


def plot_table1_heatmap(mean: pd.DataFrame, std: pd.DataFrame, paper: pd.DataFrame):
    """Table I as two heat maps, ours (mean +- std over splits) beside the paper's: rows are
    the cases (training types), columns the test type, colour the accuracy (%), cividis
    (safe for colour blindness), the text black on light cells and white on dark."""
    shapes = list(SHAPE_SHORT)
    rows = [
        f"{case}: " + ", ".join(SHAPE_SHORT[s] for s in trained.split("+"))
        for case, trained in zip(mean["case"], mean["trained_on"], strict=True)
    ]
    fig, axes = plt.subplots(1, 2, figsize=(10.8, 8.4), sharey=True, layout="constrained")
    panels = (
        ("ours: mean ± std over splits", mean[shapes].to_numpy(), std[shapes].to_numpy()),
        ("paper (Table I)", paper[shapes].to_numpy(), None),
    )
    cmap = plt.get_cmap("cividis")
    for ax, (title, values, spread) in zip(axes, panels, strict=True):
        im = ax.imshow(values, cmap=cmap, vmin=0, vmax=100, aspect="auto")
        for i in range(values.shape[0]):
            for j in range(values.shape[1]):
                text = f"{values[i, j]:.1f}"
                if spread is not None:
                    text += f" ±{spread[i, j]:.1f}"
                r, g, b, _ = cmap(values[i, j] / 100)
                dark = 0.299 * r + 0.587 * g + 0.114 * b < 0.5
                ax.text(
                    j,
                    i,
                    text,
                    ha="center",
                    va="center",
                    fontsize=9,
                    color="white" if dark else "black",
                )
        ax.set_xticks(range(len(shapes)), [SHAPE_SHORT[s] for s in shapes])
        ax.xaxis.tick_top()
        ax.set_xlabel("test type")
        ax.xaxis.set_label_position("top")
        ax.set_title(title)
        ax.set_yticks(range(len(rows)), rows)
    axes[0].set_ylabel("case: trained on")
    fig.colorbar(im, ax=axes, fraction=0.03, label="accuracy on the test type (%)")
    return fig


def plot_single_object_scenes(episodes: pd.DataFrame, labels, robot: RobotParams, per_shape=40):
    """Table I's scenes, top-down: the first ``per_shape`` objects of each shape over the
    robot at the origin; its centre a blue dot where the forward action was afforded,
    vermillion if not."""
    from traversa.world.scene import scene_from_dict

    shapes = list(SHAPE_SHORT)
    fig, axes = plt.subplots(1, len(shapes), figsize=(2.0 * len(shapes) + 1.6, 2.8), sharey=True)
    labels = np.asarray(labels, dtype=bool)
    for ax, shape in zip(axes, shapes, strict=True):
        rows = np.flatnonzero(episodes["shape"].to_numpy() == shape)[:per_shape]
        for i in rows:
            (o,) = scene_from_dict(json.loads(episodes["scene"].iloc[i]))
            draw_object(ax, o, alpha=0.15)
            ax.plot(o.x, o.y, "o", ms=3, color=AFFORDED_COLOUR if labels[i] else STOPPED_COLOUR)
        draw_robot(ax, robot)
        ax.set_title(f"{SHAPE_SHORT[shape]}\n{labels[rows].mean():.0%} of {rows.size} afforded")
        ax.set_xlim(-0.3, 1.2)
        ax.set_ylim(-0.55, 0.55)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m), forward")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("y (m), left")
    centres = [
        plt.Line2D([], [], ls="", marker="o", color=c, label=label)
        for c, label in ((AFFORDED_COLOUR, "afforded"), (STOPPED_COLOUR, "stopped"))
    ]
    outside_legend(axes[-1], centres, title="object centre")
    return fig
