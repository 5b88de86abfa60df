"""The command line: documented outputs, and one clear line plus exit 2 on bad input."""

import json
import re
import subprocess
import sys

import pytest

from traversa.cli import main
from traversa.world.scene import ObjectSpec, scene_to_dict


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "scene.json"
    objects = [ObjectSpec("box", 0.3, 0.75, 0.0), ObjectSpec("sphere", 0.3, 0.55, 0.45)]
    path.write_text(json.dumps(scene_to_dict(objects)))
    return path


def test_scene_run_json_reports_every_action(scene_file, capsys):
    assert main(["scene", "run", str(scene_file), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    names = [a["name"] for a in result["actions"]]
    assert names == ["forward", "left_20", "right_20", "left_40", "right_40", "left_60", "right_60"]
    by_name = {a["name"]: a for a in result["actions"]}
    assert set(by_name["forward"]) == {
        "name",
        "heading_deg",
        "success",
        "displacement_m",
        "expected_m",
    }
    assert by_name["forward"]["success"] is False  # the box ahead stops it
    assert by_name["left_40"]["success"] is True  # the sphere on the left rolls away
    assert by_name["right_60"]["success"] is True
    assert by_name["forward"]["displacement_m"] < 0.9 * by_name["forward"]["expected_m"]


def test_scene_run_records(scene_file, tmp_path, capsys):
    out = tmp_path / "run.rrd"
    assert main(["scene", "run", str(scene_file), "--record", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert "forward" in capsys.readouterr().out


def run_cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "traversa.cli", *args], capture_output=True, text=True, cwd=cwd
    )


def test_malformed_scene_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"objects": [{"shape": "box", "size": -1, "x": 1, "y": 0}]}')
    proc = run_cli("scene", "run", str(bad))
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"traversa: error: {bad}.objects[0].size: must be > 0, got -1"
    ]
    assert proc.stdout == ""


@pytest.mark.parametrize(
    ("objects", "named"),
    [
        # A 30 cm box whose centre is inside the robot's body: Bullet would eject it.
        ([{"shape": "box", "size": 0.3, "x": 0.1, "y": 0}], "the robot and objects[0] (box)"),
        # Two 30 cm boxes 25 cm apart, centre to centre: they share 5 cm.
        (
            [
                {"shape": "box", "size": 0.3, "x": 1.0, "y": 0},
                {"shape": "box", "size": 0.3, "x": 1.25, "y": 0},
            ],
            "objects[0] (box) and objects[1] (box) overlap by 5.0 cm",
        ),
    ],
)
@pytest.mark.parametrize("command", [("scene", "run"), ("predict",)])
def test_scenes_that_cannot_exist_are_refused(tmp_path, model_file, objects, named, command):
    path = tmp_path / "impossible.json"
    path.write_text(json.dumps({"objects": objects}))
    models = ("--models", str(model_file)) if command == ("predict",) else ()
    proc = run_cli(*command, str(path), *models)
    assert proc.returncode == 2, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith(f"traversa: error: {path}: ") and named in line
    assert proc.stdout == ""


def test_objects_that_only_touch_are_a_scene(tmp_path):
    """Two boxes face to face and a sphere resting against the bumper can exist."""
    path = tmp_path / "touching.json"
    objects = [
        {"shape": "box", "size": 0.3, "x": 1.0, "y": 0},
        {"shape": "box", "size": 0.3, "x": 1.3, "y": 0},
        {"shape": "sphere", "size": 0.2, "x": 0.0, "y": 0.266},
    ]
    path.write_text(json.dumps({"objects": objects}))
    proc = run_cli("scene", "run", str(path), "--json")
    assert proc.returncode == 0, proc.stderr
    assert len(json.loads(proc.stdout)["actions"]) == 7


@pytest.mark.parametrize(
    ("params_text", "message"),
    [
        ("scanner:\n  max_rang_m: 3\n", "scanner.max_rang_m: unknown key"),
        ("features:\n  grid_px: 7\n", "features.grid_px: 7 does not divide"),
        ("scenes:\n  size_min_m: -0.2\n", "scenes.size_min_m: must be > 0"),
    ],
)
def test_generate_with_bad_params_writes_nothing(tmp_path, params_text, message):
    from tests.conftest import write_params

    params = write_params(tmp_path / "params.yaml", params_text)
    out = tmp_path / "episodes"
    proc = run_cli("generate", "--params", str(params), "--out", str(out), "--quiet")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]
    assert not out.exists()


def test_generate_makes_a_dataset(tmp_path, tiny_params):
    from tests.conftest import TINY_PARAMS

    out = tmp_path / "episodes"
    proc = run_cli("generate", "--params", str(TINY_PARAMS), "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    n = tiny_params.episodes.n_episodes
    assert f"{n} episodes, 975 features each" in proc.stdout  # 5 x 5 grids of 39
    assert "forward" in proc.stdout
    assert json.loads((out / "meta.json").read_text())["n_episodes"] == n


def test_generate_the_generalization_datasets(tmp_path, tiny_params):
    from tests.conftest import TINY_PARAMS

    out = tmp_path / "generalization"
    proc = run_cli(
        "generate", "--params", str(TINY_PARAMS), "--section", "generalization",
        "--out", str(out), "--quiet",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    n = tiny_params.generalization.episodes_per_shape
    assert re.search(rf"box +{n} episodes +0\.0%", proc.stdout)
    assert re.search(rf"sphere +{n} episodes +100\.0%", proc.stdout)
    for shape in ("box", "sphere", "cylinder_upright", "cylinder_lying"):
        meta = json.loads((out / shape / "meta.json").read_text())
        assert meta["actions"] == ["forward"] and meta["scene_sampler"]["shape"] == shape


def test_generalization_with_bad_params_writes_nothing(tmp_path):
    from tests.conftest import write_params

    params = write_params(tmp_path / "params.yaml", "generalization:\n  action: jump\n")
    out = tmp_path / "generalization"
    proc = run_cli(
        "generate", "--params", str(params), "--section", "generalization", "--out", str(out)
    )
    assert proc.returncode == 2
    assert "generalization.action: 'jump' is not one of actions.names" in proc.stderr
    assert not out.exists()


@pytest.mark.parametrize("command", [("learn",), ("study", "--quiet")])
def test_a_timings_path_that_cannot_be_written_is_refused_before_the_work(tmp_path, command):
    """Found after a long run, an unwritable --timings would lose the run's times."""
    from tests.conftest import TINY_PARAMS

    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for bad in (blocker / "times.json", tmp_path):
        proc = run_cli(*command, "--params", str(TINY_PARAMS), "--timings", str(bad))
        assert proc.returncode == 2, proc.stderr
        assert f"--timings {bad}: cannot write a file there" in proc.stderr
        assert "Traceback" not in proc.stderr
