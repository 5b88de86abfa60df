"""Features of synthetic range images with known geometry: planes land in their normal's
bins, distances are the grid's, names and index map point at the right numbers, and a
subset of grids equals the full computation bit for bit."""

import dataclasses

import numpy as np
import pytest

from tests import helpers_features
from tests.conftest import committed_params
from traversa.config import FeatureParams
from traversa.perception import features
from traversa.perception.scanner import pixels_of_grids, ray_directions

SP = committed_params().scanner
FP = committed_params().features
CENTRAL = dataclasses.replace(FP, normals="central")
ESTIMATORS = pytest.mark.parametrize("fp", [FP, CENTRAL], ids=["plane", "central"])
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


def noisy_plane(phi_deg: float, theta_deg: float, distance_m: float, seed: int):
    """(the plane's unit normal toward the scanner, its range image with 1 cm of range
    noise on the hit pixels)."""
    phi, theta = np.radians(phi_deg), np.radians(theta_deg)
    truth = np.array([-np.cos(phi) * np.cos(theta), -np.cos(phi) * np.sin(theta), np.sin(phi)])
    image = plane_image(phi_deg, theta_deg, distance_m)
    hit = image < SP.max_range_m
    rng = np.random.default_rng(seed)
    noisy = np.where(hit, image + 0.01 * rng.standard_normal(image.shape), image)
    return truth, np.clip(noisy, 0, SP.max_range_m).astype(np.float32)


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


def covered_grids(image: np.ndarray, fp: FeatureParams = CENTRAL) -> np.ndarray:
    """Grids whose pixels and their neighbours (inside the image) all hit: the four
    neighbours the central differences read, or the 3 x 3 box of the smallest plane."""
    hit = np.pad(image < SP.max_range_m, 1, constant_values=True)
    near = hit[1:-1, 1:-1] & hit[:-2, 1:-1] & hit[2:, 1:-1] & hit[1:-1, :-2] & hit[1:-1, 2:]
    if fp.normals == "plane":
        near &= hit[:-2, :-2] & hit[:-2, 2:] & hit[2:, :-2] & hit[2:, 2:]
    return np.flatnonzero(by_grid(near).all(axis=1))


def share_with_normals() -> np.ndarray:
    """Per grid, the share of pixels off the image's border: those that can have a normal."""
    inside = np.zeros((SP.rows, SP.cols))
    inside[1:-1, 1:-1] = 1
    return by_grid(inside).mean(axis=1).astype(np.float32)


def test_layout_is_the_papers_35100_features():
    vector = features.compute_features(np.full((360, 360), 2.0), SP, FP)
    assert vector.shape == (35100,) and vector.dtype == np.float32
    assert len(helpers_features.feature_names(SP, FP)) == 35100
    assert len(TABLE) == 35100
    assert (TABLE["feature"] == np.arange(35100)).all()
    per_grid = TABLE[TABLE["grid"] == 0]["kind"].value_counts()
    assert per_grid.to_dict() == {"phi": 18, "theta": 18, "min": 1, "max": 1, "mean": 1}


@pytest.mark.parametrize(
    "phi_deg, theta_deg",
    [(0, 0), (30, 40), (-20, -60), (60, -120), (0, 80), (90, 0)],
)
@ESTIMATORS
def test_plane_normals_land_in_their_bins(phi_deg, theta_deg, fp):
    image = plane_image(phi_deg, theta_deg, distance_m=1.0)
    grids = covered_grids(image, fp)
    assert len(grids) >= 10, "the plane should fill some grids"
    values = per_grid(features.compute_features(image, SP, fp))[grids]
    expected = share_with_normals()[grids]
    found = values[:, slots("phi")].sum(axis=1)
    # Every normal in its bin; the plane fit has none where a plane seen at grazing
    # incidence steps by more than depth_jump between neighbours (a jump, for all it knows).
    np.testing.assert_array_equal(values[:, slot("phi", phi_deg)], found)
    if fp.normals == "central":
        np.testing.assert_array_equal(found, expected)
    else:
        assert (found <= expected).all() and np.mean(found == expected) > 0.9
    if phi_deg == 90:
        # The floor's normal is vertical: no longitude, its theta histogram stays empty.
        np.testing.assert_array_equal(values[:, slots("theta")], 0.0)
    else:
        np.testing.assert_array_equal(values[:, slot("theta", theta_deg)], found)
        np.testing.assert_array_equal(values[:, slots("theta")].sum(axis=1), found)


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


