"""Figures and tables for the notebooks, so the notebooks hold no logic of their own.

Every function returns a matplotlib figure or a pandas table; saving is the caller's.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib import patches, transforms

from traversa.config import RobotParams
from traversa.storage.atomic import atomic_write
from traversa.world.scene import ObjectSpec

SHAPE_COLOURS = {
    "box": "#b5523b",
    "sphere": "#3b7bb5",
    "cylinder_upright": "#8a5ab5",
    "cylinder_lying": "#3ba37a",
    "bin_upright": "#6b6b6b",
    "bin_lying": "#9a9a9a",
}


def project_root(start: str | Path | None = None) -> Path:
    """The folder holding ``dvc.yaml``, searched upward from ``start`` (default: cwd), so
    a notebook runs the same from JupyterLab (in notebooks/) and from papermill (at root)."""
    here = Path(start or Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / "dvc.yaml").exists():
            return folder
    return here


def save_figure(fig, path: str | Path, dpi: int = 110) -> None:
    """Write ``fig`` as PNG; returns nothing, so a notebook cell ending with it shows the
    figure inline rather than the path (matplotlib picks the notebook's backend itself:
    the module sets none, which would hide figures from the executed notebooks)."""
    path = Path(path)
    atomic_write(
        path, lambda tmp: fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=path.suffix[1:])
    )


def write_json(data, path: str | Path) -> None:
    """Write ``data`` as indented JSON, atomically (a temp file, then a rename)."""
    atomic_write(path, lambda tmp: tmp.write_text(json.dumps(data, indent=2) + "\n"))


def draw_object(ax, o: ObjectSpec, alpha: float = 0.85) -> None:
    """The object's footprint on the floor, top-down."""
    colour = SHAPE_COLOURS[o.shape]
    if o.shape in ("sphere", "cylinder_upright"):
        ax.add_patch(patches.Circle((o.x, o.y), o.size / 2, color=colour, alpha=alpha))
        return
    if o.shape == "bin_upright":  # an open top: a ring
        ring = patches.Circle((o.x, o.y), o.size / 2, fill=False, color=colour, lw=1.5)
        ax.add_patch(ring)
        return
    if o.shape == "box":
        w, h = o.box_extents[:2]
    else:
        w, h = o.cylinder_length, o.size
    rect = patches.Rectangle((-w / 2, -h / 2), w, h, color=colour, alpha=alpha)
    rect.set_transform(
        transforms.Affine2D().rotate_deg(o.yaw_deg).translate(o.x, o.y) + ax.transData
    )
    ax.add_patch(rect)


def draw_robot(ax, robot: RobotParams, pose=(0.0, 0.0, 0.0), colour="0.25", alpha=0.9) -> None:
    x, y, yaw = pose
    rect = patches.Rectangle(
        (-robot.length_m / 2, -robot.width_m / 2),
        robot.length_m,
        robot.width_m,
        facecolor=colour,
        alpha=alpha,
    )
    rect.set_transform(transforms.Affine2D().rotate(yaw).translate(x, y) + ax.transData)
    ax.add_patch(rect)
    ax.arrow(x, y, 0.2 * math.cos(yaw), 0.2 * math.sin(yaw), width=0.015, color="white")


