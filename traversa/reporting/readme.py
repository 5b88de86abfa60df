"""The README's result tables, written from ``reports/metrics/*.json``: the numbers a reader
sees first are the pipeline's, never typed by hand.

Each table sits in README.md between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->``;
``python -m traversa.reporting.readme`` rewrites them from the committed metrics, and
``tests/reporting/test_readme.py`` fails when README and metrics disagree.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from traversa.reporting import missing_data_views
from traversa.reporting.study_table import markdown_table
from traversa.reporting.verdicts import _pct
from traversa.reporting.verdicts import _span as _range


def load_metrics(reports: Path) -> dict:
    """Every metrics file of ``reports/metrics``, by stem."""
    return {p.stem: json.loads(p.read_text()) for p in sorted((reports / "metrics").glob("*.json"))}


def results_table(m: dict) -> str:
    """The paper's claims beside ours, one row each (Sec. V)."""
    learning = m["learning"]
    actions = learning["actions"]
    paper = learning["paper"]
    lo = min(actions, key=lambda a: a["spread"]["test_accuracy"]["mean"])
    hi = max(actions, key=lambda a: a["spread"]["test_accuracy"]["mean"])
    selected = [a["n_selected"] for a in actions]
    channels = m["relevant_grids"]["selected_by_channel"]
    ctrl = m["wandering"]["controllers"]
    economy = m["economy"]
    decision = economy["decision_time"]
    s2r = m["sim_to_real"]
    study = s2r["perception_study"]["default"]
    missing = m["missing_data"]["models"]["paper"]["conditions"]
    noisy_lost = next(k for k, c in missing.items() if c["kind"] == "lost" and "noise" in k)
    sparse = next(k for k, c in missing.items() if c["kind"] == "sparse")

    def room(name):
        c = ctrl[name]
        return f"{c['distance_m']['mean']:.1f} m, {c['stops']['mean']:.1f} stops"

    rows = [
        ("", "paper", "traversa"),
        (
            "afforded share per action",
            "not given",
            _range(m["class_balance"]["afforded_share"].values()),
        ),
        (
            "test accuracy per action (one split)",
            _range(paper["accuracy_range"]),
            _range(a["test_accuracy"] for a in actions),
        ),
        (
            "test accuracy over 5 other splits (mean +- std)",
            "-",
            f"{_pct(lo['spread']['test_accuracy']['mean'])} +- "
            f"{_pct(lo['spread']['test_accuracy']['std'])} ({lo['action']}) to "
            f"{_pct(hi['spread']['test_accuracy']['mean'])} +- "
            f"{_pct(hi['spread']['test_accuracy']['std'])} ({hi['action']})",
        ),
        (
            "balanced accuracy (mean recall of both classes), one split",
            "not given",
            _range(a["balanced_accuracy"] for a in actions),
        ),
        (
            "selected features per action",
            f"{paper['n_selected_range'][0]}-{paper['n_selected_range'][1]}"
            f" (at most {100 * paper['max_share_selected']:.1f}%)",
            f"{min(selected)}-{max(selected)}",
        ),
        (
            "relevant grids shift left to right with the heading (Fig. 4)",
            "yes",
            "rank correlation of heading and grid angle "
            f"{m['relevant_grids']['heading_vs_grid_angle_rank_correlation']:.2f}",
        ),
        (
            "vertical shape (phi) matters more than horizontal (theta)",
            "yes",
            f"{channels['phi']} phi, {channels['theta']} theta, {channels['distance']}"
            " distance features selected over the 7 actions",
        ),
        (
            "wandering 5 rooms x 80 actions: distance, stops at objects (mean)",
            "Fig. 5, not measured",
            f"learned {room('affordance')}; obstacle avoidance {room('obstacle_avoidance')};"
            f" random {room('random')}; oracle {room('oracle')}",
        ),
        (
            "relevant-only perception saves, per request: scan / features",
            f"{_pct(economy['paper']['scan_time_saving'])} /"
            f" {_pct(economy['paper']['feature_time_saving'])}",
            f"{_pct(economy['scan_time_saving'])} / {_pct(economy['feature_time_saving'])}",
        ),
        (
            "one decision (all its requests)",
            "-",
            f"median {decision['median_ms']:.1f} ms, p95 {decision['p95_ms']:.1f} ms"
            # economy.json written before the runs' decision times held their 30 ms share
            + (
                f", {_pct(decision['share_over_30'])} over 30 ms"
                if "share_over_30" in decision
                else f", slowest {decision['max_ms']:.1f} ms"
            ),
        ),
        (
            "Fig. 6 placements, training world / reality profile",
            "eliminates the non-afforded actions",
            f"{_pct(s2r['fig6']['training']['accuracy'])} /"
            f" {_pct(s2r['fig6']['reality']['accuracy'])}",
        ),
        (
            "office objects, training world / reality profile",
            "eliminates the non-afforded actions",
            f"{_pct(s2r['office']['training']['accuracy'])} /"
            f" {_pct(s2r['office']['reality']['accuracy'])}",
        ),
        (
            f"unseen scenes, {noisy_lost} / {sparse}: accuracy (unknown as not afforded)",
            "-",
            f"{_pct(missing[noisy_lost]['accuracy'])} / {_pct(missing[sparse]['accuracy'])}"
            f" (dense {_pct(missing['dense']['accuracy'])})",
        ),
        (
            "empty floor's pixels in the floor bin under 1 cm range noise",
            "-",
            _pct(study["floor_bin_share_1cm"]),
        ),
        (
            "Table I: mean difference to the paper's cells",
            "-",
            f"{m['generalization']['mean_abs_difference_to_paper_pct_points']:.1f} points",
        ),
    ]
    lines = [f"| {a} | {b} | {c} |" for a, b, c in rows]
    lines.insert(1, "|---|---|---|")
    return "\n".join(lines) + "\n"


def blocks(m: dict) -> dict[str, str]:
    """Every generated block of the README, by marker name."""
    return {
        "results": results_table(m),
        "perception-study": markdown_table(
            m["sim_to_real"]["perception_study"], m["perception_study_times"]
        ),
        "missing-data-verdicts": missing_data_views.verdict_table(m["missing_data"], rules=False)
        + "\n",
    }


def _pattern(name: str) -> re.Pattern:
    return re.compile(rf"(<!-- {re.escape(name)}:begin -->\n)(.*?)(<!-- {name}:end -->)", re.S)


def current_blocks(text: str, names) -> dict[str, str | None]:
    """What the README holds between each pair of markers (None: no markers)."""
    out = {}
    for name in names:
        found = _pattern(name).search(text)
        out[name] = found.group(2) if found else None
    return out


def rewrite(readme: Path, reports: Path) -> bool:
    """Rewrite the README's blocks from the metrics; whether anything changed."""
    text = readme.read_text()
    new = text
    for name, block in blocks(load_metrics(reports)).items():
        if not _pattern(name).search(new):
            raise SystemExit(f"{readme}: no <!-- {name}:begin --> ... end markers")
        new = _pattern(name).sub(lambda g, block=block: g.group(1) + block + g.group(3), new)
    if new != text:
        readme.write_text(new)
    return new != text


if __name__ == "__main__":
    from traversa.reporting.outputs import project_root

    root = project_root()
    changed = rewrite(root / "README.md", root / "reports")
    print("README.md rewritten" if changed else "README.md already matches the metrics")
    sys.exit(0)
