"""Notebook 06 (Sec. V-D, Fig. 6): afforded and eliminated actions per placement, the
accuracy per action and group, the real scans read back."""

from __future__ import annotations

import dataclasses
import math

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from traversa.config import RobotParams
from traversa.palette import OKABE_ITO
from traversa.reporting.drawing import draw_object, draw_robot
from traversa.reporting.style import (
    outside_legend,
    zoomed_limits,
)

AGREE_COLOUR, DISAGREE_COLOUR = OKABE_ITO["blue"], OKABE_ITO["vermillion"]


def _fig6_panel(ax, placement, rows, robot: RobotParams, ray_m: float, limits) -> None:
    """One placement, the robot facing up (plot x = -y, plot y = x): robot, object, and a
    ray per action the models afford (solid) or eliminate (dotted, from the front); blue
    where the physics agrees, vermillion where not."""
    for o in placement.objects:
        draw_object(ax, dataclasses.replace(o, x=-o.y, y=o.x, yaw_deg=o.yaw_deg + 90.0))
    draw_robot(ax, robot, pose=(0.0, 0.0, math.pi / 2))
    for r in rows.itertuples():
        h = math.radians(r.heading_deg + 90.0)
        colour = AGREE_COLOUR if r.predicted == r.truth else DISAGREE_COLOUR
        # Eliminated: a dotted stub beyond the robot's front, where the body does not hide it.
        start, end, style = (0.0, ray_m, "-") if r.predicted else (robot.length_m / 2, ray_m, ":")
        ax.plot(
            [start * math.cos(h), end * math.cos(h)],
            [start * math.sin(h), end * math.sin(h)],
            style,
            color=colour,
            lw=1.8,
        )
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def fig6_selection(placements, kinds, n_distances: int = 3, n_bearings: int = 3):
    """The distances and bearings Fig. 6 shows: the ``n_distances`` nearest (where the
    models' answers change) and ``n_bearings`` bearings spread over the grid (its ends and
    centre), so that few panels are large enough to read; the full grid is
    ``plot_fig6_table``'s."""
    mine = [p for p in placements if p.kind in kinds]
    distances = sorted({p.distance_m for p in mine})[:n_distances]
    bearings = sorted({p.bearing_deg for p in mine})
    picks = np.unique(np.round(np.linspace(0, len(bearings) - 1, n_bearings)).astype(int))
    return distances, [bearings[i] for i in picks]


