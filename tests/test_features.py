"""Features of synthetic range images with known geometry: planes land in their normal's
bins, distances are the grid's, names and index map point at the right numbers, and a
subset of grids equals the full computation bit for bit."""

import numpy as np
import pytest

from traversa import features
from traversa.config import FeatureParams, ScannerParams
from traversa.scanner import ray_directions

SP = ScannerParams()
FP = FeatureParams()
TABLE = features.feature_index_table(SP, FP)
LAYOUT = features.feature_layout(SP, FP)


def plane_image(phi_deg: float, theta_deg: float, distance_m: float) -> np.ndarray:
    """Range image of an infinite plane whose normal (toward the scanner) has latitude
    phi and whose face is seen head-on from azimuth theta, ``distance_m`` away."""
    phi, theta = np.radians(phi_deg), np.radians(theta_deg)
    normal = np.array([-np.cos(phi) * np.cos(theta), -np.cos(phi) * np.sin(theta), np.sin(phi)])
    facing = ray_directions(SP) @ normal
    with np.errstate(divide="ignore"):
        ranges = np.where(facing < 0, -distance_m / facing, np.inf)
    return np.minimum(ranges, SP.max_range_m).astype(np.float32)


def slots(kind: str) -> np.ndarray:
    """Positions of a kind within a grid's features, looked up in the index table."""
    grid0 = TABLE[TABLE["grid"] == 0]
    return grid0.loc[grid0["kind"] == kind, "feature"].to_numpy()


def slot(kind: str, bin_centre_deg: float) -> int:
    """Position within a grid's features of the bin centred on ``bin_centre_deg``."""
    grid0 = TABLE[TABLE["grid"] == 0]
    rows = (grid0["kind"] == kind) & np.isclose(grid0["bin_centre_deg"], bin_centre_deg)
    (position,) = grid0.loc[rows, "feature"]
    return position


def per_grid(vector: np.ndarray) -> np.ndarray:
    return vector.reshape(LAYOUT.n_grids, LAYOUT.per_grid)


def by_grid(pixels: np.ndarray) -> np.ndarray:
    """(rows, cols) pixel values to (grids, grid pixels), grids row-major."""
    g = LAYOUT.grid_px
    blocks = pixels.reshape(LAYOUT.grid_rows, g, LAYOUT.grid_cols, g).swapaxes(1, 2)
    return blocks.reshape(LAYOUT.n_grids, g * g)


def covered_grids(image: np.ndarray) -> np.ndarray:
    """Grids whose pixels and their four neighbours (inside the image) all hit."""
    hit = np.pad(image < SP.max_range_m, 1, constant_values=True)
    near = hit[1:-1, 1:-1] & hit[:-2, 1:-1] & hit[2:, 1:-1] & hit[1:-1, :-2] & hit[1:-1, 2:]
    return np.flatnonzero(by_grid(near).all(axis=1))


def share_with_normals() -> np.ndarray:
    """Per grid, the share of pixels off the image's border: those that can have a normal."""
    inside = np.zeros((SP.rows, SP.cols))
    inside[1:-1, 1:-1] = 1
    return by_grid(inside).mean(axis=1).astype(np.float32)


def test_layout_is_the_papers_35100_features():
    vector = features.compute_features(np.full((360, 360), 2.0), SP, FP)
    assert vector.shape == (35100,) and vector.dtype == np.float32
    assert len(features.feature_names(SP, FP)) == 35100
    assert len(TABLE) == 35100
    assert (TABLE["feature"] == np.arange(35100)).all()
    per_grid = TABLE[TABLE["grid"] == 0]["kind"].value_counts()
    assert per_grid.to_dict() == {"phi": 18, "theta": 18, "min": 1, "max": 1, "mean": 1}