def plot_scene(objects, robot: RobotParams, outcomes=None, ax=None):
    """Top-down view of a scene; with outcomes, each action's path, green if afforded."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    for o in objects:
        draw_object(ax, o)
    draw_robot(ax, robot)
    for out in outcomes or []:
        if len(out.trajectory):
            ax.plot(
                out.trajectory[:, 1],
                out.trajectory[:, 2],
                color="tab:green" if out.success else "tab:red",
                lw=1.5,
            )
    handles = [patches.Patch(color=c, label=s.replace("_", " ")) for s, c in SHAPE_COLOURS.items()]
    ax.legend(handles=handles, loc="lower left", fontsize=7)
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
    ax.set_xlabel("column (fan angle, left to right)")
    ax.set_ylabel("row (pitch, up to down)")
    plt.colorbar(im, ax=ax, fraction=0.046, label="range (m)")
    return ax


def class_balance(labels: np.ndarray, action_names, headings) -> pd.DataFrame:
    """Per action, the number and share of traversable outcomes."""
    return pd.DataFrame(
        {
            "action": list(action_names),
            "heading_deg": list(headings),
            "episodes": labels.shape[0],
            "traversable": labels.sum(axis=0),
            "traversable_share": labels.mean(axis=0).round(4),
        }
    )


def plot_class_balance(table: pd.DataFrame, ax=None):
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 3))
    order = table.sort_values("heading_deg")
    ax.bar(order["action"], order["traversable_share"], color="tab:green", label="traversable")
    ax.bar(
        order["action"],
        1 - order["traversable_share"],
        bottom=order["traversable_share"],
        color="tab:red",
        label="not traversable",
    )
    ax.set_ylabel("share of episodes")
    ax.set_ylim(0, 1)
    ax.legend(loc="upper right", fontsize=8)
    ax.tick_params(axis="x", rotation=30)
    return ax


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


def plot_perception_phases(image, vector, table, phi_map, theta_map, scanner, feats, grid=None):
    """The paper's Fig. 2: range image, grids, normals (latitude and longitude bins), and
    one grid's distance features and angle histograms."""
    grid = most_telling_grid(vector, table) if grid is None else grid
    fig, axes = plt.subplots(1, 5, figsize=(20, 4.2))
    plot_range_image(image, scanner.max_range_m, ax=axes[0], title="(a) range image")
    axes[1].imshow(image, cmap="gray", vmin=0, vmax=scanner.max_range_m)
    g = feats.grid_px
    for k in range(0, scanner.rows + 1, g):
        axes[1].axhline(k - 0.5, color="tab:orange", lw=0.3)
    for k in range(0, scanner.cols + 1, g):
        axes[1].axvline(k - 0.5, color="tab:orange", lw=0.3)
    n_cols = scanner.cols // g
    r, c = divmod(grid, n_cols)
    axes[1].add_patch(
        patches.Rectangle((c * g - 0.5, r * g - 0.5), g, g, fill=False, color="red", lw=2)
    )
    axes[1].set_title(f"(b) {scanner.rows // g} x {n_cols} grids of {g} x {g} px")
    bins = feats.bins
    for ax, m, name in (
        (axes[2], phi_map, "latitude phi"),
        (axes[3], theta_map, "longitude theta"),
    ):
        shown = np.ma.masked_equal(m, bins)
        im = ax.imshow(
            shown, cmap="twilight" if "theta" in name else "viridis", vmin=0, vmax=bins - 1
        )
        ax.set_title(f"(c) normals: {name} bin" if "phi" in name else f"(d) normals: {name} bin")
        plt.colorbar(im, ax=ax, fraction=0.046)
    rows = table[table["grid"] == grid]
    values = vector[rows.index]
    ax = axes[4]
    width = 180.0 / bins
    phi = rows["kind"] == "phi"
    theta = rows["kind"] == "theta"
    ax.bar(rows.loc[phi, "bin_centre_deg"], values[phi.to_numpy()], width=width * 0.9, label="phi")
    ax.bar(
        rows.loc[theta, "bin_centre_deg"],
        values[theta.to_numpy()],
        width=2 * width * 0.9,
        alpha=0.6,
        label="theta",
    )
    d = dict(zip(rows["kind"][:3], values[:3], strict=True))
    ax.set_title(
        f"(e) grid r{r} c{c}: min {d['min']:.2f} max {d['max']:.2f} mean {d['mean']:.2f} m"
    )
    ax.set_xlabel("bin centre (deg)")
    ax.set_ylabel("share of the grid's pixels")
    ax.legend(fontsize=8)
    fig.tight_layout()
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


# -- learning (notebooks 02 and 03) --------------------------------------------------------

