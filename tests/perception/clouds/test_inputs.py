"""Clouds as real scanners write them: uos .3d and PCD binary_compressed files give the
scan back; a raised, tilted scan is levelled back by its floor; a sparser scan, its gaps
filled, gets the full scan's decisions; bad files are one line naming the file, exit 2."""

import dataclasses
import json
import struct
import subprocess
import sys

import lzf
import numpy as np
import pytest

from tests import helpers_scans
from tests.conftest import PARAMS_YAML, committed_models_current, committed_params
from tests.helpers_scans import TILTS_DEG
from traversa.cli import main
from traversa.config import ScannerParams
from traversa.experiments import episodes
from traversa.experiments.real_scans import RAISE_M, RaisedTiltedScanner
from traversa.learning.models import save_models
from traversa.perception import scanner
from traversa.perception.clouds import levelling, pointcloud
from traversa.perception.clouds.cloud_formats import read_point_cloud, write_pcd, write_uos
from traversa.perception.clouds.inputs import InputError, read_input
from traversa.perception.clouds.levelling import ScannerPose
from traversa.perception.tilt import tilt_rotation
from traversa.world.scene import ObjectSpec

P = committed_params()
SP = P.scanner


def scene(seed: int) -> list[ObjectSpec]:
    return helpers_scans.training_scene(P, seed)


@pytest.fixture(scope="module")
def level_scan(world):
    """A scene's level scan from the model's height, and its points."""
    world.reset(scene(5))
    image = scanner.scan(world, SP)
    return image, scanner.scan_points(image, SP)


def close_share(got: np.ndarray, expected: np.ndarray, tol_m: float = 0.02, both=False) -> float:
    """Share of the expected image's hit pixels (``both``: hit in both images) whose
    ranges agree within tol_m."""
    hit = ~scanner.miss_mask(expected, SP) & ~np.isnan(expected)
    if both:
        hit &= ~scanner.miss_mask(got, SP) & ~np.isnan(got)
    return float((np.abs(got.astype(np.float64) - expected) <= tol_m)[hit].mean())


# -- formats --------------------------------------------------------------------------


def test_a_uos_file_gives_the_scan_back(level_scan, tmp_path):
    image, points = level_scan
    write_uos(tmp_path / "scan000.3d", points)
    got = read_point_cloud(tmp_path / "scan000.3d")
    np.testing.assert_allclose(got, points, rtol=0, atol=1e-12)  # through centimetres
    np.testing.assert_allclose(read_input(tmp_path / "scan000.3d", P).image, image, atol=1e-5)


def test_uos_axes_units_header_and_extra_columns(tmp_path):
    # 3DTK: x right, y up, z forward, cm; a "W x H" first line; reflectance and colour after.
    path = tmp_path / "scan001.3d"
    path.write_text("2 x 1\n-50 10 200 0.7 255 0 0\n25.5 -42 100 0.1 0 255 0\n")
    np.testing.assert_allclose(read_point_cloud(path), [[2.0, 0.5, 0.1], [1.0, -0.255, -0.42]])
    (tmp_path / "scan001.pose").write_text("100 0 50\n0 90 0\n")  # the map pose: ignored
    np.testing.assert_allclose(read_point_cloud(path)[0], [2.0, 0.5, 0.1])


def test_binary_compressed_decodes_equal_to_the_same_cloud_saved_binary(level_scan, tmp_path):
    _, points = level_scan
    write_pcd(tmp_path / "binary.pcd", points)
    write_pcd(tmp_path / "compressed.pcd", points, compressed=True)
    binary = read_point_cloud(tmp_path / "binary.pcd")
    np.testing.assert_array_equal(read_point_cloud(tmp_path / "compressed.pcd"), binary)
    np.testing.assert_array_equal(binary, points)
    assert b"DATA binary_compressed\n" in (tmp_path / "compressed.pcd").read_bytes()[:400]


