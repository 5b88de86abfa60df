"""The rules of ``params.yaml``'s fields: each failure reads ``<section>.<key>: <message>``
(a ``ConfigError``), the strict types, and the frozen dataclass every section is."""

import operator
import typing
from collections.abc import Callable
from typing import Annotated, Any

from pydantic import AfterValidator, ConfigDict, Strict
from pydantic.dataclasses import dataclass
from pydantic_core import PydanticCustomError

from traversa.errors import TraversaError, clip

SHAPES = ("box", "sphere", "cylinder_upright", "cylinder_lying")


class ConfigError(TraversaError):
    """A parameter file that is not what the pipeline expects; the message names the field."""


# -- rules: each failure reads ``<section>.<key>: <message>`` ------------------------------


def _fail(message: str, field: str | None = None) -> typing.NoReturn:
    """Reject a value; ``field`` (dotted, below the validated class) is the key to name."""
    raise PydanticCustomError("rule", message, {"field": field} if field else None)


def _require(ok: bool, field: str, message: str) -> None:
    """A check across keys, in ``__post_init__``: on failure, name ``field``."""
    if not ok:
        _fail(message, field)


def _rule(ok: Callable[[Any], bool], message: str | Callable[[Any], str]) -> AfterValidator:
    """A check of one key's value (``message`` may be made from the bad value)."""

    def check(value):
        if not ok(value):
            _fail(message(value) if callable(message) else message)
        return value

    return AfterValidator(check)


def _gt(bound) -> AfterValidator:
    return _rule(lambda v: v > bound, f"must be > {bound}")


def _ge(bound) -> AfterValidator:
    return _rule(lambda v: v >= bound, f"must be >= {bound}")


def _within(interval: str) -> AfterValidator:
    """``"(0, 1]"``: the value lies in this interval, brackets as in mathematics."""
    lo, hi = (float(x) for x in interval[1:-1].split(","))
    above = operator.gt if interval[0] == "(" else operator.ge
    below = operator.lt if interval[-1] == ")" else operator.le
    return _rule(lambda v: above(v, lo) and below(v, hi), f"must be in {interval}")


def _each(ok: Callable[[Any], bool], message: str) -> AfterValidator:
    return _rule(lambda values: all(ok(v) for v in values), message)


_NOT_EMPTY = _rule(len, "needs at least one value")
_UNIQUE = _rule(lambda v: len(set(v)) == len(v), "must be unique")

Int = Annotated[int, Strict()]  # 36.5, "36" and true are not integers
Float = Annotated[float, Strict()]  # an integer is one, as a float; true is not
Str = Annotated[str, Strict()]
Bool = Annotated[bool, Strict()]

Positive = Annotated[Float, _gt(0)]
NonNegative = Annotated[Float, _ge(0)]
Count = Annotated[Int, _ge(1)]
Natural = Annotated[Int, _ge(0)]
Seed = Natural
NonEmpty = Annotated[Str, _rule(bool, "must not be empty")]
Share = Annotated[Float, _within("[0, 1)")]

Shapes = Annotated[
    tuple[Str, ...],
    _rule(len, "needs at least one shape"),
    _rule(
        lambda v: set(v) <= set(SHAPES),
        lambda v: f"unknown shape {clip(next(s for s in v if s not in SHAPES))}; known: {SHAPES}",
    ),
]
Seeds = Annotated[
    tuple[Int, ...],
    _rule(lambda v: len(v) >= 2, "needs at least two seeds"),
    _each(lambda s: s >= 0, "seeds must be >= 0"),
    _UNIQUE,
]


def _increasing(item, smallest) -> Any:
    """A non-empty, strictly increasing tuple, the first value at least ``smallest``."""
    return Annotated[
        tuple[item, ...],
        _NOT_EMPTY,
        _each(lambda v: v >= smallest, f"values must be >= {smallest}"),
        _rule(lambda v: list(v) == sorted(set(v)), "must be strictly increasing"),
    ]


_section = dataclass(frozen=True, config=ConfigDict(extra="forbid", allow_inf_nan=False))
