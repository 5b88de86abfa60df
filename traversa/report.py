"""Figures and tables for the notebooks, so the notebooks hold no logic of their own.

Every function returns a matplotlib figure or a pandas table; saving is the caller's.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib import patches, transforms  # noqa: E402

from traversa.config import RobotParams  # noqa: E402
from traversa.scene import ObjectSpec  # noqa: E402

SHAPE_COLOURS = {
    "box": "#b5523b",
    "sphere": "#3b7bb5",
    "cylinder_upright": "#8a5ab5",
    "cylinder_lying": "#3ba37a",
}


def project_root(start: str | Path | None = None) -> Path:
    """The folder holding ``dvc.yaml``, searched upward from ``start`` (default: cwd), so
    a notebook runs the same from JupyterLab (in notebooks/) and from papermill (at root)."""
    here = Path(start or Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / "dvc.yaml").exists():
            return folder
    return here


def save_figure(fig, path: str | Path, dpi: int = 110) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return path


def write_json(data, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")
    return path


def draw_object(ax, o: ObjectSpec, alpha: float = 0.85) -> None:
    """The object's footprint on the floor, top-down."""
    colour = SHAPE_COLOURS[o.shape]
    if o.shape in ("sphere", "cylinder_upright"):
        ax.add_patch(patches.Circle((o.x, o.y), o.size / 2, color=colour, alpha=alpha))
        return
    if o.shape == "box":
        w, h = o.size, o.size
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
    rect.set_transform(
        transforms.Affine2D().rotate(yaw).translate(x, y) + ax.transData
    )
    ax.add_patch(rect)
    ax.arrow(x, y, 0.2 * math.cos(yaw), 0.2 * math.sin(yaw), width=0.015, color="white")


def plot_scene(objects, robot: RobotParams, actions=None, outcomes=None, ax=None):
    """Top-down view of a scene; with outcomes, each action's path, green if afforded."""
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    for o in objects:
        draw_object(ax, o)
    draw_robot(ax, robot)
    if actions is not None and outcomes is not None:
        for a, out in zip(actions, outcomes, strict=True):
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