def test_an_organized_cloud_with_nan_for_no_return_gives_the_scan_back(level_scan, tmp_path):
    image, _ = level_scan
    hit = ~scanner.miss_mask(image, SP)
    grid = image[..., None] * scanner.ray_directions(SP)
    grid[~hit] = np.nan  # PCL's mark of a beam without a return
    for compressed in (False, True):
        path = tmp_path / f"organized_{compressed}.pcd"
        write_pcd(path, grid.reshape(-1, 3), compressed=compressed, height=SP.rows)
        assert len(read_point_cloud(path)) == hit.sum()
        np.testing.assert_allclose(read_input(path, P).image, image, atol=1e-5)


def test_binary_compressed_with_other_fields_is_read_field_by_field(tmp_path):
    # PCL's layout: each field's values together, in FIELDS order, x not first.
    xyz = np.array([[1.0, 0.25, -0.5], [2.0, -0.5, 0.125], [0.5, 0.0, 0.0]], dtype="<f4")
    fields = [
        np.array([7, 8, 9], dtype="<u2"),
        xyz[:, 0],
        xyz[:, 1],
        np.full((3, 3), 0.5, dtype="<f4"),  # a normal: COUNT 3
        xyz[:, 2],
    ]
    raw = b"".join(f.tobytes() for f in fields)
    block = lzf.compress(raw, 2 * len(raw))
    header = (
        "VERSION 0.7\nFIELDS ring x y normal z\nSIZE 2 4 4 4 4\nTYPE U F F F F\n"
        "COUNT 1 1 1 3 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary_compressed\n"
    )
    path = tmp_path / "fields.pcd"
    path.write_bytes(header.encode() + struct.pack("<II", len(block), len(raw)) + block)
    np.testing.assert_array_equal(read_point_cloud(path), xyz.astype(np.float64))


@pytest.mark.parametrize("kind", ["uos", "ascii_pcd", "compressed_pcd"])
def test_an_80000_point_file_reads_back(tmp_path, kind):
    """Exactly what was written; how fast: benchmarks/bench_real_clouds.py."""
    rng = np.random.default_rng(0)
    points = rng.uniform([0.1, -3.0, -0.42], [4.0, 3.0, 1.0], size=(80_000, 3))
    path = tmp_path / ("scan.3d" if kind == "uos" else "scan.pcd")
    if kind == "uos":
        write_uos(path, points)
    else:
        write_pcd(path, points, binary=False, compressed=kind == "compressed_pcd")
    got = read_point_cloud(path)
    np.testing.assert_allclose(got, points, rtol=0, atol=1e-12)


# -- the scanner's pose ---------------------------------------------------------------


@pytest.mark.parametrize(("pitch_deg", "roll_deg"), TILTS_DEG)
def test_a_raised_tilted_uos_scan_is_levelled_back(
    world, level_scan, tmp_path, pitch_deg, roll_deg
):
    level_image, _ = level_scan
    seen = RaisedTiltedScanner(world, RAISE_M, tilt_rotation(pitch_deg, roll_deg))
    tilted = scanner.scan(seen, SP)
    path = tmp_path / "scan002.3d"
    write_uos(path, scanner.scan_points(tilted, SP))
    got = read_input(path, P, level=True)
    height = P.robot.scanner_height_m + RAISE_M
    assert got.pose.height_m == pytest.approx(height, abs=0.005)
    assert got.pose.pitch_deg == pytest.approx(pitch_deg, abs=0.2)
    assert got.pose.roll_deg == pytest.approx(roll_deg, abs=0.2)
    # Unlevelled, the floor is elsewhere (5-8% of the level scan's hits within 2 cm).
    assert close_share(read_input(path, P).image, level_image, both=True) < 0.2
    # Levelled, the image is the level scan's but for what a scanner 10 cm higher sees
    # differently (objects' tops and shadows): 92-93% of the pixels both hit agree within
    # 2 cm; of all the level scan's hits 82-93%, the fewest when looking up, which leaves
    # the lowest rows unseen.
    assert close_share(got.image, level_image, both=True) > 0.9
    assert close_share(got.image, level_image) > 0.8
    # The pose given by hand gives the same image as the fitted one.
    given = read_input(path, P, pose=ScannerPose(height, pitch_deg, roll_deg))
    assert close_share(given.image, got.image, tol_m=0.001) > 0.999


