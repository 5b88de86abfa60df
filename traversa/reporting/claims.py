"""The claims ledger: every claim of the paper (and of the ICDL sequel that notebook 07
tests) in ``claims.yaml``, judged by its fixed rule on ``reports/metrics/*.json``.

``python -m traversa.reporting.claims`` writes ``reports/claims.md`` and
``reports/metrics/claims.json``; README's results table is its summary
(``traversa.reporting.readme``) and each notebook shows its section's rows
(:func:`show_section`) at its top and its end.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from traversa.errors import TraversaError, read_document
from traversa.reporting.claims_rules import (
    METRICS_FILES,
    SECTIONS,
    VERDICTS,
    Claim,
    ClaimsError,
    Ledger,
    MissingMetric,
    compare,
    fmt,
    resolve,
    validate,
)
from traversa.reporting.outputs import project_root, write_json
from traversa.storage.atomic import atomic_write

CLAIMS_FILE = "claims.yaml"
SECTION_TITLES = {
    "01": "perception (Sec. III, IV-A)",
    "02": "learning (Sec. V-A)",
    "03": "relevant grids (Sec. V-A, Fig. 4)",
    "04": "wandering and economy (Sec. V-B, Fig. 5, Sec. VI)",
    "05": "novel objects (Sec. V-C, Table I)",
    "06": "the real robot (Sec. V-D, Fig. 6)",
    "07": "curiosity (ICDL 2007 sequel)",
    "08": "learning while wandering (beyond the paper: its thesis on the robot's own runs)",
}
HEADER = "| id | claim (paper) | paper | here | verdict |\n|---|---|---|---|---|\n"


def load(path: str | Path | None = None) -> Ledger:
    """The validated ledger (default: ``claims.yaml`` at the project's root)."""
    path = Path(path) if path else project_root() / CLAIMS_FILE
    return validate(read_document(path, ClaimsError, syntax="yaml"), str(path))


def load_metrics(metrics_dir: str | Path) -> dict:
    """The metrics files the ledger reads that exist in ``metrics_dir``, by stem. Python's
    parser, not the strict reader: a stage writes NaN where a number is undefined (a rank
    correlation of constant values), which the ledger judges *not testable here*."""
    out = {}
    for name in METRICS_FILES:
        path = Path(metrics_dir) / f"{name}.json"
        if path.exists():
            try:
                out[name] = json.loads(path.read_text())
            except (UnicodeDecodeError, json.JSONDecodeError) as exc:
                raise ClaimsError(f"{path}: not a metrics file: {exc}") from None
    return out


def _here(claim: Claim, metrics: dict) -> str:
    """What we measured, as text: the claim's value and its shown companions."""
    parts = []
    for ref in ([claim.value] if claim.value else []) + list(claim.show):
        try:
            value, _ = resolve(metrics, ref)
        except MissingMetric:
            continue
        parts.append(f"{ref.label + ' ' if ref.label else ''}{fmt(value, ref.unit)}")
    return "; ".join(parts) or "-"


def judge(claim: Claim, metrics: dict) -> dict:
    """The claim's verdict and one-line reason from ``metrics`` (file stem -> JSON)."""
    rule = claim.rule
    row = {k: getattr(claim, k) for k in ("id", "section", "place", "quote", "claim", "paper")}
    row["value"] = "-"
    if rule.kind == "not_testable":
        return {**row, "here": _here(claim, metrics), "verdict": VERDICTS[3], "reason": rule.why}
    try:
        value, where = resolve(metrics, claim.value)
        conditions = rule.conditions if rule.kind == "all_of" else [rule]
        outcomes = [compare(metrics, c, value, claim.value.unit) for c in conditions]
    except MissingMetric as missing:
        reason = f"metric not yet produced: {missing.args[0]}"
        return {**row, "here": _here(claim, metrics), "verdict": VERDICTS[3], "reason": reason}
    except TypeError:  # a path that names a table where a number belongs
        reason = f"metric not a number: {claim.value.path}"
        return {**row, "here": "-", "verdict": VERDICTS[3], "reason": reason}
    label = f"{claim.value.label} " if claim.value.label else ""
    row["value"] = label + fmt(value, claim.value.unit)
    held = sum(o.holds for o in outcomes)
    verdict = VERDICTS[0] if held == len(outcomes) else VERDICTS[1] if held else VERDICTS[2]
    if len(outcomes) == 1:
        verdict = VERDICTS[0] if held else VERDICTS[2]
    reason = "; ".join(f"{o.text} {'(yes)' if o.holds else '(no)'}" for o in outcomes)
    if claim.value.reduce in ("min", "max"):
        reason += f"; {claim.value.reduce} at {where}"
    return {**row, "here": _here(claim, metrics), "verdict": verdict, "reason": reason}


def evaluate(ledger: Ledger, metrics: dict) -> list[dict]:
    """Every claim's row, in the ledger's order."""
    return [judge(claim, metrics) for claim in ledger.claims]


def _cell(text: str) -> str:
    """Text fit for a markdown table's cell."""
    return text.replace("|", "/").replace("\n", " ")


def rows_table(rows: list[dict]) -> str:
    """Rows as the markdown table the notebooks and ``claims.md`` show."""
    return HEADER + "".join(
        f"| {r['id']} | {_cell(r['claim'])} ({r['place']}) | {_cell(r['paper'])} |"
        f" {_cell(r['here'])} | **{r['verdict']}**: {_cell(r['reason'])} |\n"
        for r in rows
    )


def counts(rows: list[dict]) -> dict[str, int]:
    return {v: sum(r["verdict"] == v for r in rows) for v in VERDICTS}


def markdown(rows: list[dict]) -> str:
    """``reports/claims.md``: the rules in brief, then each section's rows with quotes."""
    out = [
        "# Claims ledger\n",
        "Every claim of Ugur et al. (ICRA 2007) and of the ICDL 2007 sequel tested in notebook"
        " 07, judged by the rule fixed for it in `claims.yaml` on `reports/metrics/*.json`"
        " (written by `python -m traversa.reporting.claims`). A rule of one condition gives"
        " *reproduced* or *not reproduced*; a rule of several gives *partly* when only some"
        " hold; a claim whose number this project cannot measure, or whose metric is not"
        " written yet, is *not testable here*, with why.\n",
        "Tally: " + ", ".join(f"{n} {v}" for v, n in counts(rows).items()) + ".\n",
    ]
    for section in SECTIONS:
        part = [r for r in rows if r["section"] == section]
        if not part:
            continue
        out.append(f"## {section}: {SECTION_TITLES[section]}\n")
        out.append(rows_table(part))
        out += [f'- {r["id"]} ({r["place"]}): "{r["quote"]}"' for r in part]
        out.append("")
    return "\n".join(out)


def section_table(section: str, reports_dir: str | Path = "reports") -> str:
    """A notebook's ledger rows, judged on the metrics now in ``reports_dir/metrics``."""
    if section not in SECTIONS:
        raise ClaimsError(f"no section {section!r} (one of {', '.join(SECTIONS)})")
    root = project_root()
    rows = evaluate(load(root / CLAIMS_FILE), load_metrics(root / reports_dir / "metrics"))
    return rows_table([r for r in rows if r["section"] == section])


def show_section(section: str, reports_dir: str | Path = "reports", update: bool = False):
    """The section's rows as markdown for a notebook: at its top (``update=False``, from
    the metrics present before it runs) and at its end (``update=True``: the same rows on
    the metrics it has just written, also replacing the top's output in place)."""
    from IPython.display import Markdown, display, update_display

    table = Markdown(section_table(section, reports_dir))
    if update:
        update_display(table, display_id=f"ledger-{section}")
        return table
    display(table, display_id=f"ledger-{section}")
    return None


def write(root: Path, reports_dir: str = "reports") -> list[dict]:
    """Judge the ledger on ``reports_dir/metrics`` and write ``claims.md`` and
    ``metrics/claims.json`` beside them."""
    reports = root / reports_dir
    rows = evaluate(load(root / CLAIMS_FILE), load_metrics(reports / "metrics"))
    write_json({"counts": counts(rows), "claims": rows}, reports / "metrics" / "claims.json")
    text = markdown(rows)
    atomic_write(reports / "claims.md", lambda tmp: tmp.write_text(text))
    return rows


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    root = project_root()
    try:
        rows = write(root, *(argv[:1] or ["reports"]))
    except TraversaError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(", ".join(f"{n} {v}" for v, n in counts(rows).items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