def plot_fig6(
    rows: pd.DataFrame,
    placements,
    robot: RobotParams,
    worlds,
    kinds,
    ray_m=0.6,
    distances=None,
    bearings=None,
    panel_in: float = 0.95,
):
    """A block of panels per (kind, world): rows are distances (far at the top), columns
    bearings (left, +, on the left), the robot facing up in each panel. Rows of ``rows``
    for one repeat only (the first draw of a reality placement); ``placements`` is the
    list the rows' ``placement`` indices point into; ``distances`` and ``bearings`` (default:
    all) the placements shown, each panel ``panel_in`` inches wide."""
    rows = rows[rows["repeat"] == 0]
    grid = {}
    for i, p in enumerate(placements):
        if p.kind not in kinds:
            continue
        if distances is not None and p.distance_m not in distances:
            continue
        if bearings is not None and p.bearing_deg not in bearings:
            continue
        grid.setdefault(p.kind, []).append((i, p))
    mine = [p for items in grid.values() for _, p in items]
    distances = sorted({p.distance_m for p in mine}, reverse=True)
    bearings = sorted({p.bearing_deg for p in mine}, reverse=True)
    reach = max(distances) + 0.3
    side = max(abs(d * math.sin(math.radians(b))) for d in distances for b in bearings) + 0.3
    side = max(side, 0.7)
    limits = ((-side, side), (-0.35, reach))
    n_r, n_c = len(distances), len(bearings)
    block_rows, block_cols = len(kinds), len(worlds)
    panel_h = panel_in * (reach + 0.35) / (2 * side)
    height_in = (panel_h * n_r + 0.6) * block_rows + 0.6
    fig = plt.figure(figsize=(panel_in * n_c * block_cols + 0.8, height_in))
    # The legend's two rows below the blocks, the first block's title above them: fixed
    # inches, not shares of the height, so a tall figure keeps no empty band.
    outer = fig.add_gridspec(
        block_rows,
        block_cols,
        wspace=0.12,
        hspace=0.35,
        bottom=0.75 / height_in,
        top=1 - 0.45 / height_in,
    )
    for bi, kind in enumerate(kinds):
        for bj, world in enumerate(worlds):
            inner = outer[bi, bj].subgridspec(n_r, n_c, wspace=0.04, hspace=0.04)
            here = rows[(rows["world"] == world) & (rows["kind"] == kind)]
            right = float((here["predicted"] == here["truth"]).mean()) if len(here) else math.nan
            n_placements = here["placement"].nunique()
            for i, p in grid.get(kind, []):
                r, c = distances.index(p.distance_m), bearings.index(p.bearing_deg)
                ax = fig.add_subplot(inner[r, c])
                _fig6_panel(ax, p, here[here["placement"] == i], robot, ray_m, limits)
                if c == 0:
                    ax.set_ylabel(f"{p.distance_m:.2f} m", fontsize=9)
                if r == n_r - 1:
                    ax.set_xlabel(f"{p.bearing_deg:+.0f}°", fontsize=9)
            top = fig.add_subplot(outer[bi, bj], frameon=False)
            top.set_xticks([])
            top.set_yticks([])
            top.set_title(
                f"{kind.replace('_', ' ')}, {world}\n{right:.0%} right, {n_placements} placements",
                fontsize=9,
            )
    handles = [
        plt.Line2D([], [], color=AGREE_COLOUR, label="afforded, physics agrees"),
        plt.Line2D([], [], color=DISAGREE_COLOUR, label="afforded, physics: not"),
        plt.Line2D([], [], color=AGREE_COLOUR, ls=":", label="eliminated, physics agrees"),
        plt.Line2D([], [], color=DISAGREE_COLOUR, ls=":", label="eliminated, physics: afforded"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=2, frameon=False)
    return fig


def fig6_wrong_counts(rows: pd.DataFrame) -> pd.DataFrame:
    """Per kind, world, distance and bearing: the action runs (actions x draws) and how many
    the models got wrong, over every draw."""
    rows = rows.assign(wrong=rows["predicted"] != rows["truth"])
    keys = ["kind", "world", "distance_m", "bearing_deg"]
    return (
        rows.groupby(keys, sort=False)["wrong"]
        .agg(runs="size", wrong="sum")
        .reset_index()
        .astype({"wrong": int})
    )


def plot_fig6_table(rows: pd.DataFrame, worlds, kinds):
    """Every placement of ``kinds`` at once: a grid of distance (far at the top) x bearing
    (left, +, on the left) per kind and world, each cell the number of wrong action runs,
    shaded by their share."""
    counts = fig6_wrong_counts(rows[rows["kind"].isin(kinds)])
    distances = sorted(counts["distance_m"].unique(), reverse=True)
    bearings = sorted(counts["bearing_deg"].unique(), reverse=True)
    cell_in = 0.5
    fig, axes = plt.subplots(
        len(kinds),
        len(worlds),
        figsize=(
            cell_in * len(bearings) * len(worlds) + 2.4,
            cell_in * len(distances) * len(kinds) + 1.6,
        ),
        squeeze=False,
        layout="constrained",
    )
    cmap = plt.get_cmap("Oranges")
    # One scale for every panel, at least to a half wrong, so that no cell saturates.
    top = max(0.5, float((counts["wrong"] / counts["runs"]).max()) if len(counts) else 0.0)
    for (kind, world), ax in zip(
        [(k, w) for k in kinds for w in worlds], axes.ravel(), strict=True
    ):
        here = counts[(counts["kind"] == kind) & (counts["world"] == world)]
        wrong = here.pivot(index="distance_m", columns="bearing_deg", values="wrong")
        runs = here.pivot(index="distance_m", columns="bearing_deg", values="runs")
        wrong, runs = wrong.reindex(distances)[bearings], runs.reindex(distances)[bearings]
        share = (wrong / runs).to_numpy(dtype=float)
        image = ax.imshow(share, cmap=cmap, vmin=0.0, vmax=top, aspect="auto")
        for (r, c), n in np.ndenumerate(wrong.to_numpy()):
            if not np.isnan(share[r, c]):
                ax.text(
                    c,
                    r,
                    f"{int(n)}",
                    ha="center",
                    va="center",
                    fontsize=9,
                    color="white" if share[r, c] > 0.6 * top else "black",
                )
        ax.set_xticks(range(len(bearings)), [f"{b:+.0f}°" for b in bearings])
        ax.set_yticks(range(len(distances)), [f"{d:.2f}" for d in distances])
        n_runs = int(runs.max().max()) if runs.size else 0
        ax.set_title(
            f"{kind.replace('_', ' ')}, {world} world\nwrong runs of {n_runs} per placement"
        )
        ax.set_xlabel("bearing")
        ax.set_ylabel("distance (m)")
    fig.colorbar(image, ax=axes, label="share of runs wrong", shrink=0.8)
    return fig


def plot_accuracy_by_action(table: pd.DataFrame, ax=None, legend: bool = True):
    """Per action, accuracy in each world (bars), over every placement of a group, and the
    majority answer's accuracy (a black tick over each bar: the share of the class more
    often true there); the axis spans the data (``zoomed_limits``)."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.2))
    mine = table[(table["kind"] == "all")]
    wide = mine.pivot_table(index="action", columns="world", values="accuracy", sort=False)
    wide.plot.bar(ax=ax, rot=30, legend=False)
    values = list(wide.to_numpy().ravel())
    if "afforded_share" in mine:
        share = mine.pivot_table(
            index="action", columns="world", values="afforded_share", sort=False
        )
        majority = np.maximum(share, 1 - share).reindex(index=wide.index, columns=wide.columns)
        width = 0.5 / len(wide.columns)  # pandas' bars: 0.5 wide per action, split by world
        for j, world in enumerate(wide.columns):
            x = np.arange(len(wide)) + (j - (len(wide.columns) - 1) / 2) * width
            ax.hlines(majority[world], x - width / 2, x + width / 2, color="k", lw=2)
        ax.plot([], [], "k-", lw=2, label="majority answer")
        values += list(majority.to_numpy().ravel())
    ax.set_ylim(*zoomed_limits(values, pad=0.05, top=1.0))
    ax.set_xlabel("action")
    ax.set_ylabel("accuracy (share of runs)")
    ax.grid(axis="y", alpha=0.3)
    if legend:
        outside_legend(ax, title="world")
    return ax


def noise_cost_sentence(ablation: pd.DataFrame) -> str:
    """What the range noise alone costs in the profile ablation (``run_ablation``'s table):
    its accuracy against the downscaling it is added to, and the whole profile's."""
    acc = ablation.set_index("profile")["accuracy"]
    noise, base, whole = (float(acc[k]) for k in ("range noise only", "downscale only", "all"))
    cost = 100 * (base - noise)
    verdict = "costs nothing" if cost <= 0 else f"costs {cost:.1f} points"
    return (
        f"On these placements the range noise alone scores {noise:.1%}, the downscaling it "
        f"is added to {base:.1%}, the whole profile {whole:.1%}: the noise alone {verdict}."
    )


def real_scan_view(table: pd.DataFrame, decimals: int = 4) -> pd.DataFrame:
    """The real-scan study's table (``synthetic.real_scan_study``), one row per placement
    when every format read back the same values (at ``decimals``), the formats counted in a
    column rather than repeated as rows; the table by format otherwise."""
    values = [c for c in table.columns if c not in ("placement", "kind", "label", "format")]
    rounded = table.round(decimals)
    grouped = rounded.groupby("label", sort=False)
    if not bool(grouped[values].nunique(dropna=False).le(1).all(axis=None)):
        return rounded.drop(columns=["placement", "kind"]).set_index(["label", "format"])
    view = grouped[values].first()
    view.insert(0, "formats_read_alike", grouped.size())
    return view


def hit_rows(images, max_range_m: float) -> slice:
    """The rows from the first to the last that hold a hit (a finite range short of
    ``max_range_m``) in any of ``images``; all rows if none does. A level scan's upper
    rows look at the sky and hold no hit: cropped, the panels show what the scans saw."""
    images = list(images)
    hits = np.zeros(images[0].shape[0], bool)
    for image in images:
        image = np.asarray(image, float)
        hits |= (np.isfinite(image) & (image < max_range_m * (1.0 - 1e-6))).any(axis=1)
    rows = np.flatnonzero(hits)
    return slice(None) if len(rows) == 0 else slice(int(rows[0]), int(rows[-1]) + 1)


def plot_real_scans(images: dict, labels, max_range_m: float):
    """Per placement (a row), its range images side by side (``images``: placement ->
    name -> image, as ``synthetic.real_scan_study`` keeps them), on one grey scale from 0 to
    ``max_range_m``, every panel cropped to the same rows, those holding hits
    (``hit_rows``); ``labels``: placement -> its name."""
    indices = list(images)
    n_cols = max(len(v) for v in images.values())
    every = [image for i in indices for image in images[i].values()]
    rows = hit_rows(every, max_range_m)
    height_px, width_px = every[0][rows].shape[:2]
    panel_w = 3.6
    fig, axes = plt.subplots(
        len(indices),
        n_cols,
        figsize=(panel_w * n_cols, (panel_w * height_px / width_px + 0.8) * len(indices)),
        squeeze=False,
    )
    for ax in axes.ravel():
        ax.set_axis_off()
    for ax_row, i in zip(axes, indices, strict=True):
        for ax, (name, image) in zip(ax_row, images[i].items(), strict=False):
            shown = ax.imshow(image[rows], cmap="gray", vmin=0, vmax=max_range_m)
            ax.set_title(f"{labels[i]}\n{name}")
    start, stop, _ = rows.indices(len(every[0]))
    fig.suptitle(f"rows {start} to {stop - 1} of {len(every[0])}: those with hits", y=1.0)
    fig.colorbar(shown, ax=axes, fraction=0.02, label="range (m)")
    return fig


def office_objects_table(office_objects: dict) -> pd.DataFrame:
    """The office objects (``office.OFFICE_OBJECTS``): name, shape and description."""
    return pd.DataFrame(
        [
            {"object": name, "shape": spec.shape, "description": text}
            for name, (text, spec) in office_objects.items()
        ]
    )


def in_play_table(in_play: dict) -> pd.DataFrame:
    """``office.in_play_accuracy``'s scores, one row per world and model set."""
    return pd.DataFrame(
        [
            {"world": world, "models": models, "n": entry["n"], **scores}
            for world, entry in in_play.items()
            for models, scores in entry.items()
            if models != "n"
        ]
    )


def plot_accuracy_by_group(table: pd.DataFrame, groups=("fig6", "office")):
    """``plot_accuracy_by_action`` side by side, one panel per placement group, one legend
    for both below them (inside the figure)."""
    fig, axes = plt.subplots(
        1, len(groups), figsize=(4.6 * len(groups), 3.6), sharey=True, layout="constrained"
    )
    for ax, group in zip(np.atleast_1d(axes), groups, strict=True):
        plot_accuracy_by_action(table[table["group"] == group], ax=ax, legend=False)
        ax.set_title(f"{group}: accuracy per action")
    handles, labels = np.atleast_1d(axes)[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(handles), frameon=False)
    return fig