def test_levelling_a_noisy_scan_is_as_accurate(world):
    noisy = dataclasses.replace(SP, noise_std_m=0.01)
    seen = RaisedTiltedScanner(world, RAISE_M, tilt_rotation(4.0, -3.0))
    image = scanner.scan(seen, noisy, rng=np.random.default_rng(0))
    fit = levelling.fit_floor(scanner.scan_points(image, noisy))
    assert fit.pose.height_m == pytest.approx(P.robot.scanner_height_m + RAISE_M, abs=0.005)
    assert fit.pose.pitch_deg == pytest.approx(4.0, abs=0.2)
    assert fit.pose.roll_deg == pytest.approx(-3.0, abs=0.2)
    assert fit.n_inliers > 10_000
    # Deterministic: the same cloud, the same pose, bit for bit.
    assert levelling.fit_floor(scanner.scan_points(image, noisy)) == fit


def test_a_pose_moves_points_into_the_model_frame():
    # A scanner 0.5 m up, pitched 10 degrees down: the floor point 1 m ahead of it.
    pose = ScannerPose(0.5, pitch_deg=10.0)
    ahead = np.array([[1.0, 0.0, -0.5]])
    in_tilted = ahead @ tilt_rotation(10.0, 0.0)  # level = R @ tilted
    moved = levelling.to_model_frame(in_tilted, pose, P.robot)
    np.testing.assert_allclose(moved, [[1.0, 0.0, -P.robot.scanner_height_m]], atol=1e-12)


# -- the cloud's sampling -------------------------------------------------------------


def beam(sp: ScannerParams, i: float, j: float, r: float) -> np.ndarray:
    """The point at range r along the beam through pixel (i, j)'s centre."""
    p = np.radians(sp.pitch_deg * (1 - (2 * i + 1) / sp.rows))
    a = np.radians(sp.fan_deg / 2 * (1 - (2 * j + 1) / sp.cols))
    return r * np.array([np.cos(a) * np.cos(p), np.sin(a), np.cos(a) * np.sin(p)])


def filled_image(sp: ScannerParams, pixel_ranges: dict):
    points = np.array([beam(sp, i, j, r) for (i, j), r in pixel_ranges.items()])
    return pointcloud.cloud_image(points, sp, P.features)


def test_a_gap_between_two_points_of_one_surface_is_filled_with_their_mean():
    sp = dataclasses.replace(SP, rows=5, cols=5)
    image, coverage = filled_image(sp, {(1, 2): 2.0, (3, 2): 2.1, (2, 0): 1.0})
    assert image[2, 2] == pytest.approx(2.05)
    assert coverage.sampled_share == pytest.approx(3 / 25)
    assert coverage.filled_share == pytest.approx(4 / 25)
    assert coverage.empty_pixels == 21
    # A point on one side only may be the edge of a surface: nothing is grown from it.
    assert image[2, 1] == sp.max_range_m and image[1, 1] == sp.max_range_m


def test_no_gap_is_filled_across_a_depth_jump_and_the_nearer_surface_wins():
    sp = dataclasses.replace(SP, rows=5, cols=5)
    # Above and below: 1 m and 3 m, two surfaces; left and right: one at 2.9 and 3.0 m.
    image, _ = filled_image(sp, {(1, 2): 1.0, (3, 2): 3.0})
    assert image[2, 2] == sp.max_range_m  # no point at 2 m, which is on neither
    image, _ = filled_image(sp, {(1, 2): 1.0, (3, 2): 3.0, (2, 1): 2.9, (2, 3): 3.0})
    assert image[2, 2] == pytest.approx(2.95)
    image, _ = filled_image(sp, {(1, 2): 1.0, (3, 2): 1.1, (2, 1): 2.9, (2, 3): 3.0})
    assert image[2, 2] == pytest.approx(1.05)  # the nearer pair: an obstacle stays whole
    # Neighbours at max range are misses, not surfaces.
    image, _ = filled_image(sp, {(1, 2): sp.max_range_m, (3, 2): sp.max_range_m})
    assert image[2, 2] == sp.max_range_m


