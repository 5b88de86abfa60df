"""Notebook 03 (Sec. V-A, Fig. 4): the relevant grids per action, ReliefF's weight maps,
the channels (distance, normals) the selected features come from."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from traversa.reporting.learning_figures import by_heading
from traversa.reporting.style import (
    outside_legend,
)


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
    fig, axes = plt.subplots(1, len(order), figsize=(1.5 * len(order), 2.5), layout="constrained")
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
        ax.set_title(f"{names[i]}\n({headings[i]:+.0f}°)\n{masks[i].sum()} grids")
        ax.set_xticks([])
        ax.set_yticks([])
    np.atleast_1d(axes)[0].set_ylabel("grid rows (top: sky)")
    fig.supxlabel("grid columns (the scan's fan, left to right)", fontsize=10)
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
    fig, axes = plt.subplots(1, len(order), figsize=(1.45 * len(order), 2.6))
    top = max(float(maps.max()), 1e-12)
    for ax, i in zip(np.atleast_1d(axes), order, strict=True):
        im = ax.imshow(np.clip(maps[i], 0, None), cmap="viridis", vmin=0, vmax=top)
        ax.set_title(f"{names[i]}\n({headings[i]:+.0f}°)")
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


def relevant_grids_metrics(centroids: pd.DataFrame, shares: pd.DataFrame, **claims: dict) -> dict:
    """The content of ``reports/metrics/relevant_grids.json`` (notebook 03); ``claims``
    (``compactness``, ``phi_theta``: ``grid_claims``) are added under their names."""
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
        **claims,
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
