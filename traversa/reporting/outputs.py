"""Where the notebooks' results go: the project's root (found from any folder), and
JSON written atomically."""

from __future__ import annotations

import json
from pathlib import Path

from traversa.storage.atomic import atomic_write


def project_root(start: str | Path | None = None) -> Path:
    """The folder holding ``dvc.yaml``, searched upward from ``start`` (default: cwd), so
    a notebook runs the same from JupyterLab (in notebooks/) and from papermill (at root)."""
    here = Path(start or Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / "dvc.yaml").exists():
            return folder
    return here


def write_json(data, path: str | Path) -> None:
    """Write ``data`` as indented JSON, atomically (a temp file, then a rename)."""
    atomic_write(path, lambda tmp: tmp.write_text(json.dumps(data, indent=2) + "\n"))
