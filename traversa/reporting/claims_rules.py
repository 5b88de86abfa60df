"""The claims ledger's grammar: what ``claims.yaml`` may say (validated by pydantic, one
line per error naming the claim and key), where a number comes from (a path into
``reports/metrics/*.json``), and the rules that turn numbers into a verdict.

A rule is fixed in the YAML before the numbers are read; this module only interprets it.
A source that the committed metrics do not hold yet gives *not testable here*, never a
guess.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from traversa.errors import TraversaError, clip, shorten

VERDICTS = ("reproduced", "partly", "not reproduced", "not testable here")
SECTIONS = ("01", "02", "03", "04", "05", "06", "07", "08")
#: The metrics files a path may name (the ``claims`` stage's deps in dvc.yaml).
METRICS_FILES = (
    "class_balance",
    "curiosity",
    "economy",
    "generalization",
    "learning",
    "learning_while_wandering",
    "relevant_grids",
    "sim_to_real",
    "wandering",
)
#: A path: a file's stem, then ``.key``, ``.*`` (every value), ``[*]`` (every item),
#: ``[n]`` (``[-1]``: the last), or ``[key=value,...]`` (the items whose keys hold those values).
_STEP = r"(\.[A-Za-z_%][\w%]*|\.\*|\[\*\]|\[-?\d+\]|\[[\w]+=[\w.]+(,[\w]+=[\w.]+)*\])"
_PATH = re.compile(rf"^(?P<file>[a-z_]+)(?P<steps>{_STEP}*)$")
_TOKEN = re.compile(_STEP)


class ClaimsError(TraversaError):
    """A claims file that cannot be read as a ledger."""


class MissingMetric(LookupError):
    """A source path the metrics do not hold (yet)."""


# -- the grammar ---------------------------------------------------------------------------


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _majority_of_confusion(c: dict) -> float:
    afforded = (c["tp"] + c["fn"]) / (c["tn"] + c["fp"] + c["fn"] + c["tp"])
    return max(afforded, 1 - afforded)


def _gain_over_majority(action: dict) -> float:
    return action["test_accuracy"] - _majority_of_confusion(action["confusion"])


def _pair_asymmetry(actions: list) -> float:
    """Largest relative difference of relevant-grid counts over left_h / right_h pairs."""
    by = {a["action"]: a["relevant_grids"] for a in actions}
    pairs = [
        (by[k], by["right" + k[4:]]) for k in by if k.startswith("left") and "right" + k[4:] in by
    ]
    return max(abs(a - b) / max(a, b, 1) for a, b in pairs)


def _headline(curiosity: dict) -> dict:
    """The configuration ``curiosity.json`` names as its headline."""
    want = (curiosity["headline"]["bootstrap"], curiosity["headline"]["band"])
    return next(c for c in curiosity["configs"] if (c["bootstrap"], c["band"]) == want)


def _headline_gain(curiosity: dict) -> float:
    config = _headline(curiosity)
    return config["final_accuracy"]["mean"] - config["random_at_same_interactions"]


def _headline_share_within(curiosity: dict) -> float:
    per_action = _headline(curiosity)["per_action"].values()
    return sum(a["budget_within_1pt"]["curiosity"] is not None for a in per_action) / len(
        per_action
    )


#: Functions applied to each value a path finds, before the reduction.
MAPS = {
    "majority_of_share": lambda s: max(s, 1 - s),
    "majority_of_confusion": _majority_of_confusion,
    "gain_over_majority": _gain_over_majority,
    "abs_diff_to_paper": lambda cell: abs(cell["mean"] - cell["paper"]),
    "pair_asymmetry": _pair_asymmetry,
    "mean_of_spread": lambda v: v["mean"] if isinstance(v, dict) else v,  # {mean, std} or a number
    "headline_gain": _headline_gain,
    "headline_share_within": _headline_share_within,
}
REDUCTIONS = ("one", "min", "max", "mean", "sum", "count", "span")


class Ref(_Strict):
    """A number read from the metrics: ``path``, each value through ``map``, then ``reduce``
    (``one``: the path names a single value); ``factor`` scales it (e.g. half of random's)."""

    path: str
    map: str | None = None
    reduce: Literal[REDUCTIONS] = "one"  # type: ignore[valid-type]
    factor: float = 1.0
    label: str | None = None
    unit: Literal["pct", "pp", "pct100", "points", "count", "m", "bool", "value"] = "value"

    @field_validator("path")
    @classmethod
    def _path(cls, path: str) -> str:
        found = _PATH.match(path)
        if not found:
            raise ValueError(f"bad path {clip(path)}")
        if found["file"] not in METRICS_FILES:
            raise ValueError(f"bad path {clip(path)}: no metrics file {found['file']!r}")
        return path

    @field_validator("map")
    @classmethod
    def _map(cls, name: str | None) -> str | None:
        if name is not None and name not in MAPS:
            raise ValueError(f"unknown map {clip(name)} (known: {', '.join(MAPS)})")
        return name


Operand = float | bool | list | Ref


class _Comparison(_Strict):
    value: Ref | None = None  # default: the claim's value
    label: str | None = None


class AtLeast(_Comparison):
    kind: Literal["at_least"]
    threshold: Operand


class AtMost(_Comparison):
    kind: Literal["at_most"]
    threshold: Operand


class BeatsBaseline(_Comparison):
    kind: Literal["beats_baseline"]
    baseline: Operand
    margin: float = 0.0


class Within(_Comparison):
    kind: Literal["within"]
    target: Operand
    tol: float = Field(ge=0)


class Equals(_Comparison):
    kind: Literal["equals"]
    expected: Operand


Comparison = Annotated[
    AtLeast | AtMost | BeatsBaseline | Within | Equals, Field(discriminator="kind")
]


class AllOf(_Strict):
    """Reproduced when every condition holds, partly when some do, not reproduced when
    none does."""

    kind: Literal["all_of"]
    conditions: list[Comparison] = Field(min_length=2)


class NotTestable(_Strict):
    kind: Literal["not_testable"]
    why: str


Rule = Annotated[
    AtLeast | AtMost | BeatsBaseline | Within | Equals | AllOf | NotTestable,
    Field(discriminator="kind"),
]


class Claim(_Strict):
    id: str = Field(pattern=r"^C\d+$")
    section: Literal[SECTIONS]  # type: ignore[valid-type]
    place: str
    quote: str
    claim: str
    paper: str
    measured: str
    value: Ref | None = None
    show: list[Ref] = []
    rule: Rule


class Ledger(_Strict):
    claims: list[Claim] = Field(min_length=1)


def _one_line(error: dict, document: dict) -> str:
    loc = list(error["loc"])
    where = ""
    if len(loc) >= 2 and loc[0] == "claims" and isinstance(loc[1], int):
        raw = (document.get("claims") or [])[loc[1]]
        name = raw.get("id") if isinstance(raw, dict) else None
        where = f"claim {name or '#' + str(loc[1] + 1)}: "
        loc = loc[2:]
    # pydantic names the union member it tried (e.g. 'at_least'); a reader wants the key
    parts = [p for p in loc if p not in _KINDS and p not in _MEMBERS]
    key = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in parts).lstrip(".")
    if error["type"] == "union_tag_invalid":
        message = (
            f"unknown rule kind {clip(error['input'].get('kind'))} (known: {', '.join(_KINDS)})"
        )
    elif error["type"] == "missing":
        message = "missing key"
    elif error["type"] == "extra_forbidden":
        message = "unknown key"
    else:
        message = shorten(" ".join(error["msg"].split()).removeprefix("Value error, "), 200)
    return f"{where}{key}: {message}" if key else f"{where}{message}"


