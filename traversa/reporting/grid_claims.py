"""Two claims of Sec. V-A measured (notebook 03): the relevant grids "are not compact"
(connected components and spread of each action's relevant grids on the grid layout),
and phi matters more than theta, with the bias the features build in taken out.

The bias: a floor pixel's normal is vertical, so it has no longitude and is counted in no
theta bin (``traversa.perception.features``). A grid that only ever sees floor (or
nothing) has theta features that are zero in every episode, while its phi features are
not: such grids can only ever give ReliefF phi. ``phi_theta`` counts the selected phi and
theta features only in grids where theta exists, i.e. some theta feature is non-zero in
some episode, beside the raw count.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import ndimage

#: scipy's structuring elements: edge neighbours, then edge and corner neighbours.
CONNECTIVITY = {
    "four_connected": ndimage.generate_binary_structure(2, 1),
    "eight_connected": ndimage.generate_binary_structure(2, 2),
}


def mask_compactness(mask: np.ndarray) -> dict:
    """One action's relevant grids (a (grid rows, grid cols) bool mask): its connected
    components, 4- and 8-connected; the share of its grids in its largest 8-connected
    component; ``spread_grids``, the RMS distance of its grids from their centroid (in
    grids); ``spread_vs_disc``, that over a disc's of as many grids (1: a round blob,
    larger: spread out); ``bbox_fill``, its grids' share of their bounding box."""
    mask = np.asarray(mask, dtype=bool)
    n = int(mask.sum())
    components = {k: int(ndimage.label(mask, s)[1]) for k, s in CONNECTIVITY.items()}
    if not n:
        return {"grids": 0, "components": components, "largest_component_share": None,
                "spread_grids": None, "spread_vs_disc": None, "bbox_fill": None}  # fmt: skip
    labels, _ = ndimage.label(mask, CONNECTIVITY["eight_connected"])
    largest = int(np.bincount(labels.ravel())[1:].max())
    rows, cols = np.nonzero(mask)
    spread = math.sqrt(float(((rows - rows.mean()) ** 2 + (cols - cols.mean()) ** 2).mean()))
    # A disc of n unit cells: area n, RMS radius sqrt(n / (2 pi)).
    disc = math.sqrt(n / (2 * math.pi))
    box = (rows.max() - rows.min() + 1) * (cols.max() - cols.min() + 1)
    return {
        "grids": n,
        "components": components,
        "largest_component_share": round(largest / n, 4),
        "spread_grids": round(spread, 3),
        "spread_vs_disc": round(spread / disc, 3),
        "bbox_fill": round(n / float(box), 4),
    }


def compactness(masks, names) -> dict:
    """``mask_compactness`` per action, and the mean number of components over actions
    (``mean_components``, 4- and 8-connected)."""
    per_action = {name: mask_compactness(m) for name, m in zip(names, masks, strict=True)}
    return {
        "per_action": per_action,
        "mean_components": {
            k: round(float(np.mean([a["components"][k] for a in per_action.values()])), 3)
            for k in CONNECTIVITY
        },
        "definition": "connected components of each action's relevant grids on the grid "
        "layout; spread_grids: RMS distance of its grids from their centroid, in grids; "
        "spread_vs_disc: that over a disc's of as many grids; bbox_fill: grids over their "
        "bounding box",
    }


def ever_non_zero(features: np.ndarray, chunk: int = 256) -> np.ndarray:
    """(features,) True where a feature is non-zero in some row of ``features`` (episodes
    x features, NaN for unknown grids)."""
    seen = np.zeros(features.shape[1], dtype=bool)
    for start in range(0, len(features), chunk):
        seen |= (np.nan_to_num(np.asarray(features[start : start + chunk])) > 0).any(axis=0)
    return seen


def theta_grids(non_zero: np.ndarray, table: pd.DataFrame) -> np.ndarray:
    """(grids,) True where some theta feature is ever non-zero (``ever_non_zero``): the
    grids where theta exists."""
    theta = (table["kind"] == "theta").to_numpy() & non_zero
    exists = np.zeros(int(table["grid"].max()) + 1, dtype=bool)
    exists[table["grid"].to_numpy()[theta]] = True
    return exists


def _share(phi: int, theta: int) -> float | None:
    return round(phi / (phi + theta), 4) if phi + theta else None


