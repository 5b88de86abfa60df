"""Notebook 08 (beyond the paper: the robot learning while it wanders): its curves and
tables, written from ``learning_while_wandering.json``; its verdicts are the claims
ledger's (C29, C30)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd

from traversa.palette import OKABE_ITO

#: Each learner's label and colour; the oracle and today's robot are lines across.
LEARNERS = {
    "privileged": ("every action tried from each state (privileged)", OKABE_ITO["blue"]),
    "one_outcome": ("one outcome per state, the robot's own wandering", OKABE_ITO["green"]),
    "random_walks": ("one outcome per state, random walks", OKABE_ITO["vermillion"]),
    "random_walks_privileged": ("every action tried, today's random walks", OKABE_ITO["sky"]),
}
LINES = {
    "oracle": ("oracle", OKABE_ITO["black"], ":"),
    "deployed": ("today's robot (random walks, every action tried)", OKABE_ITO["purple"], "--"),
}


def curves(metrics: dict) -> pd.DataFrame:
    """One row per learner and point: the states met while learning (a privileged round's
    labelled states, or the one-outcome learners' steps), the outcomes labelled, and the
    mean stops, distance and confirmed share over the evaluation rooms."""
    rows = []
    for learner in LEARNERS:
        entry = metrics.get(learner)
        if entry is None:
            continue
        every = "rounds" in entry  # every action tried from each state met
        for p in entry["rounds"] if every else entry["checkpoints"]:
            rows.append(
                {
                    "learner": learner,
                    "states_met": p["labelled_states"] if every else p["steps"],
                    "outcomes_labelled": p["labelled_states"] * (7 if every else 1),
                    "margin": p.get("margin"),
                    **{
                        k: p[k]
                        for k in ("stops", "stops_std", "distance_m", "distance_m_std", "confirmed")
                    },
                }
            )
    return pd.DataFrame(rows)


def final_table(metrics: dict) -> pd.DataFrame:
    """The last point of each learner, the oracle and today's robot: mean stops and
    distance over 04's rooms (the curves' last point) and over the final rooms, where the
    targets are judged, with the standard deviation over those rooms."""
    final, n = metrics["final"], metrics["evaluation"]["n_rooms"]
    rows = []
    for name in (*LEARNERS, *LINES):
        entry = final.get(name)
        if entry is None:
            continue
        curve = metrics[name]
        point = (
            curve["rounds" if "rounds" in curve else "checkpoints"][-1]
            if name in LEARNERS
            else curve
        )
        rows.append(
            {
                "learner": name,
                "margin": entry.get("margin"),
                f"stops, {n} rooms": point["stops"],
                f"stops, {final['rooms']} rooms": entry["stops"],
                "stops_std": entry["stops_std"],
                f"distance_m, {n} rooms": point["distance_m"],
                f"distance_m, {final['rooms']} rooms": entry["distance_m"],
                "distance_m_std": entry["distance_m_std"],
            }
        )
    return pd.DataFrame(rows)


def tuning_table(metrics: dict) -> pd.DataFrame:
    """Per relearned model set and margin tried: the tuning runs' total stops and
    distance in the round's training rooms, and whether it was the margin chosen."""
    rows = []
    for entry in metrics.get("margin_tuning", []):
        margins = metrics["params"]["margins"]
        for m, stops, distance in zip(margins, entry["stops"], entry["distance_m"], strict=True):
            rows.append(
                {
                    "learner": entry["curve"],
                    "round": entry["step"],
                    "margin": m,
                    "stops": stops,
                    "distance_m": distance,
                    "chosen": m == entry["margin"],
                }
            )
    return pd.DataFrame(rows)


def plot_curves(metrics: dict, n_rooms: int):
    """Stops and distance (mean over the ``n_rooms`` evaluation rooms, a band of one
    standard error) against the states met while learning, per learner; the oracle and
    today's robot as horizontal lines."""
    table = curves(metrics)
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 4.8), layout="constrained")
    for ax, (key, title) in zip(
        axes,
        (
            ("stops", "stops at an object per run (band: one standard error)"),
            ("distance_m", "distance per run (m)"),
        ),
        strict=True,
    ):
        for learner, (label, colour) in LEARNERS.items():
            rows = table[table["learner"] == learner]
            ax.plot(rows["states_met"], rows[key], "o-", color=colour, label=label)
            error = rows[f"{key}_std"] / n_rooms**0.5
            low, high = rows[key] - error, rows[key] + error
            ax.fill_between(rows["states_met"], low, high, color=colour, alpha=0.12, lw=0)
        for name, (label, colour, style) in LINES.items():
            ax.axhline(metrics[name][key], color=colour, linestyle=style, label=label)
        ax.set_xlabel("states met while learning (steps of wandering)")
        ax.set_title(title)
        ax.grid(True)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=2, frameon=False)
    return fig
