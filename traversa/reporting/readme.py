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


def load_metrics(reports: Path) -> dict:
    """Every metrics file of ``reports/metrics``, by stem."""
    return {p.stem: json.loads(p.read_text()) for p in sorted((reports / "metrics").glob("*.json"))}


def _cell(text: str) -> str:
    return text.replace("|", "/").replace("\n", " ")


def results_table(m: dict) -> str:
    """The claims ledger's summary (``reports/metrics/claims.json``, stage ``claims``): one
    short row per claim (its notebook, the paper's figure, our headline number, the
    verdict), and the tally."""
    rows = m["claims"]["claims"]
    lines = ["| | nb | claim (paper) | paper | here | verdict |", "|---|---|---|---|---|---|"]
    lines += [
        f"| {r['id']} | {r['section']} | {_cell(r['claim'])} | {_cell(r['paper'])} |"
        f" {_cell(r['value'])} | {r['verdict']} |"
        for r in rows
    ]
    tally = ", ".join(f"{n} {v}" for v, n in m["claims"]["counts"].items())
    return "\n".join(lines) + f"\n\n{len(rows)} claims: {tally}.\n"


def blocks(m: dict) -> dict[str, str]:
    """Every generated block of the README, by marker name."""
    return {
        "results": results_table(m),
        "perception-study": markdown_table(
            m["sim_to_real"]["perception_study"],
            m["perception_study_times"],
            train_noise_m=m["sim_to_real"]["perception_study"]["default"]["train_noise_m"],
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
