"""The one kind of error a user sees: a problem with their input, said in one line.

Every module's own error (a bad params file, scene, dataset, point cloud or model file)
derives from :class:`TraversaError`, so the command line reports them all the same way,
with exit status 2, and never a traceback.
"""

from __future__ import annotations

import json
from pathlib import Path

import yaml


class TraversaError(ValueError):
    """A problem with the given input, explained in one line that names it."""


def read_document(
    path: str | Path, error: type[TraversaError], syntax: str = "json", hint: str = ""
):
    """What a JSON (``syntax="json"``) or YAML (``"yaml"``) file holds; a file that cannot
    be read or parsed is one line of ``error`` naming it (``hint``, if any, says what to do
    when it cannot be read), so every reader of the project's files fails the same way."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise error(f"{path}: cannot read ({exc.strerror}){hint}") from None
    if syntax == "yaml":
        try:
            return yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise error(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise error(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
