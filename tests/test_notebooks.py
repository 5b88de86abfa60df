"""Every notebook runs under papermill with the tiny parameters and writes its outputs."""

import json
import shutil
from pathlib import Path

import papermill
import pytest

from tests.conftest import TINY_PARAMS
from traversa.episodes import generate

NOTEBOOKS = Path(__file__).parent.parent / "notebooks"


@pytest.fixture(scope="module")
def workspace(tmp_path_factory, tiny_params):
    """A folder laid out like the repository, with the tiny dataset generated."""
    root = tmp_path_factory.mktemp("workspace")
    shutil.copy(TINY_PARAMS, root / "params.yaml")
    (root / "dvc.yaml").write_text("stages: {}\n")
    generate(tiny_params, out_dir=root / tiny_params.episodes.out_dir, workers=1, progress=False)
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
