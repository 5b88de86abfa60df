"""The missing-data study: each condition makes the view it says, the answers do not
depend on the workers, the verdicts can fail, and the command writes its reports."""

import contextlib
import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.conftest import TINY_PARAMS, committed_params
from traversa.cli import main
from traversa.experiments import missing_data
from traversa.experiments.episodes import generate
from traversa.perception import scanner
from traversa.storage import dataset

P = committed_params()


@pytest.fixture(scope="module")
def scan(world):
    """A training scene's noiseless and noisy scans."""
    from tests import helpers_scans

    world.reset(helpers_scans.training_scene(P, 3))
    rng = np.random.default_rng(0)
    clean, noisy = scanner.scan_noise_levels(world, P.scanner, [(0.0, None), (0.01, rng)])
    return clean, noisy, float(world.scanner_pose()[0][2])


def condition(kind: str) -> missing_data.Condition:
    return next(c for c in missing_data.conditions(P) if c.kind == kind)


def test_lost_echoes_are_unknown_where_the_floor_is_in_range_and_misses_read_as_misses(scan):
    clean, noisy, height = scan
    hit = ~scanner.miss_mask(clean, P.scanner)
    lost = missing_data.Condition("lost 5%", "lost", 0.05)
    image = missing_data.view(lost, clean, noisy, np.random.default_rng(1), P, height)
    reach = scanner.floor_reach(P.scanner, height)
    assert np.isnan(image[hit]).mean() == pytest.approx(0.05 * reach[hit].mean(), abs=0.005)
    assert not np.isnan(image[~reach]).any()
    as_miss = dataclasses.replace(lost, kind="lost_as_miss")
    read = missing_data.view(as_miss, clean, noisy, np.random.default_rng(1), P, height)
    assert not np.isnan(read).any()
    assert scanner.miss_mask(read, P.scanner)[hit].mean() == pytest.approx(0.05, abs=0.005)
    np.testing.assert_array_equal(np.isnan(image), scanner.miss_mask(read, P.scanner) & hit & reach)


def test_a_decimated_cloud_a_row_subset_and_a_camera_make_their_views(scan):
    clean, noisy, height = scan
    hit = ~scanner.miss_mask(clean, P.scanner)
    rng = np.random.default_rng(2)
    sparse = missing_data.view(condition("sparse"), clean, noisy, rng, P, height)
    rows = missing_data.view(condition("rows"), clean, noisy, rng, P, height)
    # The gaps filled where a surface lies on both sides: most of the hits come back.
    for image, least in ((sparse, 0.4), (rows, 0.9)):
        back = hit & ~np.isnan(image) & ~scanner.miss_mask(image, P.scanner)
        assert back[hit].mean() > least
        assert np.percentile(np.abs(image[back] - clean[back]), 99) < 0.05
    camera = missing_data.view(condition("camera"), clean, noisy, rng, P, height)
    view = missing_data.camera_view(P.scanner, tuple(P.missing_data.camera_fov_deg))
    assert np.isnan(camera[~view]).all() and not np.isnan(camera[view]).any()
    assert 0.1 < view.mean() < 0.3  # 87 x 58 deg of a 180 x 165.6 deg scan


@pytest.fixture(scope="module")
def tiny_root(tmp_path_factory, tiny_params):
    root = tmp_path_factory.mktemp("missing")
    shutil.copy(TINY_PARAMS, root / "params.yaml")
    generate(tiny_params, out_dir=root / tiny_params.episodes.out_dir, workers=1, progress=False)
    with contextlib.chdir(root):
        assert main(["learn", "--params", "params.yaml"]) == 0
        deployed = Path(tiny_params.experience.models_path)
        deployed.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(tiny_params.learning.models_path, deployed)
    return root


def test_the_answers_do_not_depend_on_the_workers(tiny_root, tiny_params):
    with contextlib.chdir(tiny_root):
        data = dataset.load_dataset(tiny_params.episodes.out_dir, tiny_params)
        paths = {"paper": tiny_params.learning.models_path}
        tables = [
            missing_data.run_study(
                missing_data.with_params(tiny_params, workers=w), data, paths, False, chunk=2
            )[0]
            for w in (1, 2)
        ]
    pd.testing.assert_frame_equal(*tables)
    names = [c.name for c in missing_data.conditions(tiny_params)]
    assert tables[0].condition.unique().tolist() == names
    dense = tables[0][tables[0].condition == "dense"]
    assert (dense.same_as_dense == dense.n).all() and (dense.unknown == 0).all()


def test_the_command_writes_its_table_metrics_and_times(tiny_root, capsys):
    with contextlib.chdir(tiny_root):
        args = ["missing", "--params", "params.yaml", "--quiet", "--table", "out/t.csv"]
        args += ["--metrics", "out/m.json", "--timings", "out/times.json"]
        assert main(args) == 0
        table = pd.read_csv("out/t.csv")
        metrics = json.loads(Path("out/m.json").read_text())
        times = json.loads(Path("out/times.json").read_text())["feature_ms_per_image"]
    assert sorted(metrics["models"]) == ["deployed", "paper"]
    assert set(metrics["models"]["paper"]["verdicts"]) == set(missing_data.TARGETS)
    assert set(times) == set(table.condition) and min(times.values()) > 0
    assert "feature_ms" not in table.columns
    assert "paper: sparse clouds:" in capsys.readouterr().out


def _summary(**accuracy) -> tuple[pd.DataFrame, pd.DataFrame]:
    """A one-action study whose conditions score ``accuracy`` (name: share)."""
    rows = []
    for name, (kind, acc, unknown, same, known_share) in accuracy.items():
        n = 100
        rows.append(
            {"models": "m", "condition": name, "kind": kind, "action": "forward", "n": n,
             "true_pos": round(acc * n), "true_neg": 0, "false_pos": n - round(acc * n),
             "false_neg": 0, "afforded_labels": round(acc * n), "unknown": round(unknown * n),
             "same_as_dense": round(same * n), "afforded_where_dense_not": 0,
             "known_share": known_share}
        )  # fmt: skip
    table = pd.DataFrame(rows)
    return missing_data.summary(table), table


@pytest.mark.parametrize(("noisy_accuracy", "holds"), [(0.93, True), (0.90, False), (0.88, False)])
def test_the_lost_echo_verdict_can_fail(noisy_accuracy, holds):
    summary, table = _summary(
        dense=("dense", 0.94, 0, 1, 1.0),
        **{"lost 2% + 10 mm noise": ("lost", noisy_accuracy, 0, 0.9, 1.0)},
        **{"lost 5%": ("lost", 0.9, 0, 0.9, 1.0)},
        **{"cloud": ("sparse", 0.9, 0.2, 0.7, 1.0)},
        camera=("camera", 0.5, 0.5, 0.4, 0.3),
    )
    verdicts = missing_data.verdicts(summary, table, "m")
    assert verdicts["lost echoes + noise"]["holds"] is holds
    assert verdicts["lost echoes, the largest share"]["holds"] is True
    assert verdicts["sparse clouds"]["holds"] is False  # 20% unknown
    assert verdicts["depth camera"]["holds"] is False  # 90% dense or unknown
