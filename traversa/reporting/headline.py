"""``reports/metrics/headline/``: the numbers a reader compares between two runs, one small
file per quantity with the same few keys (``traversa``, ``paper``, and the baseline it must
beat: ``majority``, the majority answer's, or ``random``, random actions'), so that
``dvc metrics show`` and ``dvc metrics diff`` print a table of a row per quantity and four
columns. The values are copied from the metrics files (nothing recomputed but a min, max
or mean over the actions). Every other metrics file stays a plain output, read with
``dvc metrics show reports/metrics/<name>.json``."""

from __future__ import annotations

import json
from pathlib import Path

from traversa.reporting.claims_rules import MAPS
from traversa.storage.atomic import atomic_write

#: The majority answer's accuracy on a test split, from its confusion counts (the ledger's).
_majority = MAPS["majority_of_confusion"]

#: The metrics files the headline copies from (``reports/metrics/<stem>.json``).
SOURCES = ("learning", "wandering", "economy", "sim_to_real")


def load_sources(reports: Path) -> dict:
    """The ``SOURCES`` metrics files of ``reports/metrics`` that exist, by stem."""
    folder = reports / "metrics"
    return {
        s: json.loads((folder / f"{s}.json").read_text())
        for s in SOURCES
        if (folder / f"{s}.json").exists()
    }


def _learning(learning: dict) -> dict[str, dict]:
    actions = learning["actions"]
    accuracy = [a["test_accuracy"] for a in actions]
    majority = round(sum(_majority(a["confusion"]) for a in actions) / len(actions), 4)
    lo, hi = learning["paper"]["accuracy_range"]
    return {
        "learning_accuracy_worst_action": {"traversa": min(accuracy), "paper": lo},
        "learning_accuracy_best_action": {"traversa": max(accuracy), "paper": hi},
        "learning_accuracy_mean_action": {
            "traversa": round(sum(accuracy) / len(accuracy), 4),
            "majority": majority,
        },
        "learning_balanced_accuracy_worst_action": {
            "traversa": min(a["balanced_accuracy"] for a in actions),
            "majority": 0.5,  # answering one class: the mean of a 1 and a 0 recall
        },
    }


def _wandering(w: dict) -> dict[str, dict]:
    random = w["controllers"]["random"]
    rows = {}
    for label, c in (
        ("deployed", w["controllers"]["affordance"]),
        ("as_paper", w["variants"]["affordance_as_paper"]),
    ):
        rows[f"wandering_stops_{label}"] = {
            "traversa": c["stops"]["mean"],
            "random": random["stops"]["mean"],
        }
        rows[f"wandering_distance_m_{label}"] = {
            "traversa": c["distance_m"]["mean"],
            "random": random["distance_m"]["mean"],
        }
    return rows


def headline(m: dict) -> dict[str, dict[str, float]]:
    """The headline rows of the metrics ``m`` (by file stem: ``SOURCES``), by file name;
    those of a metrics file not present are left out."""
    out: dict[str, dict[str, float]] = {}
    if "learning" in m:
        out |= _learning(m["learning"])
    if "wandering" in m:
        out |= _wandering(m["wandering"])
    if "economy" in m:
        e = m["economy"]
        out["economy_scan_time_saving"] = {
            "traversa": e["scan_time_saving"],
            "paper": e["paper"]["scan_time_saving"],
        }
        out["economy_ray_saving"] = {
            "traversa": e["deterministic"]["per_request"]["ray_saving"],
            "paper": e["paper"]["scan_time_saving"],
        }
    if "sim_to_real" in m:
        for group in ("fig6", "office"):
            r = m["sim_to_real"][group]["reality"]
            out[f"sim_to_real_{group}_reality"] = {
                "traversa": r["accuracy"],
                "majority": r["majority"],
            }
    return out


def write_headline(metrics: dict, folder: Path) -> None:
    """Write ``headline(metrics)`` into ``folder``, a JSON file per row (atomically), and
    remove the files of rows no longer written."""
    rows = headline(metrics)
    folder.mkdir(parents=True, exist_ok=True)
    for stale in folder.glob("*.json"):
        if stale.stem not in rows:
            stale.unlink()
    for name, row in rows.items():
        text = json.dumps(row, indent=2) + "\n"
        atomic_write(folder / f"{name}.json", lambda tmp, text=text: Path(tmp).write_text(text))


if __name__ == "__main__":
    from traversa.reporting.outputs import project_root

    reports = project_root() / "reports"
    write_headline(load_sources(reports), reports / "metrics" / "headline")