@ESTIMATORS
def test_changing_one_grid_changes_only_its_distances_and_nearby_normals(fp):
    """A grid's normals read at most ``normal_halo_px`` < grid_px pixels beyond it."""
    assert features.normal_halo_px(fp) < LAYOUT.grid_px
    rng = np.random.default_rng(1)
    image = plane_image(90, 0, 0.42) * (1 + 0.002 * rng.standard_normal((360, 360)))
    image = np.minimum(image, SP.max_range_m)
    before = features.compute_features(image, SP, fp)
    g, row, col = LAYOUT.grid_px, 25, 4
    image[row * g : (row + 1) * g, col * g : (col + 1) * g] *= 0.5
    changed = TABLE.loc[before != features.compute_features(image, SP, fp)]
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


@ESTIMATORS
@pytest.mark.parametrize("seed", [7, 17])
def test_subset_of_grids_equals_full_bit_for_bit(fp, seed):
    image = cluttered_image(seed)
    full = features.compute_features(image, SP, fp)
    rng = np.random.default_rng(seed)
    grids = np.concatenate(
        [[0, 29, 870, 899, 30, 59, 435, 435], rng.choice(900, 60, replace=False)]
    )
    subset = features.compute_features(image, SP, fp, grids=grids)
    wanted = features.feature_indices_of_grids(grids, SP, fp)
    assert subset.dtype == np.float32
    np.testing.assert_array_equal(subset, full[wanted])
    np.testing.assert_array_equal(features.grids_of_features(wanted, SP, fp), np.repeat(grids, 39))
    assert len(features.compute_features(image, SP, fp, grids=[])) == 0


@ESTIMATORS
def test_subset_reads_only_its_grids_and_their_ring(fp):
    image = cluttered_image(8)
    grids = np.array([0, 31, 62, 450, 899])
    kept = np.full(image.size, SP.max_range_m, dtype=np.float32)
    pixels = features.pixels_for_grids(grids, SP, fp)
    halo = features.normal_halo_px(fp)
    assert len(features.pixels_for_grids([31], SP, fp)) == (LAYOUT.grid_px + 2 * halo) ** 2
    kept[pixels] = image.ravel()[pixels]
    np.testing.assert_array_equal(
        features.compute_features(kept.reshape(image.shape), SP, fp, grids=grids),
        features.compute_features(image, SP, fp, grids=grids),
    )


def _angular_error_deg(image, truth, fp) -> np.ndarray:
    """Per pixel with a normal and a hit, the angle between its normal and ``truth``."""
    normals = helpers_features.normal_vectors(image, SP, fp)
    ok = ~np.isnan(normals[..., 0])
    return np.degrees(np.arccos(np.clip(np.abs(normals[ok] @ truth), 0.0, 1.0)))


@pytest.mark.parametrize(
    "phi_deg, theta_deg, distance_m",
    [(90, 0, 0.42), (0, 0, 0.5), (0, 0, 1.0), (30, -40, 1.0), (60, 20, 0.8), (0, 60, 1.5)],
)
def test_noisy_plane_normals_of_the_plane_fit_stay_near_the_truth(phi_deg, theta_deg, distance_m):
    """1 cm of range noise on a plane: the plane fit's normals stay within a few degrees,
    the central differences' scatter over tens of degrees (the sim-to-real failure)."""
    truth, noisy = noisy_plane(phi_deg, theta_deg, distance_m, seed=0)
    plane = _angular_error_deg(noisy, truth, FP)
    central = _angular_error_deg(noisy, truth, CENTRAL)
    assert len(plane) > 0.9 * len(central)
    assert np.median(plane) < 8.0 and np.percentile(plane, 80) < 15.0
    assert np.median(central) > 15.0
    assert np.median(plane) < np.median(central) / 3