@pytest.mark.parametrize(
    "phi_deg, theta_deg",
    [(0, 0), (30, 40), (-20, -60), (60, -120), (0, 80), (90, 0)],
)
def test_plane_normals_land_in_their_bins(phi_deg, theta_deg):
    image = plane_image(phi_deg, theta_deg, distance_m=1.0)
    grids = covered_grids(image)
    assert len(grids) >= 10, "the plane should fill some grids"
    values = per_grid(features.compute_features(image, SP, FP))[grids]
    expected = share_with_normals()[grids]
    np.testing.assert_array_equal(values[:, slot("phi", phi_deg)], expected)
    np.testing.assert_array_equal(values[:, slots("phi")].sum(axis=1), expected)
    if phi_deg == 90:
        # The floor's normal is vertical: no longitude, its theta histogram stays empty.
        np.testing.assert_array_equal(values[:, slots("theta")], 0.0)
    else:
        np.testing.assert_array_equal(values[:, slot("theta", theta_deg)], expected)
        np.testing.assert_array_equal(values[:, slots("theta")].sum(axis=1), expected)


def test_distances_of_a_grid():
    image = np.full((360, 360), 2.0)
    g = LAYOUT.grid_px
    row, col = 3, 17
    block = np.linspace(0.5, 1.5, g * g).reshape(g, g)
    image[row * g : (row + 1) * g, col * g : (col + 1) * g] = block
    vector = features.compute_features(image, SP, FP)
    distances = TABLE["kind"].isin(["min", "max", "mean"])
    elsewhere = distances & ~((TABLE["grid_row"] == row) & (TABLE["grid_col"] == col))
    np.testing.assert_array_equal(vector[TABLE.loc[elsewhere, "feature"]], np.float32(2.0))
    ours = TABLE[distances & (TABLE["grid"] == row * LAYOUT.grid_cols + col)]
    assert ours["name"].tolist() == ["r03c17_min", "r03c17_max", "r03c17_mean"]
    np.testing.assert_allclose(vector[ours["feature"]], [0.5, 1.5, 1.0], rtol=1e-6)


def test_misses_count_as_max_range_and_have_no_normals():
    image = np.full((360, 360), SP.max_range_m, dtype=np.float32)
    vector = features.compute_features(image, SP, FP)
    values = per_grid(vector)
    np.testing.assert_array_equal(values[:, slots("min")], SP.max_range_m)
    np.testing.assert_array_equal(values[:, 3:], 0.0)


def test_changing_one_grid_changes_only_its_distances_and_nearby_normals():
    rng = np.random.default_rng(1)
    image = plane_image(90, 0, 0.42) * (1 + 0.002 * rng.standard_normal((360, 360)))
    image = np.minimum(image, SP.max_range_m)
    before = features.compute_features(image, SP, FP)
    g, row, col = LAYOUT.grid_px, 25, 4
    image[row * g : (row + 1) * g, col * g : (col + 1) * g] *= 0.5
    changed = TABLE.loc[before != features.compute_features(image, SP, FP)]
    assert set(changed["grid_row"] - row) <= {-1, 0, 1}
    assert set(changed["grid_col"] - col) <= {-1, 0, 1}
    kinds = changed.loc[changed["kind"].isin(["min", "max", "mean"]), "name"]
    assert kinds.tolist() == ["r25c04_min", "r25c04_max", "r25c04_mean"]


def cluttered_image(seed: int) -> np.ndarray:
    """Floor with range noise, boxes of random depths, and misses, touching the borders."""
    rng = np.random.default_rng(seed)
    image = plane_image(90, 0, 0.42) * (1 + 0.01 * rng.standard_normal((360, 360)))
    for _ in range(25):
        r, c = rng.integers(0, 360, size=2)
        h, w = rng.integers(3, 60, size=2)
        image[r : r + h, c : c + w] = (
            rng.uniform(0.3, 3.0) + 0.05 * rng.random((h, w))[: 360 - r, : 360 - c]
        )
    image[rng.random((360, 360)) < 0.01] = SP.max_range_m
    return np.clip(image, 0, SP.max_range_m).astype(np.float32)


