"""The perceptual economy counted, not timed: the rays, pixels and grids a learned
controller reads against the full perception's, and the scan rows a pitching scanner
could skip, per request and per decision. Counts are the same bits on any machine, so
they carry the economy's claim; the timed shares (``wandering.economy_report``) stand
beside them.

A pitching scanner (the paper's: a laser sweeping one row per pitch) can only skip whole
rows: a row it may skip holds no pixel that any requested action's features read.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from traversa.control.controller import Controller


def action_rows(controller: Controller) -> dict[str, np.ndarray]:
    """Per action of the controller, the sorted scan rows holding its pixels."""
    cols = controller.scanner_params.cols
    return {name: np.unique(p.pixels // cols) for name, p in controller.perceptions.items()}


def rows_of_request_sets(
    rows: dict[str, np.ndarray], requests: Iterable[Sequence[str]]
) -> np.ndarray:
    """Per set of requested actions (a decision's), the number of rows their pixels hold."""
    return np.array(
        [len(np.unique(np.concatenate([rows[a] for a in r]))) if len(r) else 0 for r in requests],
        dtype=np.int64,
    )


def _saving(used, full) -> float:
    return round(float(1.0 - np.mean(used) / full), 4) if len(used) else float("nan")


def deterministic_economy(controller: Controller, steps: Sequence) -> dict:
    """The counted economy of ``controller``'s models: ``per_request``, the mean over its
    actions of each action's rays, pixels and grids against the full image's, and
    ``per_decision``, the same over the decisions of ``steps`` (``WanderLog.steps`` of its
    runs; a pixel cast or a grid computed once per decision); ``scan_rows``, the share of
    the scan's rows holding no pixel the request (or the decision's requests) reads."""
    perceptions = list(controller.perceptions.values())
    first = perceptions[0]
    sp = controller.scanner_params
    s2 = sp.supersample**2
    full_pixels = sp.rows * sp.cols
    rows = action_rows(controller)
    per_request = {
        "ray_saving": _saving([p.n_rays for p in perceptions], first.full_rays),
        "pixel_saving": _saving([p.n_pixels for p in perceptions], full_pixels),
        "grid_saving": _saving([p.n_grids for p in perceptions], first.full_grids),
    }
    rays = np.concatenate([s["rays"].to_numpy() for s in steps]) if steps else np.zeros(0)
    grids = np.concatenate([s["grids"].to_numpy() for s in steps]) if steps else np.zeros(0)
    requests = [r for s in steps for r in s["requested"]]
    per_decision = {
        "ray_saving": _saving(rays, first.full_rays),
        "pixel_saving": _saving(rays / s2, full_pixels),
        "grid_saving": _saving(grids, first.full_grids),
    }
    return {
        "per_request": per_request,
        "per_decision": per_decision,
        "scan_rows": {
            "full": int(sp.rows),
            "per_action": {a: int(len(r)) for a, r in rows.items()},
            "per_request_saving": _saving([len(r) for r in rows.values()], sp.rows),
            "per_decision_saving": _saving(rows_of_request_sets(rows, requests), sp.rows),
        },
        "decisions": len(requests),
        "counting": "savings are 1 - mean used / full: per request over the actions, per "
        "decision over the decisions of the runs; rays = pixels x supersample^2; a scan row "
        "can be skipped when it holds no pixel a requested action's features read",
    }