def test_noiseless_plane_normals_are_exact_to_a_fraction_of_a_degree():
    """The 10 um rounding of the plane sums costs nothing a 10-degree bin would notice."""
    for phi_deg, theta_deg, distance_m in [(90, 0, 0.42), (0, 30, 2.0), (45, -60, 1.0)]:
        phi, theta = np.radians(phi_deg), np.radians(theta_deg)
        truth = np.array([-np.cos(phi) * np.cos(theta), -np.cos(phi) * np.sin(theta), np.sin(phi)])
        error = _angular_error_deg(plane_image(phi_deg, theta_deg, distance_m), truth, FP)
        assert np.percentile(error, 99) < 1.0


def test_no_plane_normal_across_a_depth_edge():
    """A tilted patch a metre nearer than a wall 2.5 m away: every plane-fit normal is its
    own surface's (no window mixes the two) and the pixels on the jump have none; the
    central differences, which keep normals across edges, give the silhouette normals
    of neither surface."""
    wall, wall_normal = plane_image(0, 0, 2.5), np.array([-1.0, 0.0, 0.0])
    patch = plane_image(40, 20, 1.0)
    phi, theta = np.radians(40), np.radians(20)
    patch_normal = np.array(
        [-np.cos(phi) * np.cos(theta), -np.cos(phi) * np.sin(theta), np.sin(phi)]
    )
    inside = np.zeros(wall.shape, dtype=bool)
    inside[120:220, 140:260] = True
    inside &= patch < 1.5
    assert inside.sum() > 3000
    image = np.where(inside, patch, wall).astype(np.float32)
    own = np.where(inside[..., None], patch_normal, wall_normal)
    padded = np.pad(inside, 1, mode="edge")
    on_jump = np.zeros_like(inside)
    for shifted in (padded[:-2, 1:-1], padded[2:, 1:-1], padded[1:-1, :-2], padded[1:-1, 2:]):
        on_jump |= shifted != inside
    for fp in (FP, CENTRAL):
        normals = helpers_features.normal_vectors(image, SP, fp)
        ok = ~np.isnan(normals[..., 0])
        error = np.degrees(np.arccos(np.clip(np.abs((normals * own).sum(-1)), 0, 1)))
        if fp.normals == "central":
            assert error[ok & on_jump].max() > 20.0
        else:
            assert error[ok].max() < 1.0
            assert not ok[on_jump].any()
            assert ok[inside & ~on_jump].mean() > 0.9


def test_the_subset_masks_are_the_pixels_the_scan_casts():
    """The plane subset reads exactly ``pixels_for_grids``: the pixels a decision casts."""
    rng = np.random.default_rng(2)
    halo = features.normal_halo_px(FP)
    for grids in ([0], [899], [31, 32, 33], rng.choice(900, 40, replace=False)):
        index = np.asarray(grids)
        wanted, read = features._grid_masks(index, LAYOUT, halo)
        np.testing.assert_array_equal(
            np.flatnonzero(read), features.pixels_for_grids(index, SP, FP)
        )
        np.testing.assert_array_equal(
            np.flatnonzero(wanted), pixels_of_grids(index, SP, LAYOUT.grid_px)
        )


def _with_unknown(image: np.ndarray, share: float, seed: int) -> np.ndarray:
    """``image`` with ``share`` of its hit pixels unknown (NaN), at random."""
    rng = np.random.default_rng(seed)
    out = image.astype(np.float32).copy()
    out[(rng.random(image.shape) < share) & (image < SP.max_range_m)] = np.nan
    return out


@pytest.mark.parametrize("share", [0.02, 0.05])
@pytest.mark.parametrize(
    "phi_deg, theta_deg, distance_m", [(90, 0, 0.42), (0, 0, 1.0), (30, -40, 1.0), (0, 60, 1.5)]
)
def test_unknown_pixels_cost_the_plane_normals_little(share, phi_deg, theta_deg, distance_m):
    """A noisy plane with 2% or 5% of its pixels unknown: the plane fit over the known
    pixels keeps the normals' angular error within 1.5x the clean plane's, and nearly
    every known pixel keeps a normal (a lost echo is no depth jump)."""
    truth, noisy = noisy_plane(phi_deg, theta_deg, distance_m, seed=3)
    clean = _angular_error_deg(noisy, truth, FP)
    holed = _with_unknown(noisy, share, 4)
    error = _angular_error_deg(holed, truth, FP)
    assert len(error) > 0.95 * (1 - share) * len(clean)
    assert np.median(error) <= 1.5 * np.median(clean)
    assert np.percentile(error, 90) <= 1.5 * np.percentile(clean, 90)


