"""Notebook 08 (beyond the paper: the robot learning while it wanders): its curves, its
tables and its "Result beside the paper" table, written from
``learning_while_wandering.json`` in the style of ``traversa.reporting.verdicts``."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd

from traversa.palette import OKABE_ITO
from traversa.reporting.verdicts import _rows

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
                    **{k: p[k] for k in ("stops", "stops_std", "distance_m", "confirmed")},
                }
            )
    return pd.DataFrame(rows)


def plot_curves(metrics: dict):
    """Stops and distance (mean over the evaluation rooms) against the states met while
    learning, per learner; the oracle and today's robot as horizontal lines."""
    table = curves(metrics)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, (key, title) in zip(
        axes,
        (("stops", "stops at an object per run"), ("distance_m", "distance per run (m)")),
        strict=True,
    ):
        for learner, (label, colour) in LEARNERS.items():
            rows = table[table["learner"] == learner]
            ax.plot(rows["states_met"], rows[key], "o-", color=colour, label=label)
        for name, (label, colour, style) in LINES.items():
            ax.axhline(metrics[name][key], color=colour, linestyle=style, label=label)
        ax.set_xlabel("states met while learning (steps of wandering)")
        ax.set_title(title)
        ax.grid(True)
    axes[0].legend(loc="upper center", bbox_to_anchor=(1.1, -0.18), ncol=2, frameon=False)
    fig.tight_layout()
    return fig


def _n(x: float | None) -> str:
    return "-" if x is None else f"{x:.1f}"


def verdict(metrics: dict) -> str:
    """The issue's targets, each judged on the last point of its curve."""
    last = {
        k: metrics[k]["rounds" if k == "privileged" else "checkpoints"][-1]
        for k in ("privileged", "one_outcome", "random_walks")
    }
    oracle, deployed, t = metrics["oracle"], metrics["deployed"], metrics["targets"]

    def said(ok: bool) -> str:
        return "holds" if ok else "fails"

    p, o, r = last["privileged"], last["one_outcome"], last["random_walks"]
    beside = []
    if "privileged_fewer_stops_than_random_walks_privileged" in t:
        walks = metrics["random_walks_privileged"]["rounds"][-1]
        beside.append(
            (
                "privileged: fewer stops than today's random walks, as many states",
                f"< {_n(walks['stops'])}",
                _n(p["stops"]),
                said(t["privileged_fewer_stops_than_random_walks_privileged"]),
            )
        )
    return _rows(
        [
            *beside,
            (
                "privileged: stops <= 2x the oracle's",
                f"<= {_n(2 * oracle['stops'])}",
                f"{_n(p['stops'])} after {p['labelled_states']} states",
                said(t["privileged_stops_within_2x_oracle"]),
            ),
            (
                "privileged: distance >= today's robot",
                f">= {_n(deployed['distance_m'])} m",
                f"{_n(p['distance_m'])} m",
                said(t["privileged_distance_at_least_deployed"]),
            ),
            (
                "one outcome: stops <= today's robot",
                f"<= {_n(deployed['stops'])}",
                f"{_n(o['stops'])} after {o['steps']} steps",
                said(t["one_outcome_stops_at_most_deployed"]),
            ),
            (
                "one outcome: fewer stops than random walks",
                f"< {_n(r['stops'])}",
                _n(o["stops"]),
                said(t["one_outcome_fewer_stops_than_random_walks"]),
            ),
        ]
    )
