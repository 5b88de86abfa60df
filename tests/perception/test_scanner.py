"""The simulated pitching laser reads hand-computed ranges off walls, spheres and the
floor; a scan of some pixels equals the full scan there bit for bit."""

import dataclasses
import math

import numpy as np
import pytest

from traversa.perception import features, scanner
from traversa.world.scene import ObjectSpec

WALL_M = 1.0
"""Distance from the scanner to the wall's face."""
WALL_SIZE_M = 2.0


def wall(params, distance_m=WALL_M) -> ObjectSpec:
    x = params.robot.scanner_forward_m + distance_m + WALL_SIZE_M / 2
    return ObjectSpec("box", size=WALL_SIZE_M, x=x, y=0.0)


def clutter() -> list[ObjectSpec]:
    return [
        ObjectSpec("box", size=0.3, x=0.9, y=0.3, yaw_deg=20),
        ObjectSpec("sphere", size=0.4, x=1.2, y=-0.5),
        ObjectSpec("cylinder_upright", size=0.25, x=0.7, y=-0.2, length=0.35),
        ObjectSpec("cylinder_lying", size=0.3, x=1.6, y=0.8, yaw_deg=60),
    ]


def angles(params):
    pitch, fan = scanner.pixel_angles_deg(params)
    return np.radians(pitch)[:, None], np.radians(fan)[None, :]


def test_frame_row_zero_looks_up_column_zero_looks_left(params):
    d = scanner.ray_directions(params.scanner)
    assert d.shape == (360, 360, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), 1.0)
    pitch, fan = scanner.pixel_angles_deg(params.scanner)
    assert pitch[0] == pytest.approx(82.8 - 82.8 / 360) and pitch[-1] == -pitch[0]
    assert fan[0] == pytest.approx(90 - 90 / 360) and fan[-1] == -fan[0]
    centre = d[179:181, 179:181].mean(axis=(0, 1))
    np.testing.assert_allclose(centre / np.linalg.norm(centre), [1, 0, 0], atol=1e-12)
    assert d[0, 180, 2] > 0.99 and d[-1, 180, 2] < -0.99
    assert d[180, 0, 1] > 0.99 and d[180, -1, 1] < -0.99


def test_wall_reads_distance_over_cosines(world, params):
    world.reset([wall(params)])
    image = scanner.scan(world, params.scanner)
    assert image.shape == (360, 360) and image.dtype == np.float32
    p, a = angles(params.scanner)
    expected = WALL_M / (np.cos(a) * np.cos(p))
    height = params.robot.scanner_height_m + expected * np.cos(a) * np.sin(p)
    on_face = (np.abs(expected * np.sin(a)) < 0.9) & (height > 0.05) & (height < 1.9)
    assert on_face.sum() > 5000
    np.testing.assert_allclose(image[on_face], expected[on_face], atol=1e-3)


def test_sphere_reads_centre_distance_minus_radius(world, params):
    radius = 0.15
    row, col = 200, 150
    d = scanner.ray_directions(params.scanner)[row, col]
    origin = np.array([params.robot.scanner_forward_m, 0.0, params.robot.scanner_height_m])
    distance = (radius - origin[2]) / d[2]
    centre = origin + distance * d
    world.reset([ObjectSpec("sphere", size=2 * radius, x=centre[0], y=centre[1])])
    image = scanner.scan(world, params.scanner)
    assert image[row, col] == pytest.approx(distance - radius, abs=1e-3)


def test_empty_scene_reads_the_floor_and_max_range(world, params):
    world.reset([])
    sp = params.scanner
    image = scanner.scan(world, sp)
    p, a = angles(sp)
    down = np.cos(a) * np.sin(p)
    with np.errstate(divide="ignore"):
        expected = np.where(down < 0, params.robot.scanner_height_m / -down, np.inf)
    floor = expected < 0.99 * sp.max_range_m
    assert floor.sum() > 0.35 * image.size
    np.testing.assert_allclose(image[floor], expected[floor], rtol=1e-4)
    np.testing.assert_array_equal(
        image[expected > 1.01 * sp.max_range_m], np.float32(sp.max_range_m)
    )
    assert (image[:180] == sp.max_range_m).all(), "nothing above the scanner to hit"


def test_scan_points_lie_on_the_wall_and_floor(world, params):
    world.reset([wall(params)])
    image = scanner.scan(world, params.scanner)
    points = scanner.scan_points(image, params.scanner)
    assert len(points) == (image < params.scanner.max_range_m).sum()
    on_wall = np.abs(points[:, 0] - WALL_M) < 1e-3
    on_floor = np.abs(points[:, 2] + params.robot.scanner_height_m) < 1e-3
    assert (on_wall | on_floor).mean() > 0.99