def test_no_echo_readings_and_the_robots_own_body_are_dropped(level_scan, tmp_path):
    image, points = level_scan
    r = P.robot
    top = r.height_m - r.scanner_height_m - 0.01  # the scanner head's top, inside the box
    own = np.array(
        [
            [0.0, 0.0, 0.0],  # no echo: zero range
            [SP.max_range_m, 0.0, 0.0],  # no echo: at max range
            [30.0, 5.0, -1.0],  # beyond it
            [0.05, 0.0, -0.2],  # the chassis under the scanner
            [0.1, 0.15, top],
            [-0.3, -0.1, -0.3],
        ]
    )
    np.save(tmp_path / "with_own.npy", np.vstack([points, own]))
    got = read_input(tmp_path / "with_own.npy", P).image
    np.testing.assert_allclose(got, image, atol=1e-5)
    # The floor right below the scanner is not the robot: kept (the model sees it too).
    floor = np.array([[0.06, 0.0, -r.scanner_height_m]])
    assert len(pointcloud.drop_robot_body(floor, r)) == 1
    assert len(pointcloud.drop_robot_body(own[3:], r)) == 0


def test_a_dense_clouds_image_is_not_changed_by_filling(level_scan):
    image, points = level_scan
    filled, coverage = pointcloud.cloud_image(points, SP, P.features)
    np.testing.assert_allclose(filled, image, atol=1e-5)
    hits = (~scanner.miss_mask(image, SP)).mean()
    assert (
        coverage.sampled_share == pytest.approx(hits)
        and coverage.filled_share == coverage.sampled_share
    )


@pytest.fixture(scope="module")
def trained_models():
    return helpers_scans.small_trained_models(P)


def decisions(models, images) -> np.ndarray:
    return helpers_scans.decisions(models, images, P)


@pytest.mark.parametrize(("rows", "min_agreement"), [(331, 0.98), (226, 0.96)])
def test_a_sparser_scan_filled_gets_the_full_scans_decisions(
    world, trained_models, rows, min_agreement
):
    """0.5 deg pitch steps over the same span are 331 rows; 226 (0.73 deg) is sparser.
    Filled: all 280 decisions agree at 331 rows, all but one at 226 at the committed
    params (measured); without filling, 97.9% and 92.1%. The bounds leave room for other
    params' scenes and models (97.9% at 226 rows with another seed and reach): the
    behaviour is that filling recovers nearly every decision and never loses to no fill."""
    seeds = episodes.episode_seeds(99, 40)
    full, filled, unfilled = helpers_scans.sparse_scan_images(world, P, rows, seeds)
    hit = ~scanner.miss_mask(np.stack(full), SP)
    before = scanner.miss_mask(np.stack(unfilled), SP)[hit].mean()
    after = scanner.miss_mask(np.stack(filled), SP)[hit].mean()
    assert before > 0.05 and after < 0.01  # 8% and 37% of the hit pixels empty, then 0.2-0.3%
    reference = decisions(trained_models, full)
    assert 0.05 < (~reference).mean()  # some actions are not afforded
    agreement = (decisions(trained_models, filled) == reference).mean()
    without = (decisions(trained_models, unfilled) == reference).mean()
    assert agreement >= min_agreement and agreement >= without


# -- traversa predict -----------------------------------------------------------------


def run_predict(capsys, *args):
    code = main(["predict", *map(str, args)])
    out = capsys.readouterr()
    return code, out


def test_predict_levels_a_uos_scan_and_reports_pose_and_coverage(
    world, model_file, tmp_path, capsys
):
    world.reset([ObjectSpec("box", size=2.0, x=P.robot.scanner_forward_m + 1.8, y=0.0)])
    level = scanner.scan(world, SP)
    seen = RaisedTiltedScanner(world, RAISE_M, tilt_rotation(5.0, 0.0))
    path = tmp_path / "scan003.3d"
    write_uos(path, scanner.scan_points(scanner.scan(seen, SP), SP))
    np.save(tmp_path / "level.npy", level)
    code, out = run_predict(capsys, path, "--models", model_file, "--level", "--json")
    assert code == 0, out.err
    result = json.loads(out.out)
    assert result["pose"]["height_m"] == pytest.approx(0.52, abs=0.005) and result["pose"]["fitted"]
    assert result["pose"]["pitch_deg"] == pytest.approx(5.0, abs=0.2)
    coverage = result["coverage"]
    assert 0 < coverage["sampled_share"] < coverage["filled_share"] < 1
    assert "levelled by the floor: scanner 0.520 m" in out.err and "after filling gaps" in out.err
    code, out = run_predict(capsys, tmp_path / "level.npy", "--models", model_file, "--json")
    expected = json.loads(out.out)["actions"]
    assert [r["afforded"] for r in result["actions"]] == [r["afforded"] for r in expected]
    assert result["actions"][0]["decision"] == pytest.approx(expected[0]["decision"], abs=0.002)
    # Not levelled, the same cloud gives another decision value for the box 1.2 m ahead.
    code, out = run_predict(capsys, path, "--models", model_file, "--json")
    assert "pose" not in json.loads(out.out)
    assert abs(json.loads(out.out)["actions"][0]["decision"] - expected[0]["decision"]) > 0.01


