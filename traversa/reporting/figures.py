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
from traversa.perception.features import phi_bin_centres_deg, theta_bin_centres_deg
from traversa.storage.atomic import atomic_write
from traversa.world.scene import ObjectSpec

#: Okabe-Ito: the colour-blind-safe palette every figure draws its colours from.
OKABE_ITO = {
    "orange": "#E69F00",
    "sky": "#56B4E9",
    "green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "purple": "#CC79A7",
    "grey": "#7f7f7f",
    "black": "#000000",
}
#: The one figure style of the project, applied when this module is imported: fonts of
#: at least 9 pt at the saved size, a colour-blind-safe cycle and maps, light grids.
STYLE = {
    "font.size": 10,
    "axes.titlesize": 10,
    "axes.labelsize": 10,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "legend.fontsize": 9,
    "legend.title_fontsize": 9,
    "figure.titlesize": 11,
    "axes.prop_cycle": plt.cycler(
        color=[OKABE_ITO[k] for k in ("blue", "orange", "green", "vermillion", "purple", "sky")]
        + ["#882255"]  # wine (Tol): a seventh colour, apart from the black of a mean
    ),
    "image.cmap": "viridis",
    "axes.grid": False,
    "grid.alpha": 0.3,
    "savefig.dpi": 110,
    "figure.dpi": 100,
}
plt.rcParams.update(STYLE)
#: Tables as the notebooks print them: wide enough that a table of the actions is one block.
TABLE_STYLE = {"display.width": 160, "display.max_columns": 30, "display.precision": 4}
for _option, _value in TABLE_STYLE.items():
    pd.set_option(_option, _value)
#: The smallest font any figure uses (pt at the saved size) and the widest saved figure.
MIN_FONT_PT = 9
MAX_WIDTH_PX = 2000
#: The pixels per inch at which a saved PNG is read: one image pixel per screen pixel, as
#: JupyterLab and GitHub show a PNG at 100%, on a screen of matplotlib's 100 px per inch.
#: A font of ``s`` pt saved at ``dpi`` reads as ``s * dpi / READ_DPI`` pt: 9 pt text saved
#: at 110 dpi reads as 9.9 pt; saved at 80 dpi (or squeezed there by the width cap), 7.2 pt.
READ_DPI = 100
#: Afforded and not afforded, everywhere (blue and vermillion: safe for colour blindness).
AFFORDED_COLOUR, STOPPED_COLOUR = OKABE_ITO["blue"], OKABE_ITO["vermillion"]

SHAPE_COLOURS = {
    "box": "#999933",  # olive (Tol): apart from the vermillion of "stopped"
    "sphere": OKABE_ITO["sky"],
    "cylinder_upright": OKABE_ITO["purple"],
    "cylinder_lying": OKABE_ITO["green"],
    "bin_upright": "#6b6b6b",
    "bin_lying": "#9a9a9a",
}


def outside_legend(ax, handles=None, **kwargs):
    """A legend to the right of ``ax``, outside the data; only the entries given (or
    drawn)."""
    if handles is None:
        handles, _ = ax.get_legend_handles_labels()
    if not handles:
        return None
    kwargs = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "frameon": False, **kwargs}
    return ax.legend(handles=handles, **kwargs)


def shape_handles(shapes):
    """Legend patches for the shapes present, in the palette's order."""
    present = set(shapes)
    return [
        patches.Patch(color=c, label=k.replace("_", " "))
        for k, c in SHAPE_COLOURS.items()
        if k in present
    ]


def project_root(start: str | Path | None = None) -> Path:
    """The folder holding ``dvc.yaml``, searched upward from ``start`` (default: cwd), so
    a notebook runs the same from JupyterLab (in notebooks/) and from papermill (at root)."""
    here = Path(start or Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / "dvc.yaml").exists():
            return folder
    return here


def save_dpi(fig, dpi: int = 110) -> float:
    """``dpi``, lowered so that the saved figure (its tight box) stays within
    ``MAX_WIDTH_PX``."""
    fig.canvas.draw()
    width_in = fig.get_tightbbox(fig.canvas.get_renderer()).width + 0.2  # tight box + pad
    return min(float(dpi), (MAX_WIDTH_PX - 10) / width_in)


