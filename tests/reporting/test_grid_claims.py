"""Notebook 03's two measured claims: components and spread of hand-made masks, and phi
against theta on a hand-made selection."""

import numpy as np
import pandas as pd

from traversa.reporting import grid_claims


def mask(*cells, shape=(6, 6)):
    m = np.zeros(shape, dtype=bool)
    for r, c in cells:
        m[r, c] = True
    return m


def test_a_diagonal_pair_is_two_components_by_edges_and_one_by_corners():
    diagonal = grid_claims.mask_compactness(mask((0, 0), (1, 1)))
    assert diagonal["components"] == {"four_connected": 2, "eight_connected": 1}
    apart = grid_claims.mask_compactness(mask((0, 0), (0, 1), (5, 5)))
    assert apart["components"] == {"four_connected": 2, "eight_connected": 2}
    assert apart["largest_component_share"] == round(2 / 3, 4)
    assert apart["bbox_fill"] == round(3 / 36, 4)


def test_a_square_blob_is_compact_and_scattered_grids_spread():
    block = grid_claims.mask_compactness(mask(*[(r, c) for r in range(2) for c in range(2)]))
    assert block["components"]["eight_connected"] == 1 and block["bbox_fill"] == 1.0
    # Four cells at distance sqrt(0.5) from their centre; a disc of area 4: sqrt(4 / 2 pi).
    assert block["spread_grids"] == round(np.sqrt(0.5), 3)
    assert block["spread_vs_disc"] == round(np.sqrt(0.5) / np.sqrt(4 / (2 * np.pi)), 3)
    corners = grid_claims.mask_compactness(mask((0, 0), (0, 5), (5, 0), (5, 5)))
    assert corners["components"]["four_connected"] == 4
    assert corners["spread_vs_disc"] > 3 * block["spread_vs_disc"]
    empty = grid_claims.mask_compactness(mask())
    assert empty["grids"] == 0 and empty["spread_grids"] is None
    both = grid_claims.compactness([mask((0, 0), (1, 1)), mask((0, 0))], ["a", "b"])
    assert both["mean_components"] == {"four_connected": 1.5, "eight_connected": 1.0}


def table(n_grids=3, bins=2):
    """A feature table like ``feature_index_table``'s: per grid min, max, mean, 2 phi, 2
    theta bins."""
    kinds = ["min", "max", "mean"] + ["phi"] * bins + ["theta"] * bins
    per_grid = len(kinds)
    return pd.DataFrame(
        {
            "grid": np.repeat(np.arange(n_grids), per_grid),
            "kind": kinds * n_grids,
        }
    )


def test_phi_against_theta_counts_only_grids_where_theta_exists():
    t = table()  # features 0-6 grid 0, 7-13 grid 1, 14-20 grid 2; theta at 5, 6 (+7 k)
    episodes = np.zeros((3, 21), dtype=np.float32)
    episodes[:, [3, 10, 17]] = 1.0  # every grid's first phi bin (the floor) is non-zero
    episodes[1, 12] = 0.5  # theta exists only in grid 1
    episodes[2, 0] = np.nan  # an unknown grid is no evidence
    non_zero = grid_claims.ever_non_zero(episodes, chunk=2)
    assert grid_claims.theta_grids(non_zero, t).tolist() == [False, True, False]
    # a: phi in grids 0 and 2 (theta never there) and one phi, one theta in grid 1.
    selected = [[3, 4, 17, 10, 12], [3]]
    p = grid_claims.phi_theta(selected, ["a", "b"], t, non_zero)
    assert p["grids_with_theta"] == 1 and p["grids"] == 3
    assert p["per_action"]["a"]["phi_share_raw"] == 0.8
    assert p["per_action"]["a"]["phi_share_where_theta_exists"] == 0.5
    assert p["per_action"]["b"]["phi_share_where_theta_exists"] is None
    assert p["selected"]["raw"] == {"phi": 5, "theta": 1}
    assert p["selected"]["where_theta_exists"] == {"phi": 1, "theta": 1}
    assert p["phi_share_raw"] == round(5 / 6, 4)
    # In grid 1, features ever non-zero: phi bin 10, theta bin 12: a blind pick gives 0.5.
    assert p["blind_phi_share_where_theta_exists"] == 0.5
    view = grid_claims.phi_theta_view(p)
    assert view.loc["all actions", "phi share where theta exists %"] == 50.0
    sentence = grid_claims.grid_claims_sentence(
        grid_claims.compactness([mask((0, 0)), mask((0, 0), (2, 2))], ["a", "b"]), p
    )
    assert "Theta exists in 1 of 3 grids" in sentence and "50.0%" in sentence
    assert "1 of 2 actions' grids are one 8-connected blob" in sentence
