"""The learning stage's files beside the models: ReliefF's weights, the protocol's summary
and its threshold search curves, written and read back; and learning.json's metrics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from traversa.learning.models import STORED_DIGITS
from traversa.learning.training import (
    ProtocolResult,
)

PROTOCOL_FILES = ("relieff_weights.npy", "protocol_summary.csv", "search_curves.csv")


def save_protocol(result: ProtocolResult, folder) -> None:
    """Write what the notebooks show of a protocol run beside the models: the ReliefF
    weights (float32), the per-action summary and the threshold search curves.

    No times among them (``ProtocolResult.timings`` has those): the same data give the
    same bytes, so DVC sees a re-run learning stage unchanged and keeps what follows it."""

    from traversa.storage.atomic import atomic_write

    folder = Path(folder)

    def save_weights(tmp):
        with open(tmp, "wb") as f:
            np.save(f, result.weights.astype(np.float32))

    atomic_write(folder / "relieff_weights.npy", save_weights)
    digits = f"%.{STORED_DIGITS}g"  # thresholds the same bytes whatever the CPU (models.py)
    summary = result.summary(times=False)
    atomic_write(
        folder / "protocol_summary.csv",
        lambda t: summary.to_csv(t, index=False, float_format=digits),
    )
    curves = result.search_curves()
    atomic_write(
        folder / "search_curves.csv", lambda t: curves.to_csv(t, index=False, float_format=digits)
    )


def load_protocol(folder) -> tuple[np.ndarray, pd.DataFrame, pd.DataFrame]:
    """(weights, summary, search curves) as ``save_protocol`` wrote them."""

    folder = Path(folder)
    missing = [f for f in PROTOCOL_FILES if not (folder / f).exists()]
    if missing:
        raise FileNotFoundError(f"{folder / missing[0]}: missing; run `traversa learn`")
    weights = np.load(folder / "relieff_weights.npy", allow_pickle=False)
    return (
        weights,
        pd.read_csv(folder / "protocol_summary.csv"),
        pd.read_csv(folder / "search_curves.csv"),
    )


def learning_metrics(
    summary: pd.DataFrame,
    headings,
    hardness: pd.DataFrame,
    spread: pd.DataFrame,
    sweep_table: pd.DataFrame,
    seeds,
    paper: dict,
) -> dict:
    """The content of ``reports/metrics/learning.json`` (notebook 02): per action the test
    accuracy, the features kept, the confusion counts, the spread over the other splits
    (``spread``: ``split_spread(...).summary``), the label flip rate and the scene
    classifier's accuracy (``hardness``), and the scene sweep; ``paper`` holds the paper's
    ranges."""
    hard = hardness.set_index("action")
    by_action = spread.set_index("action")

    def r(x, n=4):
        return round(float(x), n)

    return {
        "scene_sweep": [
            {k: r(v) for k, v in row.items()} for row in sweep_table.to_dict("records")
        ],
        "paper": paper,
        "actions": [
            {
                "action": row.action,
                "heading_deg": float(h),
                "test_accuracy": r(row.test_accuracy),
                "balanced_accuracy": r(row.balanced_accuracy),
                "label_flip_rate": r(hard.loc[row.action, "flip_rate"]),
                "scene_classifier_accuracy": r(hard.loc[row.action, "scene_accuracy"]),
                "n_selected": int(row.n_selected),
                "share_selected": r(row.share_selected, 5),
                "confusion": {k: int(getattr(row, k)) for k in ("tn", "fp", "fn", "tp")},
                "spread": {
                    "seeds": list(seeds),
                    "test_accuracy": {
                        "mean": r(by_action.loc[row.action, "accuracy_mean"]),
                        "std": r(by_action.loc[row.action, "accuracy_std"]),
                    },
                    "n_selected": {
                        "mean": r(by_action.loc[row.action, "n_selected_mean"], 1),
                        "std": r(by_action.loc[row.action, "n_selected_std"], 1),
                    },
                },
            }
            for row, h in zip(summary.itertuples(), headings, strict=True)
        ],
    }
