"""`traversa predict`: per action afforded or not with the SVM decision value; bad input is
one clear line and exit 2."""

import json

import numpy as np
import pytest

from tests.conftest import committed_params
from traversa.cli import main
from traversa.perception.scanner import floor_reach, ray_directions
from traversa.world.scene import ObjectSpec, scene_to_dict


def predict(capsys, *args):
    code = main(["predict", *map(str, args), "--json"])
    out = capsys.readouterr()
    return code, out


def floor_image(params) -> np.ndarray:
    """The empty floor as the level scanner sees it: hits below, misses above."""
    down = -ray_directions(params.scanner)[..., 2]
    with np.errstate(divide="ignore"):
        ranges = np.where(down > 0, params.robot.scanner_height_m / down, np.inf)
    return np.minimum(ranges, params.scanner.max_range_m).astype(np.float32)


def test_predict_a_range_image(model_file, params, tmp_path, capsys):
    image = floor_image(params)
    path = tmp_path / "floor.npy"
    np.save(path, image)
    code, out = predict(capsys, path, "--models", model_file)
    assert code == 0
    result = json.loads(out.out)
    rows = {r["name"]: r for r in result["actions"]}
    # The grid the toy models read lies 14 deg down: the floor 1.7 m ahead, > 1.5 m.
    forward = rows["forward"]
    assert forward["afforded"] is True and forward["known_share"] == 1.0
    expected = image[17 * 12 : 18 * 12, 14 * 12 : 15 * 12].astype(np.float64).mean() - 1.5
    assert forward["decision"] == pytest.approx(expected, abs=1e-5) and expected > 0
    assert forward["decision_bounds"] == [forward["decision"]] * 2
    assert not any(rows[name]["afforded"] for name in list(rows)[1:])
    assert result["unknown_pixel_share"] == 0.0


def test_a_range_image_of_misses_where_the_floor_must_be_cannot_tell(model_file, tmp_path, capsys):
    """Max range 14 deg down cannot be a miss (the floor lies 1.7 m away): lost echoes,
    unknown, so no action is afforded or refused on them."""
    path = tmp_path / "far.npy"
    np.save(path, np.full((360, 360), 4.0, dtype=np.float32))
    code, out = predict(capsys, path, "--models", model_file)
    assert code == 0
    result = json.loads(out.out)
    assert [r["afforded"] for r in result["actions"]] == [None] * 7
    assert all(r["known_share"] == 0.0 and r["decision"] is None for r in result["actions"])
    p = committed_params()
    reach = floor_reach(p.scanner, p.robot.scanner_height_m)
    assert result["unknown_pixel_share"] == pytest.approx(reach.mean(), abs=1e-6)
    assert reach.mean() > 0.3


def test_unknown_pixels_in_a_range_image_are_nan_and_a_hole_makes_the_answer_unknown(
    model_file, params, tmp_path, capsys
):
    image = floor_image(params)
    image[17 * 12 : 18 * 12, 14 * 12 : 15 * 12] = np.nan  # the toy models' one grid
    np.save(tmp_path / "holed.npy", image)
    code, out = predict(capsys, tmp_path / "holed.npy", "--models", model_file)
    assert code == 0
    assert [r["afforded"] for r in json.loads(out.out)["actions"]] == [None] * 7
    code, out = main(["predict", str(tmp_path / "holed.npy"), "--models", str(model_file)]), None
    assert code == 0
    assert "cannot tell" in capsys.readouterr().out


def test_predict_a_scene(model_file, tmp_path, capsys):
    scene = tmp_path / "wall.json"
    scene.write_text(json.dumps(scene_to_dict([ObjectSpec("box", 1.0, 1.2, 0.0)])))
    code, out = predict(capsys, scene, "--models", model_file)
    assert code == 0
    rows = {r["name"]: r for r in json.loads(out.out)["actions"]}
    assert rows["forward"]["afforded"] is False  # the box face is ~0.6 m from the scanner
    assert rows["forward"]["decision"] < 0


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (
            lambda p: np.save(p, np.full((100, 100), 4.0)),
            "has shape (100, 100), expected (360, 360)",
        ),
        (lambda p: np.save(p, np.full((360, 360), np.inf)), "infinite pixels"),
        (lambda p: np.save(p, np.full((360, 360), -1.0)), "negative pixels"),
        (lambda p: p.write_bytes(b"\x93NUMPY garbage"), "not a readable .npy array"),
    ],
)
def test_bad_range_images_are_one_line(model_file, tmp_path, capsys, make, message):
    path = tmp_path / "bad.npy"
    make(path)
    code, out = predict(capsys, path, "--models", model_file)
    assert code == 2
    assert out.out == ""
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and str(path) in lines[0]