def test_a_lost_echo_read_as_a_miss_takes_normals_an_unknown_one_does_not():
    """The mechanism of the lost-echo failure: a miss shrinks every window around it and
    takes the normals of the pixels beside it, an unknown pixel only its own."""
    image = plane_image(90, 0, 0.42)
    lost = np.random.default_rng(5).random(image.shape) < 0.02
    as_miss = np.where(lost & (image < SP.max_range_m), SP.max_range_m, image)
    as_unknown = np.where(lost & (image < SP.max_range_m), np.nan, image)
    with_normal = [
        int((~np.isnan(helpers_features.normal_vectors(im, SP, FP)[..., 0])).sum())
        for im in (image, as_miss.astype(np.float32), as_unknown.astype(np.float32))
    ]
    assert with_normal[1] < 0.9 * with_normal[0]
    assert with_normal[2] > 0.97 * with_normal[0]


def test_unknown_pixels_are_left_out_of_a_grids_features():
    """Distances and shares over the known pixels; a grid with too few known is NaN."""
    image = plane_image(0, 0, 1.0).astype(np.float32)
    g = LAYOUT.grid_px
    holed = image.copy()
    # Grid (10, 15): its left half unknown; grid (10, 16): all but 3 pixels unknown.
    holed[10 * g : 11 * g, 15 * g : 15 * g + g // 2] = np.nan
    holed[10 * g : 11 * g, 16 * g : 17 * g] = np.nan
    holed[10 * g, 16 * g : 16 * g + 3] = image[10 * g, 16 * g : 16 * g + 3]
    full = per_grid(features.compute_features(image, SP, FP))
    out = per_grid(features.compute_features(holed, SP, FP))
    half, few = 10 * LAYOUT.grid_cols + 15, 10 * LAYOUT.grid_cols + 16
    known = image[10 * g : 11 * g, 15 * g + g // 2 : 16 * g]
    assert out[half, 0] == np.float32(known.min()) and out[half, 1] == np.float32(known.max())
    assert out[half, 2] == pytest.approx(known.mean(), rel=1e-6)
    # A wall seen face-on: the known half's normals all in the wall's bins, shares of 1.
    assert out[half, 3:].sum() == pytest.approx(full[half, 3:].sum(), abs=0.05)
    assert np.isnan(out[few]).all()
    assert not np.isnan(np.delete(out, [half, few], axis=0)).any()


@ESTIMATORS
@pytest.mark.parametrize("seed", [7, 17])
def test_subset_of_grids_equals_full_bit_for_bit_with_unknown_pixels(fp, seed):
    image = cluttered_image(seed)
    image[np.random.default_rng(seed + 1).random(image.shape) < 0.05] = np.nan
    image[100:150, 200:260] = np.nan  # a hole wider than any window
    full = features.compute_features(image, SP, fp)
    rng = np.random.default_rng(seed)
    grids = np.concatenate([[0, 29, 870, 899, 30, 59, 435, 8 * 30 + 17], rng.choice(900, 60)])
    subset = features.compute_features(image, SP, fp, grids=grids)
    wanted = features.feature_indices_of_grids(grids, SP, fp)
    np.testing.assert_array_equal(subset, full[wanted])
    assert np.isnan(full).any() and not np.isnan(full).all()


@ESTIMATORS
def test_an_image_without_unknown_pixels_has_the_features_it_had(fp):
    """Marking nothing unknown changes no bit: the simulator's datasets stay as they are."""
    image = cluttered_image(9)
    vector = features.compute_features(image, SP, fp)
    assert not np.isnan(vector).any()
    np.testing.assert_array_equal(
        vector, features.compute_features(image.astype(np.float64), SP, fp)
    )
