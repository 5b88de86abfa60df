"""The counted economy: rays, pixels and grids against the full image's, and the scan rows
a pitching scanner could skip, on hand-made relevance masks."""

from types import SimpleNamespace

import numpy as np
import pandas as pd

from traversa.experiments import economy_counts

COLS, ROWS = 10, 8


def perception(rows_cols, grids):
    pixels = np.array([r * COLS + c for r, c in rows_cols], dtype=np.intp)
    return SimpleNamespace(
        pixels=pixels,
        n_pixels=len(pixels),
        n_rays=4 * len(pixels),
        n_grids=grids,
        full_rays=4 * ROWS * COLS,
        full_grids=20,
    )


def hand_made():
    """Action a reads rows 0 and 1 (3 pixels), b rows 1 and 5 (2 pixels) of an 8 x 10 scan
    cast at supersample 2."""
    return SimpleNamespace(
        scanner_params=SimpleNamespace(rows=ROWS, cols=COLS, supersample=2),
        perceptions={
            "a": perception([(0, 0), (0, 9), (1, 3)], 2),
            "b": perception([(1, 4), (5, 5)], 4),
        },
    )


def test_rows_skipped_hold_no_pixel_of_the_requests():
    controller = hand_made()
    rows = economy_counts.action_rows(controller)
    assert rows["a"].tolist() == [0, 1] and rows["b"].tolist() == [1, 5]
    both = economy_counts.rows_of_request_sets(rows, [("a",), ("a", "b"), ()])
    assert both.tolist() == [2, 3, 0]


def test_counted_savings_per_request_and_per_decision():
    controller = hand_made()
    # Two decisions: a alone (3 pixels, 2 grids), then a and b (5 pixels, 6 grids).
    steps = pd.DataFrame({"rays": [12, 20], "grids": [2, 6], "requested": [("a",), ("a", "b")]})
    e = economy_counts.deterministic_economy(controller, [steps])
    assert e["per_request"] == {
        "ray_saving": round(1 - 2.5 / 80, 4),
        "pixel_saving": round(1 - 2.5 / 80, 4),
        "grid_saving": round(1 - 3 / 20, 4),
    }
    assert e["per_decision"] == {
        "ray_saving": round(1 - 16 / 320, 4),
        "pixel_saving": round(1 - 4 / 80, 4),
        "grid_saving": round(1 - 4 / 20, 4),
    }
    rows = e["scan_rows"]
    assert rows["per_action"] == {"a": 2, "b": 2} and rows["full"] == 8
    assert rows["per_request_saving"] == round(1 - 2 / 8, 4)
    assert rows["per_decision_saving"] == round(1 - 2.5 / 8, 4)  # 2 rows, then 3
    assert e["decisions"] == 2
