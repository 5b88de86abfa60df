"""Every notebook runs under papermill with the tiny parameters and writes its outputs."""

import contextlib
import json
import shutil
from pathlib import Path

import papermill
import pytest

from tests.conftest import TINY_PARAMS
from traversa.cli import main
from traversa.episodes import generate

NOTEBOOKS = Path(__file__).parent.parent / "notebooks"


@pytest.fixture(scope="module")
def workspace(tmp_path_factory, tiny_params):
    """A folder laid out like the repository, with the tiny dataset generated."""
    root = tmp_path_factory.mktemp("workspace")
    shutil.copy(TINY_PARAMS, root / "params.yaml")
    (root / "dvc.yaml").write_text("stages: {}\n")
    generate(tiny_params, out_dir=root / tiny_params.episodes.out_dir, workers=1, progress=False)
    with contextlib.chdir(root):  # the CLI's paths are relative to where it runs
        assert main(["learn", "--params", "params.yaml"]) == 0
    return root


def execute(name, root, **parameters):
    out = root / "reports" / name
    out.parent.mkdir(parents=True, exist_ok=True)
    papermill.execute_notebook(
        str(NOTEBOOKS / name),
        str(out),
        parameters={"params_path": "params.yaml", "reports_dir": "reports", **parameters},
        kernel_name="python3",
        cwd=str(root),
        progress_bar=False,
    )
    return out


def test_01_perception(workspace):
    execute("01_perception.ipynb", workspace)
    reports = workspace / "reports"
    for figure in ("fig1_scene.png", "fig2_perception.png", "class_balance.png"):
        assert (reports / "figures" / figure).stat().st_size > 5_000
    metrics = json.loads((reports / "metrics" / "class_balance.json").read_text())
    assert metrics["replay_exact"] is True
    assert set(metrics["traversable_share"]) >= {"forward", "left_60", "right_60"}
    assert (reports / "recordings" / "01_episode.rrd").stat().st_size > 10_000


def test_02_learning(workspace):
    execute("02_learning.ipynb", workspace)
    reports = workspace / "reports"
    metrics = json.loads((reports / "metrics" / "learning.json").read_text())
    assert [a["action"] for a in metrics["actions"]][:3] == ["forward", "left_20", "right_20"]
    for action in metrics["actions"]:
        assert 0.0 <= action["test_accuracy"] <= 1.0
        assert set(action["spread"]["test_accuracy"]) == {"mean", "std"}
    for figure in ("search_curves.png", "learning_curve.png", "ablation.png"):
        assert (reports / "figures" / figure).stat().st_size > 5_000
    assert (reports / "tables" / "learning_ablation.csv").exists()


def test_03_relevant_grids(workspace):
    execute("03_relevant_grids.ipynb", workspace)
    reports = workspace / "reports"
    metrics = json.loads((reports / "metrics" / "relevant_grids.json").read_text())
    assert len(metrics["actions"]) == 7
    assert (reports / "figures" / "fig4_relevant_grids.png").stat().st_size > 5_000


def test_04_wandering(workspace):
    execute("04_wandering.ipynb", workspace)
    reports = workspace / "reports"
    metrics = json.loads((reports / "metrics" / "wandering.json").read_text())
    assert list(metrics["controllers"]) == ["affordance", "oracle", "obstacle_avoidance", "random"]
    for entry in metrics["controllers"].values():
        assert entry["actions"]["mean"] == 3.0 and set(entry["distance_m"]) == {"mean", "std"}
    assert metrics["room"]["n_objects"] == 6 and metrics["wandering"]["n_rooms"] == 2
    economy = json.loads((reports / "metrics" / "economy.json").read_text())
    assert 0.0 < economy["scan_time_saving"] < 1.0 and economy["rays"]["full"] == 3600
    assert economy["decision_time"]["decisions"] == 6
    for figure in ("fig5_wandering.png", "wandering_comparison.png"):
        assert (reports / "figures" / figure).stat().st_size > 5_000
    assert (reports / "recordings" / "04_wandering.rrd").stat().st_size > 10_000