def read_font_pt(fig, dpi: float) -> float:
    """The smallest font of ``fig`` as it reads when saved at ``dpi`` (see ``READ_DPI``)."""
    return smallest_font_pt(fig) * dpi / READ_DPI


def save_figure(fig, path: str | Path, dpi: int = 110) -> None:
    """Write ``fig`` as PNG, at most ``MAX_WIDTH_PX`` wide, refusing (``ValueError``) text
    that would read under ``MIN_FONT_PT`` at the saved size, so that every figure the
    notebooks write is checked. Returns nothing, so a notebook cell ending with it shows the
    figure inline rather than the path (matplotlib picks the notebook's backend itself: the
    module sets none, which would hide figures from the executed notebooks)."""
    path = Path(path)
    dpi = save_dpi(fig, dpi)
    read_pt = read_font_pt(fig, dpi)
    if read_pt < MIN_FONT_PT - 1e-9:
        raise ValueError(
            f"{path.name}: its smallest text would read as {read_pt:.1f} pt at {dpi:.0f} dpi "
            f"(at least {MIN_FONT_PT} pt): larger fonts, or fewer or smaller panels"
        )
    atomic_write(
        path, lambda tmp: fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=path.suffix[1:])
    )


def smallest_font_pt(fig) -> float:
    """The smallest font size (pt, as set) of any visible, non-empty text of ``fig``: titles,
    labels, tick labels, legends, annotations (tick labels exist once the figure is drawn)."""
    sizes = [
        t.get_fontsize()
        for t in fig.findobj(lambda a: hasattr(a, "get_fontsize") and hasattr(a, "get_text"))
        if t.get_visible() and t.get_text()
    ]
    return float(min(sizes, default=MIN_FONT_PT))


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
    fig, axes = plt.subplots(2, 3, figsize=(13, 8.4), layout="constrained")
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


