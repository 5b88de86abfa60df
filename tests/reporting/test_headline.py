"""The headline metrics: a row per quantity, copied from the metrics files, the only
metrics DVC prints; the curves DVC draws come from committed tables."""

import json
from pathlib import Path

import pandas as pd
import yaml

from traversa.reporting import headline

ROOT = Path(__file__).resolve().parents[2]
COLUMNS = {"traversa", "paper", "majority", "random"}


def committed_metrics() -> dict:
    return headline.load_sources(ROOT / "reports")


def test_rows_have_few_shared_columns_and_copy_the_metrics():
    m = committed_metrics()
    rows = headline.headline(m)
    assert len(rows) >= 10
    assert all(set(row) <= COLUMNS and "traversa" in row for row in rows.values())
    wandering = m["wandering"]
    assert rows["wandering_stops_as_paper"] == {
        "traversa": wandering["variants"]["affordance_as_paper"]["stops"]["mean"],
        "random": wandering["controllers"]["random"]["stops"]["mean"],
    }
    accuracy = [a["test_accuracy"] for a in m["learning"]["actions"]]
    assert rows["learning_accuracy_worst_action"]["traversa"] == min(accuracy)
    office = m["sim_to_real"]["office"]["reality"]
    assert rows["sim_to_real_office_reality"]["majority"] == office["majority"]


def test_the_majority_answer_from_confusion_counts():
    assert headline._majority({"tn": 10, "fp": 5, "fn": 15, "tp": 70}) == 0.85
    assert headline._majority({"tn": 70, "fp": 15, "fn": 5, "tp": 10}) == 0.85


def test_a_missing_metrics_file_leaves_its_rows_out():
    m = committed_metrics()
    rows = headline.headline({"economy": m["economy"]})
    assert set(rows) == {"economy_scan_time_saving", "economy_ray_saving"}


def test_the_committed_headline_is_what_the_metrics_give(tmp_path):
    headline.write_headline(committed_metrics(), tmp_path)
    (tmp_path / "stale.json").write_text("{}")
    headline.write_headline(committed_metrics(), tmp_path)
    written = {p.name: json.loads(p.read_text()) for p in tmp_path.glob("*.json")}
    committed = {
        p.name: json.loads(p.read_text())
        for p in (ROOT / "reports" / "metrics" / "headline").glob("*.json")
    }
    assert "stale.json" not in written
    assert written == committed


def dvc_yaml() -> dict:
    return yaml.safe_load((ROOT / "dvc.yaml").read_text())


def test_the_headline_is_the_only_metrics_output():
    """dvc.yaml declares each file the headline writes, and no other metrics: a file
    written but not declared (or declared but no longer written) fails here."""
    metrics = [
        next(iter(out)) if isinstance(out, dict) else out
        for stage in dvc_yaml()["stages"].values()
        for out in stage.get("metrics", [])
    ]
    rows = headline.headline(committed_metrics())
    assert sorted(metrics) == sorted(f"reports/metrics/headline/{name}.json" for name in rows)


def test_every_plot_reads_fields_of_a_committed_table_with_a_template_that_exists():
    plots = dvc_yaml()["plots"]
    assert len(plots) >= 6
    builtin = {"simple", "linear", "scatter", "smooth"}
    for entry in plots:
        ((name, plot),) = entry.items()
        for path, fields in plot["y"].items():
            table = pd.read_csv(ROOT / path, nrows=1)
            fields = fields if isinstance(fields, list) else [fields]
            assert {plot["x"], *fields} <= set(table.columns), name
        template = plot["template"]
        assert template in builtin or (ROOT / ".dvc" / "plots" / f"{template}.json").exists()
        if template in {"by_action", "by_controller", "curiosity"}:
            facet = json.loads((ROOT / ".dvc" / "plots" / f"{template}.json").read_text())
            assert facet["facet"]["field"] in table.columns, name
