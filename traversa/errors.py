"""The one kind of error a user sees: a problem with their input, said in one line.

Every module's own error (a bad params file, scene, dataset, point cloud or model file)
derives from :class:`TraversaError`, so the command line reports them all the same way,
with exit status 2, and never a traceback.

Every JSON and YAML file the tool reads goes through :func:`read_document`, which refuses
what a parser would accept but no file of ours holds: text that is not UTF-8, a key given
twice (the parsers keep the last one silently), nesting deeper than :data:`MAX_DEPTH`,
numbers of more than :data:`MAX_INT_DIGITS` digits, NaN, and YAML aliases (an alias bomb
is a few KB that expands to gigabytes).
"""

from __future__ import annotations

import json
import reprlib
from pathlib import Path

import yaml

#: No file of ours nests deeper than a handful of levels.
MAX_DEPTH = 64
#: Larger integers are no count, index or seed of ours (and Python refuses to print
#: integers of more than 4300 digits).
MAX_INT_DIGITS = 30
#: A float's text: repr never needs more than 24 characters.
MAX_FLOAT_CHARS = 100
#: Larger documents are no params, scene, model or meta file of ours.
MAX_DOCUMENT_BYTES = 64 * 2**20
#: Characters of a user's value that an error message echoes.
MAX_ECHO = 80

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxdict, _REPR.maxlist, _REPR.maxtuple = 3, 4, 6, 6
_REPR.maxstring = _REPR.maxlong = _REPR.maxother = MAX_ECHO


class TraversaError(ValueError):
    """A problem with the given input, explained in one line that names it."""


def shorten(text: str, limit: int = MAX_ECHO) -> str:
    """``text`` on one line, cut to at most ``limit`` characters."""
    text = " ".join(text.splitlines())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def clip(value, limit: int = MAX_ECHO) -> str:
    """``repr(value)`` in at most ``limit`` characters, on one line: a message quotes what
    it refuses without printing a whole (maybe huge) value."""
    try:
        text = _REPR.repr(value)
    except (ValueError, RecursionError):  # an int too long to print, a structure too deep
        text = f"<{type(value).__name__}>"
    return shorten(text, limit)


class _Refused(Exception):
    """Raised inside a parser's hook; read_document turns it into the caller's error."""


def _int(text: str) -> int:
    if len(text.lstrip("+-")) > MAX_INT_DIGITS:
        raise _Refused(f"an integer of {len(text)} digits (at most {MAX_INT_DIGITS})")
    return int(text)


def _float(text: str) -> float:
    if len(text) > MAX_FLOAT_CHARS:
        raise _Refused(f"a number of {len(text)} characters (at most {MAX_FLOAT_CHARS})")
    return float(text)


def _constant(name: str):
    raise _Refused(f"{name} is not a number JSON allows")


def _unique_pairs(pairs: list) -> dict:
    out = {}
    for key, value in pairs:
        if key in out:
            raise _Refused(f"key {clip(key)} given twice")
        out[key] = value
    return out


def _check_depth(document) -> None:
    """Refuse containers nested deeper than MAX_DEPTH, without recursing."""
    stack = [(document, 1)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, dict | list):
            if depth > MAX_DEPTH:
                raise _Refused(f"nested deeper than {MAX_DEPTH} levels")
            children = value.values() if isinstance(value, dict) else value
            stack.extend((child, depth + 1) for child in children)


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader without aliases, duplicate keys, deep nesting or huge numbers."""

    _depth = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise _Refused(
                f"a YAML alias (*{shorten(event.anchor, 20)}) at line {event.start_mark.line + 1}"
            )
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _Refused(f"nested deeper than {MAX_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:  # an unhashable key: the base class refuses it
                continue
            if duplicate:
                line = key_node.start_mark.line + 1
                raise _Refused(f"key {clip(key)} given twice (line {line})")
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node):
        digits = sum(c.isalnum() for c in node.value)
        if digits > MAX_INT_DIGITS:
            raise _Refused(f"an integer of {digits} digits (at most {MAX_INT_DIGITS})")
        return super().construct_yaml_int(node)

    def construct_yaml_float(self, node):
        if len(node.value) > MAX_FLOAT_CHARS:
            raise _Refused(f"a number of {len(node.value)} characters (at most {MAX_FLOAT_CHARS})")
        return super().construct_yaml_float(node)


_StrictLoader.add_constructor("tag:yaml.org,2002:int", _StrictLoader.construct_yaml_int)
_StrictLoader.add_constructor("tag:yaml.org,2002:float", _StrictLoader.construct_yaml_float)
_StrictLoader.add_constructor("tag:yaml.org,2002:map", _StrictLoader.construct_yaml_map)


def _parse(text: str, syntax: str):
    if syntax == "yaml":
        return yaml.load(text, Loader=_StrictLoader)  # SafeLoader, stricter
    document = json.loads(
        text,
        object_pairs_hook=_unique_pairs,
        parse_int=_int,
        parse_float=_float,
        parse_constant=_constant,
    )
    _check_depth(document)
    return document


def read_document(
    path: str | Path, error: type[TraversaError], syntax: str = "json", hint: str = ""
):
    """What a JSON (``syntax="json"``) or YAML (``"yaml"``) file holds; a file that cannot
    be read, decoded or parsed, or that holds what no file of ours does (see the module),
    is one line of ``error`` naming it (``hint``, if any, says what to do when it cannot be
    read), so every reader of the project's files fails the same way."""
    path = Path(path)
    kind = "YAML" if syntax == "yaml" else "JSON"
    try:
        if path.stat().st_size > MAX_DOCUMENT_BYTES:
            raise error(
                f"{path}: larger than {MAX_DOCUMENT_BYTES // 2**20} MB; not a {kind} file of ours"
            )
        data = path.read_bytes()
    except OSError as exc:
        raise error(f"{path}: cannot read ({exc.strerror or exc}){hint}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(
            f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})"
        ) from None
    try:
        return _parse(text, syntax)
    except _Refused as exc:
        raise error(f"{path}: not a {kind} file of ours: {exc}") from None
    except RecursionError:
        raise error(f"{path}: not a {kind} file of ours: nested too deep") from None
    except yaml.YAMLError as exc:
        raise error(f"{path}: not valid YAML ({shorten(str(exc).splitlines()[0], 120)})") from None
    except json.JSONDecodeError as exc:
        raise error(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    except ValueError as exc:  # e.g. a YAML timestamp or number the constructor refuses
        raise error(f"{path}: not valid {kind} ({shorten(str(exc), 120)})") from None