def test_subset_of_grids_equals_full_bit_for_bit():
    image = cluttered_image(7)
    full = features.compute_features(image, SP, FP)
    rng = np.random.default_rng(3)
    grids = np.concatenate(
        [[0, 29, 870, 899, 30, 59, 435, 435], rng.choice(900, 60, replace=False)]
    )
    subset = features.compute_features(image, SP, FP, grids=grids)
    wanted = features.feature_indices_of_grids(grids, SP, FP)
    assert subset.dtype == np.float32
    np.testing.assert_array_equal(subset, full[wanted])
    np.testing.assert_array_equal(features.grids_of_features(wanted, SP, FP), np.repeat(grids, 39))
    assert len(features.compute_features(image, SP, FP, grids=[])) == 0


def test_subset_reads_only_its_grids_and_their_ring():
    image = cluttered_image(8)
    grids = np.array([0, 31, 62, 450, 899])
    kept = np.full(image.size, SP.max_range_m, dtype=np.float32)
    pixels = features.pixels_for_grids(grids, SP, FP)
    kept[pixels] = image.ravel()[pixels]
    np.testing.assert_array_equal(
        features.compute_features(kept.reshape(image.shape), SP, FP, grids=grids),
        features.compute_features(image, SP, FP, grids=grids),
    )


def test_a_subset_checks_the_pixels_it_reads_and_only_those():
    """A NaN where no requested grid looks is no concern of theirs; one in a grid's ring
    is refused with the count, as for a full image; and a second call (the cached
    windows) gives the same features."""
    image = cluttered_image(9)
    grids = np.array([0, 450])
    reference = features.compute_features(image, SP, FP, grids=grids)
    far = image.copy()
    far[200, 200] = np.nan  # grid 16 * 30 + 16 = 496: not asked
    np.testing.assert_array_equal(features.compute_features(far, SP, FP, grids=grids), reference)
    ring = image.copy()
    ring[12, 5] = np.nan  # just below grid 0: in its one-pixel ring
    with pytest.raises(ValueError, match="range image has 1 NaN pixels"):
        features.compute_features(ring, SP, FP, grids=grids)
    with pytest.raises(ValueError, match="range image has shape"):
        features.compute_features(image[:-1], SP, FP, grids=grids)
    np.testing.assert_array_equal(features.compute_features(image, SP, FP, grids=grids), reference)


def test_names_agree_with_the_vector():
    names = features.feature_names(SP, FP)
    idx = features.feature_indices_of_grids([3 * 30 + 17], SP, FP)
    assert all(names[i].startswith("r03c17_") for i in idx)
    assert names[idx[3 + 8]] == "r03c17_phi08"
    assert names[idx[3 + 18 + 9]] == "r03c17_theta09"
    assert TABLE.loc[idx[3 + 8], "bin_centre_deg"] == 0.0


@pytest.mark.parametrize(
    "image, message",
    [
        (np.full((100, 100), 1.0), r"range image has shape \(100, 100\), expected \(360, 360\)"),
        (
            np.where(np.arange(360 * 360).reshape(360, 360) < 3, np.nan, 1.0),
            "range image has 3 NaN pixels",
        ),
        (np.where(np.eye(360) > 0, np.inf, 1.0), "range image has 360 infinite pixels"),
        (np.where(np.eye(360) > 0, -1.0, 1.0), "range image has 360 negative pixels"),
        (np.full((360, 360), 9.0), "beyond max_range_m=4.0"),
    ],
)
def test_bad_range_images_are_refused(image, message):
    with pytest.raises(ValueError, match=message):
        features.compute_features(image, SP, FP)


@pytest.mark.parametrize(
    "grids, message",
    [
        ([900], "grid index 900 is out of range"),
        ([-1], "grid index -1"),
        ([1.5], "must be integers"),
    ],
)
def test_bad_grids_are_refused(grids, message):
    with pytest.raises(ValueError, match=message):
        features.compute_features(np.full((360, 360), 1.0), SP, FP, grids=grids)


def test_grid_size_must_divide_the_image():
    with pytest.raises(ValueError, match="grid_px=7 does not divide"):
        features.compute_features(np.ones((360, 360)), SP, FeatureParams(grid_px=7))
