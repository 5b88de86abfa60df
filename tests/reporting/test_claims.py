"""The claims ledger judges by its rules: every rule flips with its numbers, no claim has
one verdict whatever the numbers, the committed ledger is the committed metrics', a
malformed ledger is one line naming the claim, and README's table is the ledger's."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from traversa.reporting import claims, claims_rules, readme
from traversa.reporting.claims_rules import ClaimsError, Ref

ROOT = Path(__file__).parents[2]
LEDGER = claims.load(ROOT / "claims.yaml")
METRICS = claims.load_metrics(ROOT / "reports" / "metrics")


def claim_of(rule: dict, value_path: str = "learning.x") -> claims_rules.Claim:
    document = {
        "claims": [
            {
                "id": "C1",
                "section": "02",
                "place": "Sec. V",
                "quote": "q",
                "claim": "c",
                "paper": "p",
                "measured": "m",
                "value": {"path": value_path},
                "rule": rule,
            }
        ]
    }
    return claims_rules.validate(document).claims[0]


def verdict(rule: dict, metrics: dict) -> str:
    return claims.judge(claim_of(rule), metrics)["verdict"]


@pytest.mark.parametrize(
    ("rule", "low", "high", "below", "above"),
    [
        ({"kind": "at_least", "threshold": 0.9}, 0.89, 0.91, "not reproduced", "reproduced"),
        ({"kind": "at_most", "threshold": 0.9}, 0.89, 0.91, "reproduced", "not reproduced"),
        (
            {"kind": "beats_baseline", "baseline": {"path": "learning.base"}, "margin": 0.05},
            0.84,
            0.86,
            "not reproduced",
            "reproduced",
        ),
        ({"kind": "within", "target": 0.5, "tol": 0.1}, 0.39, 0.41, "not reproduced", "reproduced"),
        ({"kind": "equals", "expected": 7}, 6, 7, "not reproduced", "reproduced"),
    ],
)
def test_every_rule_kind_flips_at_its_threshold(rule, low, high, below, above):
    assert verdict(rule, {"learning": {"x": low, "base": 0.8}}) == below
    assert verdict(rule, {"learning": {"x": high, "base": 0.8}}) == above


def test_all_of_gives_partly_when_some_conditions_hold():
    rule = {
        "kind": "all_of",
        "conditions": [
            {"kind": "at_most", "threshold": {"path": "learning.random", "factor": 0.5}},
            {"kind": "at_most", "threshold": {"path": "learning.oracle", "factor": 2}},
        ],
    }
    seen = {
        x: verdict(rule, {"learning": {"x": x, "random": 32.4, "oracle": 1.2}})
        for x in (2.0, 6.0, 20.0)
    }
    assert seen == {2.0: "reproduced", 6.0: "partly", 20.0: "not reproduced"}


#: Metrics other studies add: the ledger reads them once they are written.
LATER = {
    "relevant_grids.compactness.mean_components.four_connected": (
        "relevant_grids",
        "compactness",
        {"mean_components": {"four_connected": 3.0, "eight_connected": 2.0}},
    ),
    "relevant_grids.phi_theta.phi_share_where_theta_exists": (
        "relevant_grids",
        "phi_theta",
        {"phi_share_where_theta_exists": 0.7},
    ),
    "wandering.deviations.*.removed_from_deployed.stops": (
        "wandering",
        "deviations",
        {
            name: {"added_to_paper": {"stops": 30.0}, "removed_from_deployed": {"stops": 9.0}}
            for name in ("experience", "margin", "veto", "turns")
        },
    ),
}


@pytest.mark.parametrize("path", LATER)
def test_an_absent_metric_is_not_testable_until_it_is_written(path):
    (claim,) = [c for c in LEDGER.claims if c.value is not None and c.value.path == path]
    stem, key, value = LATER[path]
    without = {**METRICS, stem: {k: v for k, v in METRICS[stem].items() if k != key}}
    row = claims.judge(claim, without)
    assert row["verdict"] == "not testable here"
    assert row["reason"] == f"metric not yet produced: {path}"
    written = {**METRICS, stem: {**METRICS[stem], key: value}}
    assert claims.judge(claim, written)["verdict"] == "reproduced"


def _operand(rule):
    return {
        "at_least": "threshold",
        "at_most": "threshold",
        "beats_baseline": "baseline",
        "within": "target",
        "equals": "expected",
    }[rule.kind]


def _tries(t, tol: float):
    """Numbers below, at and above ``t`` (past the tolerance), or lists equal and not."""
    if isinstance(t, list):
        return [t, [*t, -1]]
    if isinstance(t, bool):
        return [t, not t]
    step = abs(t) * 0.05 + 0.01
    return [t - tol - step, t, t + tol + step]


@pytest.mark.parametrize("claim", LEDGER.claims, ids=lambda c: c.id)
def test_no_claim_has_one_verdict_whatever_the_numbers(claim, monkeypatch):
    """Each condition's number is set just below, at and just above its threshold (read
    from the committed metrics), the others kept as committed; the verdicts must differ."""
    if claim.rule.kind == "not_testable":
        assert claim.rule.why
        return
    real = claims_rules.resolve
    rules = claim.rule.conditions if claim.rule.kind == "all_of" else [claim.rule]
    seen = set()
    for rule in rules:
        varied = rule.value or claim.value
        operand = getattr(rule, _operand(rule))
        t = real(METRICS, operand)[0] if isinstance(operand, Ref) else operand
        for x in _tries(t, getattr(rule, "tol", 0.0)):

            def fake(metrics, ref, x=x, varied=varied):
                return (x, ref.path) if ref is varied else real(metrics, ref)

            monkeypatch.setattr(claims_rules, "resolve", fake)
            monkeypatch.setattr(claims, "resolve", fake)
            try:
                seen.add(claims.judge(claim, METRICS)["verdict"])
            finally:
                monkeypatch.undo()
    assert len(seen) >= 2, f"{claim.id}: {seen} whatever the numbers"


def test_the_committed_ledger_is_the_committed_metrics():
    rows = claims.evaluate(LEDGER, METRICS)
    written = json.loads((ROOT / "reports" / "metrics" / "claims.json").read_text())
    assert written == json.loads(json.dumps({"counts": claims.counts(rows), "claims": rows})), (
        "stale: python -m traversa.reporting.claims"
    )
    assert (ROOT / "reports" / "claims.md").read_text() == claims.markdown(rows)
    assert {r["section"] for r in rows} == set(claims_rules.SECTIONS)


def test_the_paper_robot_and_office_objects_are_judged_against_their_baselines():
    rows = {r["id"]: r for r in claims.evaluate(LEDGER, METRICS)}
    paper_robot = next(r for r in rows.values() if "paper's robot" in r["claim"])
    assert paper_robot["verdict"] == "not reproduced"  # 71.8 stops against random's 32.4
    office = next(r for r in rows.values() if r["claim"].startswith("office objects"))
    assert "majority answer" in office["reason"]


def test_readme_table_is_the_ledger_summary():
    rows = claims.evaluate(LEDGER, METRICS)
    found = readme.current_blocks((ROOT / "README.md").read_text(), ["results"])["results"]
    assert found == readme.results_table(
        {"claims": {"counts": claims.counts(rows), "claims": rows}}
    )
    assert found.count("\n| C") == len(LEDGER.claims)
    for row in rows:
        assert f"| {row['id']} | {row['section']} |" in found and row["verdict"] in found


def test_the_claims_stage_reads_every_file_a_path_may_name():
    stage = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]["claims"]
    files = {f"reports/metrics/{name}.json" for name in claims_rules.METRICS_FILES}
    assert files | {"claims.yaml"} <= set(stage["deps"])


def ledger_with(change) -> dict:
    document = yaml.safe_load((ROOT / "claims.yaml").read_text())
    change(document["claims"][3])
    return document


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda c: c["rule"].update(kind="at_leest"),
            "claim C4: rule: unknown rule kind 'at_leest'",
        ),
        (lambda c: c.pop("quote"), "claim C4: quote: missing key"),
        (lambda c: c["value"].update(path="learning..x"), "claim C4: value.path: bad path"),
        (lambda c: c["value"].update(path="nowhere.x"), "no metrics file 'nowhere'"),
        (lambda c: c["value"].update(reduce="median"), "claim C4: value.reduce"),
        (lambda c: c.update(colour="red"), "claim C4: colour: unknown key"),
        (lambda c: c["value"].update(map="mystery"), "unknown map 'mystery'"),
    ],
)
def test_a_malformed_ledger_is_one_line_naming_the_claim(change, message):
    with pytest.raises(ClaimsError) as caught:
        claims_rules.validate(ledger_with(change))
    text = str(caught.value)
    assert message in text and "\n" not in text


def test_the_command_exits_2_on_a_bad_ledger(tmp_path):
    (tmp_path / "dvc.yaml").write_text("stages: {}\n")
    (tmp_path / "claims.yaml").write_text("claims: [{id: C1}]\n")
    done = subprocess.run(
        [sys.executable, "-m", "traversa.reporting.claims"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(ROOT), "PATH": ""},
    )
    assert done.returncode == 2
    assert done.stderr.startswith("error: ") and done.stderr.count("\n") == 1


@pytest.mark.parametrize("section", claims_rules.SECTIONS)
def test_each_executed_notebook_shows_its_ledger_rows(section):
    """The executed notebook's last cell (and its top, replaced in place) is the section's
    rows on the committed metrics (skipped for a notebook executed before the ledger)."""
    (executed,) = (ROOT / "reports").glob(f"{section}_*.ipynb")
    cells = json.loads(executed.read_text())["cells"]
    top = [c for c in cells if c.get("id") == f"ledger-{section}-top"]
    if not top:
        pytest.skip(f"{executed.name} was executed before the ledger")
    expected = claims.section_table(section)
    for cell in (top[0], cells[-1]):
        shown = [
            "".join(o["data"]["text/markdown"])
            for o in cell["outputs"]
            if "text/markdown" in o.get("data", {})
        ]
        assert shown == [expected]


def test_a_path_to_a_table_is_not_a_number():
    row = claims.judge(claim_of({"kind": "at_least", "threshold": 1}), {"learning": {"x": {}}})
    assert (row["verdict"], row["reason"]) == (
        "not testable here",
        "metric not a number: learning.x",
    )


def test_an_undefined_number_is_not_testable(tmp_path):
    (tmp_path / "learning.json").write_text('{"x": NaN}')
    row = claims.judge(
        claim_of({"kind": "at_least", "threshold": 1}), claims.load_metrics(tmp_path)
    )
    assert (row["verdict"], row["reason"]) == (
        "not testable here",
        "metric not yet produced: learning.x (NaN)",
    )
    (tmp_path / "learning.json").write_text("{")
    with pytest.raises(ClaimsError, match="learning.json: not a metrics file"):
        claims.load_metrics(tmp_path)
