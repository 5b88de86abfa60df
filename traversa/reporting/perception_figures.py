"""Notebook 01 (Sec. III, Fig. 1-2): a scene and its outcomes, the range image, the
phases of perception, the class balance of the episodes."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib import patches

from traversa.config import RobotParams
from traversa.palette import OKABE_ITO
from traversa.perception.features import phi_bin_centres_deg, theta_bin_centres_deg
from traversa.reporting.drawing import draw_object, draw_robot
from traversa.reporting.style import (
    AFFORDED_COLOUR,
    STOPPED_COLOUR,
    outside_legend,
    shape_handles,
)


def plot_scene(objects, robot: RobotParams, outcomes=None, ax=None):
    """Top-down view of a scene; with outcomes, each action's path, blue if afforded,
    vermillion if the robot was forced to stop."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    for o in objects:
        draw_object(ax, o)
    draw_robot(ax, robot)
    drawn = set()
    for out in outcomes or []:
        if len(out.trajectory):
            drawn.add(bool(out.success))
            ax.plot(
                out.trajectory[:, 1],
                out.trajectory[:, 2],
                color=AFFORDED_COLOUR if out.success else STOPPED_COLOUR,
                lw=1.8,
            )
    paths = [
        plt.Line2D([], [], color=c, lw=1.8, label=label)
        for ok, c, label in (
            (True, AFFORDED_COLOUR, "afforded"),
            (False, STOPPED_COLOUR, "stopped"),
        )
        if ok in drawn
    ]
    outside_legend(ax, paths + shape_handles(o.shape for o in objects))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m), forward")
    ax.set_ylabel("y (m), left")
    ax.grid(alpha=0.3)
    return ax


def plot_range_image(image: np.ndarray, max_range_m: float, ax=None, title="range image"):
    """The range image as grey levels (near: dark), like the paper's Fig. 1."""
    if ax is None:
        _, ax = plt.subplots(figsize=(4, 4))
    im = ax.imshow(image, cmap="gray", vmin=0, vmax=max_range_m)
    ax.set_title(title)
    ax.set_xlabel("column (px; fan angle, left to right)")
    ax.set_ylabel("row (px; pitch, top to bottom)")
    plt.colorbar(im, ax=ax, fraction=0.046, label="range (m)")
    return ax


def class_balance(labels: np.ndarray, action_names, headings) -> pd.DataFrame:
    """Per action, the number and share of episodes where it was afforded."""
    return pd.DataFrame(
        {
            "action": list(action_names),
            "heading_deg": list(headings),
            "episodes": labels.shape[0],
            "afforded": labels.sum(axis=0),
            "afforded_share": labels.mean(axis=0).round(4),
        }
    )