_MEMBERS = ("float", "bool", "list[any]", "Ref")  # an operand's union members
_KINDS = ("at_least", "at_most", "beats_baseline", "within", "equals", "all_of", "not_testable")


def validate(document, source: str = "claims.yaml") -> Ledger:
    """The ledger ``document`` holds, or one line of :class:`ClaimsError` naming the claim
    and key at fault."""
    if not isinstance(document, dict):
        raise ClaimsError(f"{source}: expected a mapping with a 'claims' list")
    try:
        ledger = Ledger.model_validate(document)
    except ValidationError as exc:
        raise ClaimsError(f"{source}: {_one_line(exc.errors()[0], document)}") from None
    seen = set()
    for claim in ledger.claims:
        if claim.id in seen:
            raise ClaimsError(f"{source}: claim {claim.id}: id given twice")
        seen.add(claim.id)
        if claim.value is None and claim.rule.kind != "not_testable":
            raise ClaimsError(f"{source}: claim {claim.id}: value: missing key")
    return ledger


# -- reading numbers -----------------------------------------------------------------------


def _literal(text: str):
    try:
        return float(text)
    except ValueError:
        return text


def _name(index: int, item) -> str:
    """A list item as a reader names it: by its action or case, else its index."""
    for key in ("action", "case"):
        if isinstance(item, dict) and key in item:
            return f"{key}={item[key]}"
    return str(index)


def _step(items: list[tuple[str, object]], token: str) -> list[tuple[str, object]]:
    out = []
    for where, node in items:
        if token == ".*" and isinstance(node, dict):
            out += [(f"{where}.{k}", v) for k, v in node.items()]
        elif token == "[*]" and isinstance(node, list):
            out += [(f"{where}[{_name(i, v)}]", v) for i, v in enumerate(node)]
        elif token.startswith(".") and isinstance(node, dict) and token[1:] in node:
            out.append((where + token, node[token[1:]]))
        elif token[1:-1].lstrip("-").isdigit() and isinstance(node, list):
            index = int(token[1:-1])
            if -len(node) <= index < len(node):
                out.append((where + token, node[index]))
        elif "=" in token and isinstance(node, list):
            want = dict(pair.split("=") for pair in token[1:-1].split(","))
            out += [
                (f"{where}{token}", v)
                for v in node
                if isinstance(v, dict)
                and all(_literal(str(v.get(k))) == _literal(x) for k, x in want.items())
            ]
    return out