# -- learning (notebooks 02 and 03) --------------------------------------------------------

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
    """Mean test accuracy per (features, classifier), from 0, with the paper's range and
    the majority answer's accuracy."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.5))
    labels = [ablation_label(f, c) for f, c in ablation_pct.index]
    y = np.arange(len(labels))
    ax.barh(y, ablation_pct["mean"], color=OKABE_ITO["blue"])
    ax.set_yticks(y, labels)
    ax.invert_yaxis()
    lo, hi = PAPER_ACCURACY_RANGE
    ax.axvspan(100 * lo, 100 * hi, color=OKABE_ITO["green"], alpha=0.3, label="paper")
    ax.axvline(100 * majority, color="k", ls="--", lw=1, label="majority answer")
    ax.set_xlabel("mean test accuracy over the actions (%)")
    ax.set_xlim(0, 100)
    outside_legend(ax)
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
    fig, axes = plt.subplots(1, len(order), figsize=(2.3 * len(order), 3.2), layout="constrained")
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
        ax.set_title(f"{names[i]} ({headings[i]:+.0f}°)\n{masks[i].sum()} grids")
        ax.set_xticks([])
        ax.set_yticks([])
    np.atleast_1d(axes)[0].set_ylabel("grid rows (top: sky)")
    fig.suptitle(title or "relevant grids (dark) per action, leftmost heading first")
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
    fig, axes = plt.subplots(1, len(order), figsize=(2.3 * len(order), 3.0))
    top = max(float(maps.max()), 1e-12)
    for ax, i in zip(np.atleast_1d(axes), order, strict=True):
        im = ax.imshow(np.clip(maps[i], 0, None), cmap="viridis", vmin=0, vmax=top)
        ax.set_title(f"{names[i]} ({headings[i]:+.0f}°)")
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
    ax.axhspan(100 * lo, 100 * hi, color=OKABE_ITO["green"], alpha=0.2, label="paper's accuracy")
    ax.axvline(chosen_m, color="0.5", lw=0.8, ls=":", label="main dataset")
    ax.set_xlabel("objects scattered out to (m): scenes.distance_max_m")
    ax.set_ylabel("test accuracy (%, mean over actions and splits)")
    outside_legend(ax)
    return ax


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
    fig, axes = plt.subplots(1, 2, figsize=(13, 9), sharey=True, layout="constrained")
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
    fig, axes = plt.subplots(1, len(shapes), figsize=(3.2 * len(shapes), 3.4), sharey=True)
    labels = np.asarray(labels, dtype=bool)
    for ax, shape in zip(axes, shapes, strict=True):
        rows = np.flatnonzero(episodes["shape"].to_numpy() == shape)[:per_shape]
        for i in rows:
            (o,) = scene_from_dict(json.loads(episodes["scene"].iloc[i]))
            draw_object(ax, o, alpha=0.15)
            ax.plot(o.x, o.y, "o", ms=3, color=AFFORDED_COLOUR if labels[i] else STOPPED_COLOUR)
        draw_robot(ax, robot)
        ax.set_title(f"{SHAPE_SHORT[shape]}: {labels[rows].mean():.0%} of {rows.size} afforded")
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


# -- Sec. V-D / Fig. 6: afforded and eliminated actions per placement -------------------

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
    fig = plt.figure(
        figsize=(panel_in * n_c * block_cols + 0.8, (panel_h * n_r + 0.6) * block_rows + 0.6)
    )
    outer = fig.add_gridspec(block_rows, block_cols, wspace=0.12, hspace=0.35)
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
                f"{kind.replace('_', ' ')}, {world} world\n"
                f"{right:.0%} of actions right over its {n_placements} placements",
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


def plot_accuracy_by_action(table: pd.DataFrame, ax=None):
    """Per action, accuracy in each world (bars), over every placement of a group."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.2))
    mine = table[(table["kind"] == "all")]
    wide = mine.pivot_table(index="action", columns="world", values="accuracy", sort=False)
    wide.plot.bar(ax=ax, rot=30)
    outside_legend(ax, title="world")
    ax.set_ylim(0, 1)
    ax.set_xlabel("action")
    ax.set_ylabel("accuracy (share of placements)")
    ax.grid(axis="y", alpha=0.3)
    return ax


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
    """The office objects (``sim_to_real.OFFICE_OBJECTS``): name, shape and description."""
    return pd.DataFrame(
        [
            {"object": name, "shape": spec.shape, "description": text}
            for name, (text, spec) in office_objects.items()
        ]
    )


def plot_accuracy_by_group(table: pd.DataFrame, groups=("fig6", "office")):
    """``plot_accuracy_by_action`` side by side, one panel per placement group."""
    fig, axes = plt.subplots(1, len(groups), figsize=(5.5 * len(groups), 3.4), sharey=True)
    for ax, group in zip(np.atleast_1d(axes), groups, strict=True):
        plot_accuracy_by_action(table[table["group"] == group], ax=ax)
        ax.set_title(f"{group}: accuracy per action")
    return fig


# -- wandering (Sec. V-B, Fig. 5) ---------------------------------------------------------

CONTROLLER_COLOURS = {
    "affordance": OKABE_ITO["blue"],
    "affordance_sign": OKABE_ITO["vermillion"],
    "affordance_memoryless": OKABE_ITO["sky"],
    "affordance_scenes_only": OKABE_ITO["purple"],
    "affordance_action_turns": OKABE_ITO["black"],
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


def plot_wander_grid(panels, robot: RobotParams, ncols: int = 4):
    """Fig. 5 for several controllers: ``panels`` is a list of (name, room, log, final
    objects); one legend for all, below the panels, with only what some panel draws."""
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(4.2 * ncols, 4.6 * nrows), layout="constrained", squeeze=False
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
    "distance_m": "distance driven (m per run)",
    "stops": "stops at objects (per run)",
    "pushes": "pushes (objects set moving, per run)",
    "confirmed": "confirmed (share of afforded decisions)",
    "random_turns": "random turns (per run)",
    "failures": "failures (stopped actions, per run)",
    "wall_stops": "wall stops (per run)",
    "repeat_stops": "repeat stops (per run)",
}