def test_predict_end_to_end_in_a_new_process(level_scan, model_file, trained_models, tmp_path):
    """The installed command levels, fills and predicts; its time: bench_real_clouds.py."""
    _, points = level_scan
    models = tmp_path / "trained.json"
    save_models(models, trained_models)
    write_pcd(tmp_path / "scan.pcd", points, compressed=True)
    command = [sys.executable, "-m", "traversa.cli", "predict", str(tmp_path / "scan.pcd")]
    command += ["--params", str(PARAMS_YAML)]  # run elsewhere: no ./params.yaml
    done = subprocess.run(
        [*command, "--models", str(models), "--level"], capture_output=True, text=True, cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr
    assert len(done.stdout.splitlines()) == 1 + len(P.actions.names)
    assert "levelled by the floor" in done.stderr


def no_floor_cloud(path):
    """A wall 1 m ahead seen only above the scanner's height."""
    y, z = np.meshgrid(np.linspace(-1, 1, 60), np.linspace(0.0, 1.0, 40))
    np.save(path, np.column_stack([np.ones(y.size), y.ravel(), z.ravel()]))


def steep_floor_cloud(path):
    """A ramp tilted 40 degrees below the scanner: a plane, but no floor."""
    x, y = np.meshgrid(np.linspace(0.3, 2.0, 80), np.linspace(-1, 1, 80))
    np.save(
        path, np.column_stack([x.ravel(), y.ravel(), -0.4 - np.tan(np.radians(40)) * x.ravel()])
    )


def uos_points(path, text: str):
    path.write_text(text)


def compressed_then(change):
    """A binary_compressed PCD of three points, its bytes changed by ``change``."""

    def make(path):
        write_pcd(
            path, np.array([[1.0, 0.0, 0.0], [2.0, 0.5, 0.1], [1.5, -0.5, 0.0]]), compressed=True
        )
        path.write_bytes(change(path.read_bytes()))

    return make


def _sizes(data: bytes, compressed: int, raw: int) -> bytes:
    at = data.index(b"binary_compressed\n") + len(b"binary_compressed\n")
    return data[:at] + struct.pack("<II", compressed, raw) + data[at + 8 :]


def _all_nan_organized(path):
    write_pcd(path, np.full((4, 3), np.nan), height=2)


BAD_INPUTS = [
    ("empty.3d", lambda p: p.write_bytes(b""), [], "the cloud has no points"),
    ("blank.3d", lambda p: p.write_text("\n\n"), [], "the cloud has no points"),
    ("short.3d", lambda p: uos_points(p, "10 20 30\n10 20 30\n10 20\n"), [], "point line 3 has 2 values, expected 3"),
    ("long.3d", lambda p: uos_points(p, "10 20 30\n10 20 30 40\n"), [], "point line 2 has 4 values, expected 3"),
    ("two.3d", lambda p: uos_points(p, "10 20\n30 40\n"), [], "uos points have 2 values a line, expected x y z"),
    ("words.3d", lambda p: uos_points(p, "10 20 thirty\n"), [], "point data is not numbers"),
    ("nan.3d", lambda p: uos_points(p, "10 20 nan\n"), [], "1 of 1 points have NaN or infinite"),
    ("trunc.pcd", compressed_then(lambda d: d[:-5]), [], "truncated: "),
    ("nosize.pcd", compressed_then(lambda d: d[: d.index(b"binary_compressed\n") + 22]), [], "binary_compressed data has no size header"),
    ("sizes.pcd", compressed_then(lambda d: _sizes(d, 10, 80)), [], "binary_compressed holds 80 bytes, the header's fields and POINTS make 72"),
    ("corrupt.pcd", compressed_then(lambda d: d[:-40] + b"\xff" * 40), [], "binary_compressed data is corrupt"),
    ("allnan.pcd", _all_nan_organized, [], "none of the 4 points of the organized cloud is finite"),
    ("wall.npy", no_floor_cloud, ["--level"], "no floor in view: 0 points lie 0.1 m or more below"),
    ("ramp.npy", steep_floor_cloud, ["--level"], "no floor in view: no plane through the points below the scanner is within 30 deg of level"),
    ("image.npy", lambda p: np.save(p, np.full((360, 360), 4.0)), ["--scanner-pitch", "5"], "applies to point clouds only"),
    ("none.npy", lambda p: np.save(p, np.zeros((0, 3))), [], "the cloud has no points"),
    ("cloud.las", lambda p: p.write_text("x"), [], "unknown input type '.las'"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("name", "make", "flags", "message"), BAD_INPUTS, ids=[b[0] for b in BAD_INPUTS]
)
def test_bad_inputs_are_one_line_naming_the_file_and_exit_2(
    model_file, tmp_path, capsys, name, make, flags, message
):
    path = tmp_path / name
    make(path)
    code, out = run_predict(capsys, path, "--models", model_file, *flags)
    assert code == 2 and out.out == ""
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"traversa: error: {path}: "), out.err
    assert message in lines[0]


def test_level_and_a_given_pose_exclude_each_other(model_file, tmp_path, capsys):
    np.save(tmp_path / "c.npy", np.ones((10, 3)))
    with pytest.raises(SystemExit) as stop:
        main(["predict", str(tmp_path / "c.npy"), "--level", "--scanner-height", "0.5"])
    assert stop.value.code == 2
    assert "give either it or --scanner-*" in capsys.readouterr().err


def test_read_input_names_the_file_when_levelling_fails(tmp_path):
    no_floor_cloud(tmp_path / "wall.npy")
    with pytest.raises(InputError, match=r"wall\.npy: no floor in view"):
        read_input(tmp_path / "wall.npy", P, level=True)


@pytest.mark.parametrize(("step_deg", "lost_share"), [((1.0, 1.0), 0.0), ((1.0, 1.0), 0.02)])
def test_a_sparse_real_scan_facing_a_wall_is_not_free(
    world, tmp_path, capsys, step_deg, lost_share
):
    """A pitching SICK's scan (1 deg steps: about a quarter of the model's pixels hold a
    point), 10 cm higher and tilted as a real one, a wall 0.30 m ahead of the scanner,
    2% of the echoes lost: with the committed deployed models, forward and right_20 are
    not afforded or unknown, never afforded (pixels without a point are no free space)."""
    committed_models_current("experience")
    wall_x = P.robot.scanner_forward_m + 0.30 + 0.5  # a 1 m box: its face 0.30 m ahead
    world.reset([ObjectSpec("box", size=1.0, x=wall_x, y=0.0)])
    coarse = dataclasses.replace(
        SP,
        rows=round(2 * SP.pitch_deg / step_deg[0]),
        cols=round(SP.fan_deg / step_deg[1]) + 1,
    )
    seen = RaisedTiltedScanner(world, RAISE_M, tilt_rotation(2.0, -1.0))
    image = scanner.scan(seen, coarse)
    lost = np.random.default_rng(0).random(image.shape) < lost_share
    image[lost] = coarse.max_range_m  # no echo: the reader drops it
    path = tmp_path / "scan004.3d"
    write_uos(path, scanner.scan_points(image, coarse))
    code, out = run_predict(capsys, path, "--level", "--json", "--params", PARAMS_YAML)
    assert code == 0, out.err
    result = json.loads(out.out)
    assert result["coverage"]["sampled_share"] < 0.35
    afforded = {r["name"]: r["afforded"] for r in result["actions"]}
    assert afforded["forward"] is not True and afforded["right_20"] is not True
    assert afforded["left_20"] is not True
