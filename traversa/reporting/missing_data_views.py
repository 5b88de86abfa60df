"""The missing-data study as a reader sees it: its table and its verdicts, written from
``reports/metrics/missing_data.json`` (notebook 06 and the README show the same text)."""

from __future__ import annotations


def _pct(value) -> str:
    return "-" if value is None else f"{100 * value:.1f}%"


def markdown_table(study: dict, models: str = "paper", times: dict | None = None) -> str:
    """One row per condition: accuracy (unknown counted as not afforded), balanced
    accuracy, the majority answer, the unknown share (mean, worst action), the answers
    equal to the dense view's or unknown, afforded where the dense view is not, and with
    ``times`` (``missing_data_times.json``) the feature time per image."""
    head = (
        "| view | accuracy | balanced | majority answer | unknown (worst action) "
        "| dense answer or unknown | afforded where dense is not |"
    )
    rule = "|---|---|---|---|---|---|---|"
    if times:
        head, rule = head + " ms per image |", rule + "---|"
    lines = [head, rule]
    for name, c in study["models"][models]["conditions"].items():
        row = (
            f"| {name} | {_pct(c['accuracy'])} | {_pct(c['balanced_accuracy'])}"
            f" | {_pct(c['majority_accuracy'])}"
            f" | {_pct(c['unknown_share'])} ({_pct(c['worst_unknown_share'])})"
            f" | {_pct(c['dense_or_unknown'])} | {_pct(c['afforded_where_dense_not'])} |"
        )
        if times:
            row += f" {times['feature_ms_per_image'][name]:.1f} |"
        lines.append(row)
    return "\n".join(lines)


def verdict_table(study: dict, rules: bool = True) -> str:
    """Per target: the rule, fixed before the study ran (unless not ``rules``), and its
    verdict for each model set, with the worst number it was judged on."""
    sets = list(study["models"])
    lines = [
        "| target |" + (" rule |" if rules else "") + "".join(f" {s} models |" for s in sets),
        "|---|" + ("---|" if rules else "") + "---|" * len(sets),
    ]
    for target, rule in study["targets"].items():
        cells = []
        for s in sets:
            verdict = study["models"][s]["verdicts"][target]
            word = "holds" if verdict["holds"] else "**fails**"
            cells.append(f"{word} ({_judged_on(verdict)})")
        rule_cell = f" {rule} |" if rules else ""
        lines.append(f"| {target} |{rule_cell} " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _judged_on(verdict: dict) -> str:
    """The number a verdict turned on, in words."""
    if "dense_accuracy" in verdict:
        return f"{_pct(verdict['accuracy'])}, dense {_pct(verdict['dense_accuracy'])}"
    if "accuracy" in verdict:
        return _pct(verdict["accuracy"])
    if "afforded_where_dense_not" in verdict:
        return (
            f"{_pct(verdict['dense_or_unknown'])} dense or unknown,"
            f" {_pct(verdict['unknown_share'])} unknown,"
            f" {_pct(verdict['afforded_where_dense_not'])} wrongly afforded"
        )
    return f"{_pct(verdict['dense_or_unknown'])} dense or unknown"