def phi_theta(selected_by_action, names, table: pd.DataFrame, non_zero: np.ndarray) -> dict:
    """Selected phi and theta features, over all actions and per action: raw, and only in
    the grids where theta exists (``theta_grids`` of ``non_zero``, ``ever_non_zero``), with
    phi's share of the two. Within one grid phi and theta have as many bins, so a
    selection blind to them gives 0.5; blind to them but picking only features that are
    ever non-zero, ``blind_phi_share_where_theta_exists``."""
    kinds = table["kind"].to_numpy()
    grid = table["grid"].to_numpy()
    theta_exists = theta_grids(non_zero, table)
    live = non_zero & theta_exists[grid]
    blind = _share(int((live & (kinds == "phi")).sum()), int((live & (kinds == "theta")).sum()))

    def counts(selected, where=None):
        s = np.asarray(selected, dtype=int)
        if where is not None:
            s = s[where[grid[s]]]
        return int((kinds[s] == "phi").sum()), int((kinds[s] == "theta").sum())

    per_action = {}
    for name, selected in zip(names, selected_by_action, strict=True):
        raw, there = counts(selected), counts(selected, theta_exists)
        per_action[name] = {
            "phi_share_raw": _share(*raw),
            "phi_share_where_theta_exists": _share(*there),
            "where_theta_exists": {"phi": there[0], "theta": there[1]},
        }
    everything = np.concatenate([np.asarray(s, dtype=int) for s in selected_by_action])
    raw, there = counts(everything), counts(everything, theta_exists)
    return {
        "grids": int(len(theta_exists)),
        "grids_with_theta": int(theta_exists.sum()),
        "phi_share_raw": _share(*raw),
        "phi_share_where_theta_exists": _share(*there),
        "blind_phi_share": 0.5,
        "blind_phi_share_where_theta_exists": blind,
        "selected": {
            "raw": {"phi": raw[0], "theta": raw[1]},
            "where_theta_exists": {"phi": there[0], "theta": there[1]},
        },
        "per_action": per_action,
        "definition": "phi's share of the selected phi and theta features, over the 7 actions; "
        "where_theta_exists: only in grids where some theta feature is non-zero in some "
        "episode (floor pixels have no theta bin, so a floor-only grid's theta is always 0); "
        "blind_phi_share_where_theta_exists: phi's share of the phi and theta features there "
        "that are non-zero in some episode",
    }


def compactness_view(c: dict) -> pd.DataFrame:
    """Per action, its relevant grids' components and spread (``compactness``)."""
    rows = [
        {
            "action": name,
            "grids": a["grids"],
            "components (4-conn.)": a["components"]["four_connected"],
            "components (8-conn.)": a["components"]["eight_connected"],
            "largest component %": None
            if a["largest_component_share"] is None
            else round(100 * a["largest_component_share"], 1),
            "spread (grids)": a["spread_grids"],
            "spread / disc's": a["spread_vs_disc"],
            "bounding box filled %": None
            if a["bbox_fill"] is None
            else round(100 * a["bbox_fill"], 1),
        }
        for name, a in c["per_action"].items()
    ]
    return pd.DataFrame(rows).set_index("action")


def phi_theta_view(p: dict) -> pd.DataFrame:
    """Phi's share of the selected phi and theta features, raw and where theta exists,
    per action and over all (%)."""

    def pct(x):
        return None if x is None else round(100 * x, 1)

    rows = [
        {
            "action": name,
            "phi share raw %": pct(a["phi_share_raw"]),
            "phi share where theta exists %": pct(a["phi_share_where_theta_exists"]),
            "phi there": a["where_theta_exists"]["phi"],
            "theta there": a["where_theta_exists"]["theta"],
        }
        for name, a in p["per_action"].items()
    ]
    rows.append(
        {
            "action": "all actions",
            "phi share raw %": pct(p["phi_share_raw"]),
            "phi share where theta exists %": pct(p["phi_share_where_theta_exists"]),
            "phi there": p["selected"]["where_theta_exists"]["phi"],
            "theta there": p["selected"]["where_theta_exists"]["theta"],
        }
    )
    return pd.DataFrame(rows).set_index("action")


def grid_claims_sentence(c: dict, p: dict) -> str:
    """Both claims in words, written from ``compactness`` and ``phi_theta``."""
    m = c["mean_components"]
    single = sum(a["components"]["eight_connected"] <= 1 for a in c["per_action"].values())
    there, raw = p["phi_share_where_theta_exists"], p["phi_share_raw"]
    shown = "none selected" if there is None else f"{100 * there:.1f}%"
    return (
        f"The relevant grids form {m['four_connected']:.1f} 4-connected and"
        f" {m['eight_connected']:.1f} 8-connected components per action on average;"
        f" {single} of {len(c['per_action'])} actions' grids are one 8-connected blob."
        f" Theta exists in {p['grids_with_theta']} of {p['grids']} grids; there, phi is"
        f" {shown} of the selected phi and theta features"
        f" (raw, over all grids: {100 * raw:.1f}%); a selection blind to the two gives"
        f" 50%, or {100 * (p['blind_phi_share_where_theta_exists'] or 0):.1f}% if it picks"
        " only features that are ever non-zero there."
        if raw is not None
        else "No phi or theta feature was selected."
    )