def plot_controller_comparison(
    metrics: dict, quantities=("distance_m", "stops", "pushes", "confirmed")
):
    """Mean +- std over rooms of each quantity, one horizontal bar per controller (the
    names once, on the left)."""
    names = list(metrics)
    fig, axes = plt.subplots(
        1,
        len(quantities),
        figsize=(3.2 * len(quantities) + 1.5, 0.42 * len(names) + 1.4),
        sharey=True,
        layout="constrained",
    )
    y = np.arange(len(names))
    for ax, q in zip(np.atleast_1d(axes), quantities, strict=True):
        means = [metrics[n][q]["mean"] or 0.0 for n in names]
        stds = [metrics[n][q]["std"] or 0.0 for n in names]
        ax.barh(
            y, means, xerr=stds, capsize=3, color=[CONTROLLER_COLOURS.get(n, "0.5") for n in names]
        )
        ax.set_xlabel(QUANTITY_LABELS.get(q, q.replace("_", " ")))
        ax.grid(axis="x", alpha=0.3)
    first = np.atleast_1d(axes)[0]
    first.set_yticks(y, [n.replace("_", " ") for n in names])
    first.invert_yaxis()
    first.set_ylabel("controller")
    fig.suptitle("controllers compared: mean ± std over rooms")
    return fig


def channel_share_table(shares: pd.DataFrame) -> pd.DataFrame:
    """Per channel, over all actions: the selected features, their share of the selected
    and the channel's share of all features (from ``channel_shares``), in percent; the two
    shares side by side show which channels ReliefF favours."""
    counts = pd.Series(channel_counts(shares))
    return pd.DataFrame(
        {
            "selected_features": counts,
            "share_of_selected_%": (100 * counts / max(counts.sum(), 1)).round(1),
            "share_of_all_features_%": (
                100 * pd.Series(shares.attrs["share_of_all_features"])
            ).round(1),
        }
    ).rename_axis("channel (all actions)")


def channel_counts(shares: pd.DataFrame) -> dict:
    """Selected features over all actions, by channel (from ``channel_shares``)."""
    return {
        channel: int(round(float((shares[channel] * shares["n_selected"]).sum())))
        for channel in ("distance", "phi", "theta")
    }


def heading_rank_correlation(centroids: pd.DataFrame) -> float:
    """Spearman rank correlation of the actions' headings and their relevant grids' mean
    fan angle (``relevant_grid_centroids``)."""
    ordered = centroids.sort_values("heading_deg")
    return float(
        np.corrcoef(ordered["heading_deg"].rank(), ordered["mean_fan_angle_deg"].rank())[0, 1]
    )


def relevant_grids_metrics(centroids: pd.DataFrame, shares: pd.DataFrame) -> dict:
    """The content of ``reports/metrics/relevant_grids.json`` (notebook 03)."""
    by_action = shares.set_index("action")
    return {
        "heading_vs_grid_angle_rank_correlation": round(heading_rank_correlation(centroids), 3),
        "selected_by_channel": channel_counts(shares),
        "share_of_all_features": {
            k: round(v, 4) for k, v in shares.attrs["share_of_all_features"].items()
        },
        "actions": [
            {
                "action": row.action,
                "heading_deg": float(row.heading_deg),
                "relevant_grids": int(row.relevant_grids),
                "mean_fan_angle_deg": round(float(row.mean_fan_angle_deg), 2),
                "channel_shares": {
                    k: round(float(by_action.loc[row.action, k]), 4)
                    for k in ("distance", "phi", "theta")
                },
            }
            for row in centroids.itertuples()
        ],
    }


def plot_channel_shares(shares: pd.DataFrame, ax=None):
    """Per action, the share of its selected features in each channel (stacked), beside
    each channel's share of all features (the title)."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 3.5))
    baseline = shares.attrs["share_of_all_features"]
    shares.set_index("action")[["distance", "phi", "theta"]].plot.bar(ax=ax, stacked=True)
    ax.set_ylabel("share of selected features")
    ax.set_xlabel("action")
    ax.set_title(
        f"of all features: distance {baseline['distance']:.0%}, phi {baseline['phi']:.0%},"
        f" theta {baseline['theta']:.0%}"
    )
    ax.tick_params(axis="x", rotation=30)
    outside_legend(ax, title="channel")
    return ax
