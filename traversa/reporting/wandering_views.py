"""Notebook 04's small tables and sentences (Sec. V-B, wandering): its parameters, the
threshold search's plateau in words, and the decisions by how many actions they asked."""

from __future__ import annotations

import pandas as pd

from traversa.config import Params


def parameters_table(params: Params) -> pd.DataFrame:
    """The room, wandering and experience parameters the notebook runs with."""
    rows = [
        ("room", "side (m)", params.room.size_m),
        ("room", "objects", params.room.n_objects),
        ("wandering", "rooms", params.wandering.n_rooms),
        ("wandering", "actions per run", params.wandering.n_actions),
        ("wandering", "economy repeats", params.wandering.economy_repeats),
        ("experience", "training rooms (walks)", params.experience.n_rooms),
        ("experience", "states per walk", params.experience.steps_per_room),
        ("experience", "walk policy", params.experience.policy),
        ("experience", "features kept at most", params.experience.max_features),
    ]
    return pd.DataFrame(rows, columns=["section", "parameter", "value"])


def plateau_sentence(plateau: pd.DataFrame) -> str:
    """Whether the threshold search flattens before the cap (``experience.search_plateau``),
    in one sentence written from the table, so the claim follows the numbers."""
    flat = int(plateau["flat_before_half_the_cap"].sum())
    ending = (
        "; the others still gain towards the cap."
        if flat < len(plateau)
        else ": the search flattens well before the cap."
    )
    return (
        f"{flat} of {len(plateau)} actions come within half a point of their best selection"
        " accuracy at half the cap or fewer features" + ending
    )


def decisions_by_requests(decisions: pd.DataFrame) -> pd.DataFrame:
    """Per number of actions a decision asked for: how many decisions, their median rays,
    grids and full-scan costs, and the median and slowest decision time (ms)."""
    by_requests = decisions.groupby("requests")
    return pd.concat(
        [
            by_requests.size().rename("decisions"),
            by_requests[["rays", "grids", "full_scan_ms", "full_features_ms"]].median(),
            by_requests["decision_ms"].agg(["median", "max"]).add_prefix("decision_ms_"),
        ],
        axis=1,
    ).round(2)