def resolve(metrics: dict, ref: Ref) -> tuple[object, str]:
    """``ref``'s value in ``metrics`` (by file stem) and where it came from (the path of the
    item a min/max picked); :class:`MissingMetric` when the metrics do not hold it."""
    found = _PATH.match(ref.path)
    if found["file"] not in metrics:
        raise MissingMetric(ref.path)
    items = [(found["file"], metrics[found["file"]])]
    for token in (m.group(0) for m in _TOKEN.finditer(found["steps"])):
        items = _step(items, token)
        if not items:
            raise MissingMetric(ref.path)
    if ref.map:
        try:
            items = [(w, MAPS[ref.map](v)) for w, v in items]
        except (KeyError, TypeError, ValueError, ZeroDivisionError, StopIteration):
            raise MissingMetric(f"{ref.path} (as {ref.map})") from None
    values = [v for _, v in items]
    if any(isinstance(v, float) and math.isnan(v) for v in values):
        raise MissingMetric(f"{ref.path} (NaN)")
    if ref.reduce == "one":
        if len(items) != 1:
            raise MissingMetric(f"{ref.path} (one value expected, {len(items)} found)")
        return _scale(values[0], ref.factor), items[0][0]
    if ref.reduce == "count":
        return len(values), ref.path
    if ref.reduce == "span":
        return [_scale(min(values), ref.factor), _scale(max(values), ref.factor)], ref.path
    if ref.reduce in ("min", "max"):
        where, value = (min if ref.reduce == "min" else max)(items, key=lambda wv: wv[1])
        return _scale(value, ref.factor), where
    total = sum(values)
    return _scale(total / len(values) if ref.reduce == "mean" else total, ref.factor), ref.path


def _scale(value, factor: float):
    return value * factor if factor != 1.0 and isinstance(value, int | float) else value


# -- judging -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Outcome:
    """One condition's result: whether it holds and the sentence that says so."""

    holds: bool
    text: str


def fmt(value, unit: str = "value") -> str:
    """A number as a reader reads it, in the claim's unit."""
    if isinstance(value, list) and len(value) == 2 and unit != "value":
        return f"{fmt(value[0], unit)}-{fmt(value[1], unit)}"
    if isinstance(value, bool) or value is None or isinstance(value, list | str):
        return str(value)
    if unit == "pct":
        return f"{100 * value:.1f}%"
    if unit == "pct100":
        return f"{value:.1f}%"
    if unit == "pp":  # a difference of two shares, in percentage points
        return f"{100 * value:+.1f} points"
    if unit == "points":
        return f"{value:.1f} points"
    if unit == "m":
        return f"{value:.1f} m"
    if unit == "count" or float(value).is_integer():
        return f"{value:g}"
    return f"{value:.3g}"


def _operand(metrics: dict, operand, unit: str) -> tuple[object, str]:
    if isinstance(operand, Ref):
        value, _ = resolve(metrics, operand)
        name = operand.label or operand.path
        shown = fmt(value, operand.unit if operand.unit != "value" else unit)
        return value, f"{shown} ({name})"
    return operand, fmt(operand, unit)


def compare(metrics: dict, rule, value, unit: str) -> Outcome:
    """One comparison of ``value`` (or the rule's own) against its threshold."""
    at = ""
    if rule.value is not None:
        value, where = resolve(metrics, rule.value)
        unit = rule.value.unit
        at = f" at {where}" if rule.value.reduce in ("min", "max") else ""
    shown = fmt(value, unit)
    if rule.kind == "at_least":
        other, said = _operand(metrics, rule.threshold, unit)
        holds, text = (
            value >= other - 1e-12,
            f"{shown} {'>=' if value >= other - 1e-12 else '<'} {said}",
        )
    elif rule.kind == "at_most":
        other, said = _operand(metrics, rule.threshold, unit)
        holds, text = (
            value <= other + 1e-12,
            f"{shown} {'<=' if value <= other + 1e-12 else '>'} {said}",
        )
    elif rule.kind == "beats_baseline":
        other, said = _operand(metrics, rule.baseline, unit)
        holds = value > other + rule.margin
        step = f"{100 * rule.margin:.1f} points" if unit == "pct" else fmt(rule.margin, unit)
        margin = f" + {step}" if rule.margin else ""
        text = f"{shown} {'>' if holds else '<='} {said}{margin}"
    elif rule.kind == "within":
        other, said = _operand(metrics, rule.target, unit)
        holds = abs(value - other) <= rule.tol + 1e-12
        tol = {"pct": "pp", "pct100": "points"}.get(unit, unit)  # a share's tolerance is points
        tol = fmt(rule.tol, tol).lstrip("+")
        text = f"{shown} {'within' if holds else 'not within'} {tol} of {said}"
    else:  # equals
        other, said = _operand(metrics, rule.expected, unit)
        holds = value == other or (
            isinstance(value, float) and isinstance(other, float) and math.isclose(value, other)
        )
        text = f"{shown} {'=' if holds else '!='} {said}"
    label = f"{rule.label}: " if rule.label else ""
    return Outcome(bool(holds), label + text + at)