#: The paper's Sec. V-A: accuracy range over the 7 actions and selected features per action.
PAPER_ACCURACY_RANGE = (0.930, 0.951)
PAPER_SELECTED_RANGE = (100, 400)
PAPER_MAX_SHARE = 0.011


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
        line = ax.plot(rows["m"], rows["selection_accuracy"], marker="o", ms=3, label=name)[0]
        m = int(chosen.loc[chosen["action"] == name, "n_selected"].iloc[0])
        pick = rows[rows["m"] == m]
        ax.plot(pick["m"], pick["selection_accuracy"], "*", ms=12, color=line.get_color())
    ax.set_xscale("log")
    ax.set_xlabel("features kept (top m by ReliefF weight)")
    ax.set_ylabel("accuracy on the selection part")
    ax.set_title("threshold search (stars: chosen)")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    return ax


def plot_learning_curve(curve: pd.DataFrame, ax=None):
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    for name, rows in curve.groupby("action", sort=False):
        ax.plot(rows["size"], rows["test_accuracy"], marker="o", ms=3, label=name)
    mean = curve.groupby("size")["test_accuracy"].mean()
    ax.plot(mean.index, mean.values, "k-", lw=2.5, label="mean")
    ax.axhspan(*PAPER_ACCURACY_RANGE, color="tab:green", alpha=0.15, label="paper")
    ax.set_xscale("log")
    ax.set_xlabel("training episodes (half ReliefF, half threshold)")
    ax.set_ylabel("test accuracy")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    return ax


def ablation_table(ablation: pd.DataFrame) -> pd.DataFrame:
    """Feature set and classifier against action: test accuracy in percent."""
    table = ablation.pivot_table(
        index=["features", "classifier"], columns="action", values="test_accuracy", sort=False
    )
    table["mean"] = table.mean(axis=1)
    return (100 * table).round(1)


def grid_shape(scanner, feats) -> tuple[int, int]:
    return scanner.rows // feats.grid_px, scanner.cols // feats.grid_px


def relevant_grid_mask(feature_indices, table: pd.DataFrame, shape) -> np.ndarray:
    """(grid rows, grid cols) True where a grid holds at least one selected feature."""
    mask = np.zeros(shape[0] * shape[1], dtype=bool)
    mask[table["grid"].to_numpy()[np.asarray(feature_indices, dtype=int)]] = True
    return mask.reshape(shape)


