"""Notebook 04 (Sec. V-B, Fig. 5): the wandering robot's paths in the room, and the
controllers compared."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib import patches

from traversa.config import RobotParams
from traversa.palette import OKABE_ITO
from traversa.reporting.drawing import draw_object, draw_robot
from traversa.reporting.style import (
    STOPPED_COLOUR,
    outside_legend,
    shape_handles,
)

CONTROLLER_COLOURS = {
    "affordance": OKABE_ITO["blue"],
    "affordance_sign": OKABE_ITO["vermillion"],
    "affordance_memoryless": OKABE_ITO["sky"],
    "affordance_scenes_only": OKABE_ITO["purple"],
    "affordance_action_turns": "#882255",  # wine (Tol): not black, the error bars' colour
    "affordance_as_paper": OKABE_ITO["yellow"],
    "oracle": OKABE_ITO["green"],
    "obstacle_avoidance": OKABE_ITO["orange"],
    "random": OKABE_ITO["grey"],
}


def draw_walls(ax, walls) -> None:
    for w in walls:
        ax.add_patch(
            patches.Rectangle(
                (w.x - w.half_x_m, w.y - w.half_y_m), 2 * w.half_x_m, 2 * w.half_y_m, color="0.35"
            )
        )


def plot_wander(room, log, final_objects, robot: RobotParams, ax=None, title=None, legend=True):
    """Top-down course of one wander (Fig. 5): walls, the objects where they started
    (faint) and where they ended, the robot's path, pushes (objects set in motion: an
    arrow from start to end), stops (crosses where an object stopped the robot) and random
    turns (circles). The legend (outside the room) lists only what is drawn."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 6))
    draw_walls(ax, room.walls)
    for o in room.objects:
        draw_object(ax, o, alpha=0.18)
    for o in final_objects:
        draw_object(ax, o, alpha=0.85)
    pushed = sorted({i for p in log.steps["pushed"] for i in p})
    for i in pushed:
        a, b = room.objects[i], final_objects[i]
        ax.annotate(
            "", (b.x, b.y), (a.x, a.y), arrowprops={"arrowstyle": "->", "color": "k", "lw": 0.8}
        )
    ax.plot(
        log.trajectory[:, 1], log.trajectory[:, 2], color=OKABE_ITO["blue"], lw=1.2, label="path"
    )
    steps = log.steps
    stops = steps[steps["stopped"]]
    if len(stops):
        ax.scatter(
            stops["x1"],
            stops["y1"],
            marker="x",
            color=STOPPED_COLOUR,
            s=40,
            zorder=5,
            label="stop at an object",
        )
    turns = steps[steps["random_turn"]]
    if len(turns):
        ax.scatter(
            turns["x0"],
            turns["y0"],
            marker="o",
            facecolor="none",
            edgecolor="k",
            s=30,
            zorder=5,
            label="random turn",
        )
    if pushed:
        ax.plot([], [], color="k", lw=0.8, marker=">", ms=4, label="push (start to end)")
    draw_robot(ax, robot, tuple(log.trajectory[0, 1:]), colour="0.6")
    draw_robot(ax, robot, tuple(log.trajectory[-1, 1:]))
    half = room.size_m / 2 + 0.2
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if legend:
        handles, _ = ax.get_legend_handles_labels()
        outside_legend(ax, handles + shape_handles(o.shape for o in room.objects))
    s = log.summary
    ax.set_title(
        title
        or f"{s['distance_m']:.1f} m, {s['stops']} stops, {s['pushes']} pushes, "
        f"{s['random_turns']} random turns"
    )
    return ax


def plot_wander_grid(panels, robot: RobotParams, ncols: int = 3):
    """Fig. 5 for several controllers: ``panels`` is a list of (name, room, log, final
    objects); one legend for all, below the panels, with only what some panel draws."""
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(3.6 * ncols, 4.0 * nrows), layout="constrained", squeeze=False
    )
    labelled = {}
    shapes = set()
    for ax, (name, room, log, final) in zip(axes.flat, panels, strict=False):
        plot_wander(room, log, final, robot, ax=ax, legend=False)
        ax.set_title(f"{name.replace('_', ' ')}\n" + ax.get_title())
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            labelled.setdefault(label, h)
        shapes |= {o.shape for o in room.objects}
    for ax in axes.flat[len(panels) :]:
        ax.set_axis_off()
    handles = list(labelled.values()) + shape_handles(shapes)
    fig.legend(
        handles=handles, loc="outside lower center", ncol=min(len(handles), 4), frameon=False
    )
    return fig


#: Axis labels (with units) of the quantities the controller comparison plots.
QUANTITY_LABELS = {
    "distance_m": "distance driven\n(m per run)",
    "stops": "stops at objects\n(per run)",
    "pushes": "pushes (objects set\nmoving, per run)",
    "confirmed": "confirmed (share of\nafforded decisions)",
    "random_turns": "random turns (per run)",
    "failures": "failures (stopped actions, per run)",
    "wall_stops": "wall stops (per run)",
    "repeat_stops": "repeat stops (per run)",
}


def clipped_errors(means, stds) -> np.ndarray:
    """(2, n) asymmetric error bars: ``std`` either side of the mean, the lower one cut at 0,
    since no count, distance or share is below 0."""
    means, stds = np.asarray(means, float), np.asarray(stds, float)
    return np.vstack([np.minimum(stds, np.maximum(means, 0.0)), stds])


def plot_controller_comparison(
    metrics: dict, quantities=("distance_m", "stops", "pushes", "confirmed")
):
    """Mean +- std over rooms of each quantity, one horizontal bar per controller (the
    names once, on the left); an error bar stops at 0 (``clipped_errors``)."""
    names = list(metrics)
    fig, axes = plt.subplots(
        1,
        len(quantities),
        figsize=(2.2 * len(quantities) + 1.9, 0.42 * len(names) + 1.6),
        sharey=True,
        layout="constrained",
    )
    y = np.arange(len(names))
    for ax, q in zip(np.atleast_1d(axes), quantities, strict=True):
        means = [metrics[n][q]["mean"] or 0.0 for n in names]
        stds = [metrics[n][q]["std"] or 0.0 for n in names]
        ax.barh(
            y,
            means,
            xerr=clipped_errors(means, stds),
            capsize=3,
            color=[CONTROLLER_COLOURS.get(n, "0.5") for n in names],
        )
        ax.set_xlim(left=0)
        ax.set_xlabel(QUANTITY_LABELS.get(q, q.replace("_", " ")))
        ax.grid(axis="x", alpha=0.3)
    first = np.atleast_1d(axes)[0]
    first.set_yticks(y, [n.replace("_", " ") for n in names])
    first.invert_yaxis()
    first.set_ylabel("controller")
    fig.suptitle("controllers compared: mean ± std over rooms")
    return fig
