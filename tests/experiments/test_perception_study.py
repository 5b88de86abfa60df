"""The perception study: its variants, the floor-bin share it reports, and results that do
not depend on the number of workers."""

import contextlib
import dataclasses
import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import TINY_PARAMS
from traversa.cli import main
from traversa.experiments import perception_study
from traversa.experiments.episodes import generate
from traversa.storage import dataset


def test_variants_are_central_and_one_plane_per_support(params):
    names = [v.name for v in perception_study.variants(params)]
    supports = params.perception_study.supports_m
    assert names == ["central"] + [f"plane {s * 100:g} cm" for s in supports]
    kinds = perception_study.variants(params)
    assert kinds[0].features.normals == "central"
    assert [v.features.normal_support_m for v in kinds[1:]] == list(supports)
    assert perception_study.default_variant(params) == "plane 4 cm"


def test_floor_bin_share_under_a_centimetre_of_noise(params):
    """The issue's target: at least 80% of an empty floor's pixels in the floor bin under
    1 cm of range noise with the default estimator; the central differences scatter."""
    plane = perception_study.floor_bin_share(params, params.features, 0.01, draws=2)
    central = perception_study.floor_bin_share(
        params, dataclasses.replace(params.features, normals="central"), 0.01, draws=2
    )
    noiseless = perception_study.floor_bin_share(params, params.features, 0.0, draws=1)
    assert plane >= 0.8 > 0.3 > central
    assert noiseless > 0.95


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory, tiny_params):
    root = tmp_path_factory.mktemp("study")
    shutil.copy(TINY_PARAMS, root / "params.yaml")
    generate(tiny_params, out_dir=root / tiny_params.episodes.out_dir, workers=1, progress=False)
    return root


def test_study_results_do_not_depend_on_the_workers(tiny_dataset, tiny_params):
    with contextlib.chdir(tiny_dataset):
        data = dataset.load_dataset(tiny_params.episodes.out_dir, tiny_params)
        tables = []
        for workers in (1, 2):
            study = dataclasses.replace(
                tiny_params.perception_study, workers=workers, out_dir=f"study_{workers}"
            )
            p = dataclasses.replace(tiny_params, perception_study=study)
            tables.append(perception_study.run_study(p, data, progress=False))
    one, two = (t.drop(columns=["feature_ms"]) for t in tables)
    pd.testing.assert_frame_equal(one, two)
    # The files hold no times, so they are the same bytes (DVC then keeps notebook 06).
    written = [(tiny_dataset / f"study_{w}" / "results.csv").read_bytes() for w in (1, 2)]
    assert written[0] == written[1] and b"feature_ms" not in written[0]
    times = perception_study.feature_times(tables[0])["ms_per_image"]
    assert sorted(times) == ["central", "plane 4 cm"]
    assert all(sorted(t) == ["0 mm", "10 mm"] and min(t.values()) > 0 for t in times.values())
    names = len(data.actions)
    assert len(one) == names * 2 * 2  # (central, plane 4 cm) x (0, 1 cm) x actions
    assert one["fig6_reality_accuracy"].between(0, 1).all()


def test_study_command_writes_its_tables(tiny_dataset, capsys):
    with contextlib.chdir(tiny_dataset):
        timings = ["--timings", "times/study.json"]
        assert main(["study", "--params", "params.yaml", "--quiet", *timings]) == 0
        assert (tiny_dataset / "data" / "perception_study" / "results.csv").exists()
        assert not (tiny_dataset / "data" / "perception_study" / "partial").exists()
        times = json.loads(Path("times/study.json").read_text())["ms_per_image"]
    out = capsys.readouterr().out
    assert "central" in out and "plane 4 cm" in out
    # The printed table's times are the file's (printed to 0.1 ms from the measured value,
    # the file rounded to 0.01 ms: the two roundings may differ by one step).
    row = next(line for line in out.splitlines() if line.split()[:2] == ["central", "0mm"])
    assert abs(float(row.split()[-1]) - times["central"]["0 mm"]) <= 0.05 + 0.005 + 1e-9
