"""`traversa predict`: per action afforded or not with the SVM decision value; bad input is
one clear line and exit 2."""

import json

import numpy as np
import pytest

from traversa.cli import main
from traversa.world.scene import ObjectSpec, scene_to_dict


def predict(capsys, *args):
    code = main(["predict", *map(str, args), "--json"])
    out = capsys.readouterr()
    return code, out


def test_predict_a_range_image(model_file, tmp_path, capsys):
    image = np.full((360, 360), 4.0, dtype=np.float32)
    path = tmp_path / "far.npy"
    np.save(path, image)
    code, out = predict(capsys, path, "--models", model_file)
    assert code == 0
    rows = {r["name"]: r for r in json.loads(out.out)["actions"]}
    assert rows["forward"] == {"name": "forward", "afforded": True, "decision": 2.5}
    assert not any(rows[name]["afforded"] for name in list(rows)[1:])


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
        (lambda p: np.save(p, np.full((360, 360), np.nan)), "NaN"),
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