def test_missing_models_are_one_line(tmp_path, capsys):
    path = tmp_path / "far.npy"
    np.save(path, np.full((360, 360), 4.0, dtype=np.float32))
    code, out = predict(capsys, path, "--models", tmp_path / "none.json")
    assert code == 2
    assert "none.json: cannot read" in out.err and len(out.err.strip().splitlines()) == 1


# -- views of nothing, and poses no scanner has -----------------------------------------


def _one_line_refusal(out, path, message):
    lines = out.err.strip().splitlines()
    assert out.out == "" and len(lines) == 1, out.err
    assert message in lines[0] and str(path) in lines[0]


def _floor_points(params, n=20000, seed=0):
    rng = np.random.default_rng(seed)
    xy = rng.uniform([0.2, -2.0], [3.0, 2.0], size=(n, 2))
    return np.column_stack([xy, np.full(n, -params.robot.scanner_height_m)])


@pytest.mark.parametrize(
    ("name", "points"),
    [
        ("one_point", np.array([[1.0, 0.0, -0.42]])),
        ("behind", np.column_stack([-np.linspace(0.5, 3, 5000), np.zeros(5000), np.zeros(5000)])),
        ("beyond_range", np.random.default_rng(1).uniform([5, -3, -0.4], [9, 3, 1], (5000, 3))),
        ("millimetres", _floor_points(committed_params()) * 1000),
    ],
)
def test_a_cloud_of_nothing_is_refused_or_cannot_tell(model_file, tmp_path, capsys, name, points):
    """Never a confident answer: a one-line refusal (too few echoes within range), or
    every action unknown (echoes, but none in the scanner's view)."""
    path = tmp_path / f"{name}.npy"
    np.save(path, points)
    code, out = predict(capsys, path, "--models", model_file)
    if name == "behind":
        assert code == 0
        assert [r["afforded"] for r in json.loads(out.out)["actions"]] == [None] * 7
    else:
        assert code == 2
        _one_line_refusal(out, path, "echoes within")


def test_a_floor_fitted_where_no_robot_carries_a_scanner_is_refused(model_file, tmp_path, capsys):
    """A floor 3.5 m below the scanner, within range: levelled, a pose outside the
    documented range, refused by name."""
    rng = np.random.default_rng(2)
    xy = rng.uniform([0.2, -1.0], [1.3, 1.0], size=(5000, 2))
    path = tmp_path / "deep_floor.npy"
    np.save(path, np.column_stack([xy, np.full(len(xy), -3.5)]))
    code, out = predict(capsys, path, "--models", model_file, "--level")
    assert code == 2
    _one_line_refusal(out, path, "the floor it fits: scanner height 3.5 m is not in")


def test_a_sparse_cloud_of_the_floor_far_ahead_only_cannot_tell(model_file, tmp_path, capsys):
    """Points only beyond 3 m: the floor the toy models read (1.7 m ahead) has no point,
    and where the floor lies within range no point is unknown, never free space."""
    params = committed_params()
    floor = _floor_points(params)
    floor[:, 0] += 3.0
    path = tmp_path / "far_floor.npy"
    np.save(path, floor[np.linalg.norm(floor, axis=1) < params.scanner.max_range_m])
    code, out = predict(capsys, path, "--models", model_file)
    assert code == 0, out.err
    assert [r["afforded"] for r in json.loads(out.out)["actions"]] == [None] * 7
    assert "unknown where the floor lies within range" in out.err


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--scanner-pitch", "nan", "scanner pitch nan deg is not within +-30 deg"),
        ("--scanner-pitch", "1000", "scanner pitch 1000 deg is not within +-30 deg"),
        ("--scanner-roll", "-45", "scanner roll -45 deg is not within +-30 deg"),
        ("--scanner-height", "inf", "scanner height inf m is not in [0.05, 3.0] m"),
        ("--scanner-height", "1000", "scanner height 1000 m is not in [0.05, 3.0] m"),
        ("--scanner-height", "-1", "scanner height -1 m is not in [0.05, 3.0] m"),
    ],
)
def test_a_pose_no_scanner_has_is_refused_in_one_line(
    model_file, tmp_path, capsys, option, value, message
):
    path = tmp_path / "floor_cloud.npy"
    np.save(path, _floor_points(committed_params()))
    code, out = predict(capsys, path, "--models", model_file, f"{option}={value}")
    assert code == 2
    _one_line_refusal(out, path, message)


def test_a_range_image_of_zeros_is_no_echo_everywhere_and_cannot_tell(model_file, tmp_path, capsys):
    """Many scanners report 0 for a beam without an echo: an all-zero image is unknown
    everywhere, not an obstacle touching the scanner on every beam."""
    path = tmp_path / "zeros.npy"
    np.save(path, np.zeros((360, 360), dtype=np.float32))
    code, out = predict(capsys, path, "--models", model_file)
    assert code == 0
    result = json.loads(out.out)
    assert [r["afforded"] for r in result["actions"]] == [None] * 7
    assert result["unknown_pixel_share"] == 1.0
