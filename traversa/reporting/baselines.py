"""The baseline beside every accuracy of notebook 06: the majority answer, the best a
constant answer per action could score."""

from __future__ import annotations

import numpy as np


def majority_accuracy(table, world: str, group: str) -> float:
    """Accuracy of answering, for each action, the class the physics gave most often (mean
    over the actions) in notebook 06's accuracy table."""
    t = table[
        (table["world"] == world)
        & (table["group"] == group)
        & (table["kind"] == "all")
        & (table["action"] != "all")
    ]
    return float(np.maximum(t["afforded_share"], 1 - t["afforded_share"]).mean())