def plot_class_balance(table: pd.DataFrame, ax=None):
    """Per action (left to right by heading), the share of episodes afforded and not."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3))
    order = table.sort_values("heading_deg", ascending=False)
    ax.bar(order["action"], order["afforded_share"], color=AFFORDED_COLOUR, label="afforded")
    ax.bar(
        order["action"],
        1 - order["afforded_share"],
        bottom=order["afforded_share"],
        color=STOPPED_COLOUR,
        label="not afforded",
    )
    ax.set_ylabel("share of episodes")
    ax.set_xlabel("action (left to right by heading)")
    ax.set_ylim(0, 1)
    outside_legend(ax)
    ax.tick_params(axis="x", rotation=30)
    return ax


def first_mixed_episode(labels: np.ndarray) -> int:
    """The first episode in which some actions were afforded and some not (0 if none)."""
    labels = np.asarray(labels, dtype=bool)
    mixed = np.flatnonzero(labels.any(axis=1) & ~labels.all(axis=1))
    return int(mixed[0]) if mixed.size else 0


def most_telling_grid(feature_vector: np.ndarray, table: pd.DataFrame) -> int:
    """The grid nearest to the scanner among those whose normals face it (theta counted):
    an object's surface, the grid worth showing in Fig. 2's histograms."""
    mins = feature_vector[table.index[table["kind"] == "min"]]
    theta = table[table["kind"] == "theta"]
    seen = np.zeros(len(mins))
    np.add.at(seen, theta["grid"].to_numpy(), feature_vector[theta.index])
    candidates = np.flatnonzero(seen > 0.5)
    if len(candidates) == 0:
        return int(np.argmin(mins))
    return int(candidates[np.argmin(mins[candidates])])


def bin_map_deg(bin_map: np.ndarray, centres_deg: np.ndarray) -> np.ma.MaskedArray:
    """A map of normal-angle bin indices as the bins' centres in degrees; pixels with no
    normal (index = number of bins) masked."""
    bins = len(centres_deg)
    shown = np.ma.masked_greater_equal(bin_map, bins)
    return np.ma.masked_array(centres_deg[np.clip(bin_map, 0, bins - 1)], mask=shown.mask)


def plot_perception_phases(image, vector, table, phi_map, theta_map, scanner, feats, grid=None):
    """The paper's Fig. 2 as a 2 x 3 grid: range image, grids, normals (latitude and
    longitude, in degrees), and one grid's phi and theta histograms."""
    grid = most_telling_grid(vector, table) if grid is None else grid
    fig, axes = plt.subplots(2, 3, figsize=(10.8, 7.4), layout="constrained")
    axes = axes.ravel()
    plot_range_image(image, scanner.max_range_m, ax=axes[0], title="(a) range image")
    axes[1].imshow(image, cmap="gray", vmin=0, vmax=scanner.max_range_m)
    g = feats.grid_px
    for k in range(0, scanner.rows + 1, g):
        axes[1].axhline(k - 0.5, color=OKABE_ITO["orange"], lw=0.3)
    for k in range(0, scanner.cols + 1, g):
        axes[1].axvline(k - 0.5, color=OKABE_ITO["orange"], lw=0.3)
    n_cols = scanner.cols // g
    r, c = divmod(grid, n_cols)
    axes[1].add_patch(
        patches.Rectangle(
            (c * g - 0.5, r * g - 0.5), g, g, fill=False, color=OKABE_ITO["vermillion"], lw=2
        )
    )
    axes[1].set_title(f"(b) {scanner.rows // g} x {n_cols} grids of {g} x {g} px")
    axes[1].set_xlabel("column (px)")
    axes[1].set_ylabel("row (px)")
    bins = feats.bins
    for ax, m, centres, cmap, title, label in (
        (
            axes[2],
            phi_map,
            phi_bin_centres_deg(bins),
            "viridis",
            "(c) normals: latitude phi",
            "phi (deg): 90 floor, 0 wall",
        ),
        (
            axes[3],
            theta_map,
            theta_bin_centres_deg(bins),
            "cividis",
            "(d) normals: longitude theta",
            "theta (deg)",
        ),
    ):
        half = (centres[1] - centres[0]) / 2 if len(centres) > 1 else 0.0
        im = ax.imshow(
            bin_map_deg(m, centres), cmap=cmap, vmin=centres[0] - half, vmax=centres[-1] + half
        )
        ax.set_title(title)
        ax.set_xlabel("column (px)")
        ax.set_ylabel("row (px)")
        plt.colorbar(im, ax=ax, fraction=0.046, label=label)
    rows = table[table["grid"] == grid]
    values = vector[rows.index]
    d = dict(zip(rows["kind"][:3], values[:3], strict=True))
    for ax, kind, width, colour, title in (
        (axes[4], "phi", 180.0 / bins, OKABE_ITO["blue"], "(e) grid's latitude histogram"),
        (axes[5], "theta", 360.0 / bins, OKABE_ITO["orange"], "(f) grid's longitude histogram"),
    ):
        pick = (rows["kind"] == kind).to_numpy()
        ax.bar(rows.loc[pick, "bin_centre_deg"], values[pick], width=0.9 * width, color=colour)
        ax.set_title(title)
        ax.set_xlabel(f"{kind} bin centre (deg)")
        ax.set_ylabel("share of the grid's pixels")
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(
        f"grid r{r} c{c} (framed in (b)): min {d['min']:.2f} m, max {d['max']:.2f} m,"
        f" mean {d['mean']:.2f} m"
    )
    return fig


def outcome_table(actions, outcomes) -> pd.DataFrame:
    """Per action of one episode: heading, afforded or not, progress and contacts."""
    return pd.DataFrame(
        {
            "action": [a.name for a in actions],
            "heading_deg": [a.heading_deg for a in actions],
            "afforded": [o.success for o in outcomes],
            "progress_m": [round(o.progress_m, 3) for o in outcomes],
            "expected_m": [a.expected_m for a in actions],
            "objects_touched": [len(o.touched) for o in outcomes],
            "largest_push_m": [
                round(float(o.object_shift_m.max()), 3) if len(o.object_shift_m) else 0.0
                for o in outcomes
            ],
        }
    )