@pytest.mark.parametrize("noise_std_m", [0.0, 0.01])
def test_subset_scan_equals_full_scan_bit_for_bit(world, params, noise_std_m):
    sp = dataclasses.replace(params.scanner, noise_std_m=noise_std_m)
    world.reset(clutter())
    full = scanner.scan(world, sp, rng=np.random.default_rng(5))
    rng = np.random.default_rng(0)
    pixels = rng.integers(0, full.size, size=full.size // 10)
    subset = scanner.scan(world, sp, pixels=pixels, rng=np.random.default_rng(5))
    assert subset.shape == pixels.shape and subset.dtype == np.float32
    np.testing.assert_array_equal(subset, full.ravel()[pixels])
    mask = rng.random(full.shape) < 0.05
    masked = scanner.scan(world, sp, pixels=mask, rng=np.random.default_rng(5))
    np.testing.assert_array_equal(masked, full[mask])
    assert np.array_equal(full, scanner.scan(world, sp, rng=np.random.default_rng(5)))


@pytest.mark.parametrize("supersample", [1, 2])
def test_noise_levels_from_one_cast_equal_one_scan_each(world, params, supersample):
    """The perception study rescans a scene at every training noise from one cast."""
    sp = dataclasses.replace(params.scanner, rows=90, cols=90, supersample=supersample)
    world.reset(clutter())
    levels = [0.0, 0.005, 0.02]
    draws = [(noise, np.random.default_rng(7 + k)) for k, noise in enumerate(levels)]
    images = scanner.scan_noise_levels(world, sp, draws)
    for k, (noise, image) in enumerate(zip(levels, images, strict=True)):
        alone = dataclasses.replace(sp, noise_std_m=noise)
        np.testing.assert_array_equal(
            image, scanner.scan(world, alone, rng=np.random.default_rng(7 + k))
        )
    assert not np.array_equal(images[1], images[2])
    with pytest.raises(ValueError, match="needs an rng"):
        scanner.scan_noise_levels(world, sp, [(0.01, None)])


def test_noise_is_added_to_hits_only_and_needs_an_rng(world, params):
    world.reset([wall(params)])
    clean = scanner.scan(world, params.scanner)
    noisy_params = dataclasses.replace(params.scanner, noise_std_m=0.01)
    noisy = scanner.scan(world, noisy_params, rng=np.random.default_rng(1))
    hit = clean < params.scanner.max_range_m
    assert np.std(noisy[hit] - clean[hit]) == pytest.approx(0.01, rel=0.05)
    np.testing.assert_array_equal(noisy[~hit], clean[~hit])
    with pytest.raises(ValueError, match="needs an rng"):
        scanner.scan(world, noisy_params)


def test_supersample_averages_the_finer_scan(world, params):
    coarse = dataclasses.replace(params.scanner, rows=60, cols=60, supersample=2)
    fine = dataclasses.replace(params.scanner, rows=120, cols=120)
    world.reset(clutter())
    averaged = scanner.scan(world, coarse)
    assert averaged.shape == (60, 60)
    expected = scanner.scan(world, fine).reshape(60, 2, 60, 2).mean(axis=(1, 3))
    np.testing.assert_allclose(averaged, expected, atol=1e-5)


@pytest.mark.parametrize(
    "pixels, message",
    [
        ([129600], r"pixel index 129600 is out of range for a 360 x 360 image \(0..129599\)"),
        ([-1], "pixel index -1 is out of range"),
        ([1.0, 2.0], "pixels must be integer indices or a boolean mask, got float64"),
        (np.zeros((10, 10), dtype=int), r"pixel indices must be 1-D, got shape \(10, 10\)"),
        (np.zeros((10, 10), dtype=bool), r"pixel mask has shape \(10, 10\)"),
    ],
)
def test_bad_pixels_are_refused(world, params, pixels, message):
    with pytest.raises(ValueError, match=message):
        scanner.scan(world, params.scanner, pixels=pixels)


def test_pixels_of_grids(params):
    sp, g = params.scanner, params.features.grid_px
    assert len(scanner.pixels_of_grids([0, 1, 899], sp, g)) == 3 * g * g
    assert len(scanner.pixels_of_grids([31], sp, g, halo_px=1)) == (g + 2) ** 2
    assert len(scanner.pixels_of_grids([0], sp, g, halo_px=1)) == (g + 1) ** 2
    inside = scanner.pixels_of_grids([2 * 30 + 5], sp, g)
    rows, cols = np.divmod(inside, sp.cols)
    assert (rows // g == 2).all() and (cols // g == 5).all()
    with pytest.raises(ValueError, match="grid index 900 is out of range"):
        scanner.pixels_of_grids([900], sp, g)


def test_features_of_a_partial_scan_equal_the_full_ones(world, params):
    sp, fp = params.scanner, params.features
    world.reset(clutter())
    full = scanner.scan(world, sp)
    grids = np.array([0, 29, 400, 401, 431, 899])
    pixels = features.pixels_for_grids(grids, sp, fp)
    partial = np.full(full.size, sp.max_range_m, dtype=np.float32)
    partial[pixels] = scanner.scan(world, sp, pixels=pixels)
    np.testing.assert_array_equal(
        features.compute_features(partial.reshape(full.shape), sp, fp, grids=grids),
        features.compute_features(full, sp, fp)[features.feature_indices_of_grids(grids, sp, fp)],
    )


def cone_culled_scan(world, sp, monkeypatch, **kwargs):
    """``scanner.scan`` with the caster's generic cone cull instead of the image's."""
    with monkeypatch.context() as m:
        m.setattr(scanner, "ImageCull", lambda *args, **kw: None)
        return scanner.scan(world, sp, **kwargs)


@pytest.mark.parametrize("supersample", [1, 2])
def test_image_cull_changes_no_bit(world, params, monkeypatch, supersample):
    """Culling by rows and columns gives the cone cull's scan exactly, in a walled room,
    from poses all over it, with the scanner tilted, for subsets in any order."""
    import pybullet

    from traversa.experiments.reality import TiltedScanner
    from traversa.perception.tilt import tilt_rotation
    from traversa.world.room import room_walls, sample_room

    sp = dataclasses.replace(params.scanner, supersample=supersample)
    room = sample_room(11, params.room, params.robot)
    world.reset(room.objects, room_walls(params.room))
    rng = np.random.default_rng(4)
    n = sp.rows * sp.cols
    for trial in range(3):
        x, y = rng.uniform(-2.0, 2.0, 2)
        quat = pybullet.getQuaternionFromEuler([0.0, 0.0, rng.uniform(-math.pi, math.pi)])
        world.bullet.resetBasePositionAndOrientation(world.robot_id, [x, y, 0.25], quat)
        seen = TiltedScanner(world, tilt_rotation(*rng.normal(0.0, 8.0, 2))) if trial else world
        for pixels in (
            None,
            np.sort(rng.choice(n, n // 8, replace=False)),
            rng.choice(n, n // 20, replace=False),
        ):
            fast = scanner.scan(seen, sp, pixels=pixels)
            np.testing.assert_array_equal(
                fast, cone_culled_scan(seen, sp, monkeypatch, pixels=pixels)
            )


def test_image_cull_keeps_every_ray_that_passes_a_sphere(params):
    """The rows-and-columns box of a sphere holds every ray whose direction comes within
    it (near the fan's poles, behind the scanner, tilted), and is much smaller than the
    image for small far spheres (else it would not cull)."""
    import math as m

    from traversa.perception.tilt import tilt_rotation

    sp = dataclasses.replace(params.scanner, supersample=2)
    dirs = scanner._subray_directions(sp).reshape(-1, 3)
    rng = np.random.default_rng(8)
    shares = []
    for trial in range(40):
        rotation = tilt_rotation(*rng.normal(0.0, 20.0, 2)) if trial % 2 else np.eye(3)
        origin = rng.normal(size=3)
        world_dirs = dirs @ rotation.T
        centres, radii = [], []
        for _ in range(25):
            direction = rng.normal(size=3)
            direction /= np.linalg.norm(direction)
            distance = rng.uniform(0.3, 4.0)
            centres.append(origin + distance * direction)
            radii.append(distance * rng.uniform(0.01, 0.6))
        cull = scanner.ImageCull(sp, origin, rotation)
        found = cull(np.array(centres), np.array(radii))
        for centre, radius, rays in zip(centres, radii, found, strict=True):
            to = centre - origin
            distance = np.linalg.norm(to)
            cos_angle = world_dirs @ (to / distance)
            passing = np.flatnonzero(cos_angle >= m.cos(m.asin(radius / distance)))
            assert np.isin(passing, rays).all()
            if radius / distance < 0.05:
                shares.append(len(rays) / len(dirs))
    assert shares and max(shares) < 0.1