def plot_relevant_grids(masks, names, headings, background=None, title=None):
    """The paper's Fig. 4: each action's relevant grids (dark) over the image, laid out
    from the leftmost heading to the rightmost."""
    order = by_heading(names, headings)
    fig, axes = plt.subplots(1, len(order), figsize=(2.6 * len(order), 3.0))
    for ax, i in zip(np.atleast_1d(axes), order, strict=True):
        shown = np.where(masks[i], 0.0, 0.75)
        if background is not None:
            ax.imshow(
                background,
                cmap="gray",
                alpha=0.35,
                extent=(0, masks[i].shape[1], masks[i].shape[0], 0),
            )
        ax.imshow(
            shown,
            cmap="gray",
            vmin=0,
            vmax=1,
            alpha=0.85 if background is not None else 1.0,
            extent=(0, masks[i].shape[1], masks[i].shape[0], 0),
        )
        ax.set_title(f"{names[i]} ({headings[i]:+.0f}°)\n{masks[i].sum()} grids", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(title or "relevant grids (dark) per action", fontsize=11)
    fig.tight_layout()
    return fig


def weight_maps(weights: np.ndarray, table: pd.DataFrame, shape) -> np.ndarray:
    """(actions, grid rows, grid cols): the largest ReliefF weight of each grid's features."""
    grids = table["grid"].to_numpy()
    out = np.full((weights.shape[0], shape[0] * shape[1]), -np.inf)
    for i in range(weights.shape[0]):
        np.maximum.at(out[i], grids, weights[i])
    return out.reshape(weights.shape[0], *shape)


def plot_weight_maps(maps, names, headings):
    order = by_heading(names, headings)
    fig, axes = plt.subplots(1, len(order), figsize=(2.6 * len(order), 3.0))
    top = max(float(maps.max()), 1e-12)
    for ax, i in zip(np.atleast_1d(axes), order, strict=True):
        im = ax.imshow(np.clip(maps[i], 0, None), cmap="magma", vmin=0, vmax=top)
        ax.set_title(f"{names[i]} ({headings[i]:+.0f}°)", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(im, ax=list(np.atleast_1d(axes)), fraction=0.02, label="largest ReliefF weight")
    return fig


def channel_shares(selected_by_action, names, table: pd.DataFrame) -> pd.DataFrame:
    """Per action the share of its selected features in each channel: distance (min, max,
    mean), latitude phi (shape along the vertical) and longitude theta (horizontal)."""
    kinds = table["kind"].to_numpy()
    channel = np.where(np.isin(kinds, ["min", "max", "mean"]), "distance", kinds)
    rows = []
    for name, selected in zip(names, selected_by_action, strict=True):
        picked = channel[np.asarray(selected, dtype=int)]
        n = max(len(picked), 1)
        rows.append(
            {
                "action": name,
                "n_selected": len(picked),
                "distance": (picked == "distance").sum() / n,
                "phi": (picked == "phi").sum() / n,
                "theta": (picked == "theta").sum() / n,
            }
        )
    out = pd.DataFrame(rows)
    available = pd.Series(channel).value_counts(normalize=True)
    out.attrs["share_of_all_features"] = {
        k: float(available.get(k, 0.0)) for k in ("distance", "phi", "theta")
    }
    return out


def relevant_grid_centroids(masks, names, headings, scanner, feats) -> pd.DataFrame:
    """Where each action's relevant grids lie: the mean fan angle of their columns (+ is
    left), which the paper says shifts from left to right with the direction of motion."""
    n_cols = masks[0].shape[1]
    g = feats.grid_px
    col_centres = (np.arange(n_cols) + 0.5) * g
    fan = scanner.fan_deg / 2 * (1 - 2 * col_centres / scanner.cols)
    rows = []
    for i, name in enumerate(names):
        cols = np.nonzero(masks[i])[1]
        rows.append(
            {
                "action": name,
                "heading_deg": headings[i],
                "relevant_grids": int(masks[i].sum()),
                "mean_fan_angle_deg": float(fan[cols].mean()) if len(cols) else float("nan"),
            }
        )
    return pd.DataFrame(rows)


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
    ax.axhspan(100 * lo, 100 * hi, color="tab:green", alpha=0.2, label="paper's accuracy")
    ax.axvline(chosen_m, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("objects scattered out to (m): scenes.distance_max_m")
    ax.set_ylabel("% (mean over actions and splits)")
    ax.legend(fontsize=8, loc="lower right")
    return ax


SHAPE_SHORT = {
    "box": "box",
    "sphere": "sphere",
    "cylinder_upright": "upright cyl.",
    "cylinder_lying": "lying cyl.",
}


def plot_table1_heatmap(mean: pd.DataFrame, std: pd.DataFrame, paper: pd.DataFrame):
    """Table I as two heat maps, ours (mean +- std over splits) beside the paper's: rows are
    the cases (training types), columns the test type, colour the accuracy (%)."""
    shapes = list(SHAPE_SHORT)
    rows = [
        f"{case}: " + ", ".join(SHAPE_SHORT[s] for s in trained.split("+"))
        for case, trained in zip(mean["case"], mean["trained_on"], strict=True)
    ]
    fig, axes = plt.subplots(1, 2, figsize=(11, 7.5), sharey=True)
    panels = (
        ("ours: mean ± std over splits", mean[shapes].to_numpy(), std[shapes].to_numpy()),
        ("paper (Table I)", paper[shapes].to_numpy(), None),
    )
    for ax, (title, values, spread) in zip(axes, panels, strict=True):
        im = ax.imshow(values, cmap="RdYlGn", vmin=0, vmax=100, aspect="auto")
        for i in range(values.shape[0]):
            for j in range(values.shape[1]):
                text = f"{values[i, j]:.1f}"
                if spread is not None:
                    text += f"\n±{spread[i, j]:.1f}"
                ax.text(j, i, text, ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(shapes)), [SHAPE_SHORT[s] for s in shapes])
        ax.xaxis.tick_top()
        ax.set_title(title, pad=24)
        ax.set_yticks(range(len(rows)), rows, fontsize=8)
    axes[0].set_ylabel("trained on")
    fig.colorbar(im, ax=axes, fraction=0.03, label="accuracy on the test type (%)")
    return fig


def plot_single_object_scenes(episodes: pd.DataFrame, labels, robot: RobotParams, per_shape=40):
    """Table I's scenes, top-down: the first ``per_shape`` objects of each shape over the
    robot at the origin; outlined green where the forward action was afforded, red if not."""
    from traversa.world.scene import scene_from_dict

    shapes = list(SHAPE_SHORT)
    fig, axes = plt.subplots(1, len(shapes), figsize=(3.2 * len(shapes), 3.4), sharey=True)
    labels = np.asarray(labels, dtype=bool)
    for ax, shape in zip(axes, shapes, strict=True):
        rows = np.flatnonzero(episodes["shape"].to_numpy() == shape)[:per_shape]
        for i in rows:
            (o,) = scene_from_dict(json.loads(episodes["scene"].iloc[i]))
            draw_object(ax, o, alpha=0.15)
            ax.plot(o.x, o.y, "o", ms=3, color="tab:green" if labels[i] else "tab:red")
        draw_robot(ax, robot)
        ax.set_title(
            f"{SHAPE_SHORT[shape]}: {labels[rows].mean():.0%} of {rows.size} afforded", fontsize=9
        )
        ax.set_xlim(-0.3, 1.2)
        ax.set_ylim(-0.55, 0.55)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m), forward")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("y (m), left")
    return fig


# -- Sec. V-D / Fig. 6: afforded and eliminated actions per placement -------------------

AGREE_COLOUR, DISAGREE_COLOUR = "tab:green", "tab:red"


def _fig6_panel(ax, placement, rows, robot: RobotParams, ray_m: float, limits) -> None:
    """One placement, the robot facing up (plot x = -y, plot y = x): robot, object, and a
    ray per action the models afford (solid) or eliminate (dotted, from the front); green
    where the physics agrees, red where not."""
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
            lw=1.4,
        )
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def plot_fig6(rows: pd.DataFrame, placements, robot: RobotParams, worlds, kinds, ray_m=0.6):
    """A block of panels per (kind, world): rows are distances (far at the top), columns
    bearings (left, +, on the left), the robot facing up in each panel. Rows of ``rows``
    for one repeat only (the first draw of a reality placement); ``placements`` is the
    list the rows' ``placement`` indices point into."""
    rows = rows[rows["repeat"] == 0]
    grid = {}
    for i, p in enumerate(placements):
        if p.kind in kinds:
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
    panel_w = 0.95
    panel_h = panel_w * (reach + 0.35) / (2 * side)
    fig = plt.figure(
        figsize=(panel_w * n_c * block_cols + 0.8, (panel_h * n_r + 0.6) * block_rows + 0.6)
    )
    outer = fig.add_gridspec(block_rows, block_cols, wspace=0.12, hspace=0.35)
    for bi, kind in enumerate(kinds):
        for bj, world in enumerate(worlds):
            inner = outer[bi, bj].subgridspec(n_r, n_c, wspace=0.04, hspace=0.04)
            here = rows[(rows["world"] == world) & (rows["kind"] == kind)]
            right = float((here["predicted"] == here["truth"]).mean()) if len(here) else math.nan
            for i, p in grid.get(kind, []):
                r, c = distances.index(p.distance_m), bearings.index(p.bearing_deg)
                ax = fig.add_subplot(inner[r, c])
                _fig6_panel(ax, p, here[here["placement"] == i], robot, ray_m, limits)
                if c == 0:
                    ax.set_ylabel(f"{p.distance_m:.2f} m", fontsize=7)
                if r == n_r - 1:
                    ax.set_xlabel(f"{p.bearing_deg:+.0f}°", fontsize=7)
            top = fig.add_subplot(outer[bi, bj], frameon=False)
            top.set_xticks([])
            top.set_yticks([])
            top.set_title(
                f"{kind.replace('_', ' ')}\n{world} world: {right:.0%} of actions right",
                fontsize=8,
            )
    handles = [
        plt.Line2D([], [], color=AGREE_COLOUR, label="afforded, physics agrees"),
        plt.Line2D([], [], color=DISAGREE_COLOUR, label="afforded, physics: not"),
        plt.Line2D([], [], color=AGREE_COLOUR, ls=":", label="eliminated, physics agrees"),
        plt.Line2D([], [], color=DISAGREE_COLOUR, ls=":", label="eliminated, physics: afforded"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
    return fig


def plot_accuracy_by_action(table: pd.DataFrame, ax=None):
    """Per action, accuracy in each world (bars), over every placement of a group."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.2))
    mine = table[(table["kind"] == "all")]
    wide = mine.pivot_table(index="action", columns="world", values="accuracy", sort=False)
    wide.plot.bar(ax=ax, rot=30)
    ax.legend(title="world", loc="lower left", fontsize=8)
    ax.set_ylim(0, 1)
    ax.set_ylabel("accuracy")
    ax.grid(axis="y", alpha=0.3)
    return ax


# -- wandering (Sec. V-B, Fig. 5) ---------------------------------------------------------

CONTROLLER_COLOURS = {
    "affordance": "tab:blue",
    "affordance_memoryless": "tab:cyan",
    "affordance_scenes_only": "tab:purple",
    "affordance_as_paper": "tab:pink",
    "oracle": "tab:green",
    "obstacle_avoidance": "tab:orange",
    "random": "tab:gray",
}


def draw_walls(ax, walls) -> None:
    for w in walls:
        ax.add_patch(
            patches.Rectangle(
                (w.x - w.half_x_m, w.y - w.half_y_m), 2 * w.half_x_m, 2 * w.half_y_m, color="0.35"
            )
        )


def plot_wander(room, log, final_objects, robot: RobotParams, ax=None, title=None):
    """Top-down course of one wander (Fig. 5): walls, the objects where they started
    (faint, dashed) and where they ended, the robot's path, pushes (objects set in motion:
    an arrow from start to end) and stops (red crosses where an object stopped the robot)."""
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
    ax.plot(log.trajectory[:, 1], log.trajectory[:, 2], color="tab:blue", lw=1.2, label="path")
    steps = log.steps
    stops = steps[steps["stopped"]]
    ax.scatter(stops["x1"], stops["y1"], marker="x", color="red", s=40, zorder=5, label="stop")
    turns = steps[steps["random_turn"]]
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
    draw_robot(ax, robot, tuple(log.trajectory[0, 1:]), colour="0.6")
    draw_robot(ax, robot, tuple(log.trajectory[-1, 1:]))
    half = room.size_m / 2 + 0.2
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal")
    shapes = [patches.Patch(color=c, label=k.replace("_", " ")) for k, c in SHAPE_COLOURS.items()]
    handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + shapes, loc="lower left", fontsize=6, framealpha=0.7, ncol=2)
    s = log.summary
    ax.set_title(
        title
        or f"{s['distance_m']:.1f} m, {s['stops']} stops, {s['pushes']} pushes, "
        f"{s['random_turns']} random turns",
        fontsize=9,
    )
    return ax


def plot_controller_comparison(
    metrics: dict, quantities=("distance_m", "stops", "pushes", "confirmed")
):
    """Mean +- std over rooms of each quantity, one bar per controller."""
    fig, axes = plt.subplots(1, len(quantities), figsize=(3.6 * len(quantities), 3.6))
    names = list(metrics)
    for ax, q in zip(np.atleast_1d(axes), quantities, strict=True):
        means = [metrics[n][q]["mean"] or 0.0 for n in names]
        stds = [metrics[n][q]["std"] or 0.0 for n in names]
        ax.bar(
            range(len(names)),
            means,
            yerr=stds,
            capsize=3,
            color=[CONTROLLER_COLOURS.get(n, "0.5") for n in names],
        )
        labels = [n.replace("affordance_", "aff. ").replace("_", "\n") for n in names]
        ax.set_xticks(range(len(names)), labels, fontsize=7)
        ax.set_title(q.replace("_", " "), fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return fig
