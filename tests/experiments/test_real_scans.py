"""Notebook 06's "real scans in" (traversa.experiments.real_scans.real_scan_study), on the tiny
parameters: a raised, tilted scanner's scan in the reality profile, written in every
format, gives one image and one set of decisions from each; levelling finds the pose;
the truth and the level scan are the experiment's; a wrong height given instead of the
fit shows in the reported pose and moves the decisions away from the level scan's."""

import dataclasses

import numpy as np
import pytest

from tests.helpers_scans import TILTS_DEG
from traversa.experiments import real_scans as synthetic
from traversa.experiments import sim_to_real
from traversa.experiments.real_scans import FORMATS, LEVEL_SCAN, NOT_LEVELLED, TRUTH, RealScanner
from traversa.learning.models import AffordanceModel, ModelSet
from traversa.perception import features, scanner
from traversa.perception.clouds.cloud_formats import read_point_cloud
from traversa.perception.clouds.levelling import ScannerPose
from traversa.perception.tilt import tilt_rotation
from traversa.world.sim import World

#: The real scanner: 10 cm up, tilted down and to the right, a SICK's 0.5 degree steps.
REAL = RealScanner(synthetic.RAISE_M, pitch_deg=4.0, roll_deg=-3.0, step_deg=(0.5, 0.5))
#: The first Fig. 6 placement and the first office object.
INDICES = (0, 1)


@pytest.fixture(scope="module")
def steady(tiny_params):
    """The tiny parameters with the profile's per-scan tilt off, so that the level scan
    is level and the levelled real scan can be held against it (all else: the profile)."""
    return dataclasses.replace(
        tiny_params, reality=dataclasses.replace(tiny_params.reality, tilt_std_deg=0.0)
    )


def floor_models(params) -> ModelSet:
    """Seven hand-made models, each decision the mean (one the minimum) range of a grid of
    the floor ahead: values that move with the floor's ranges, so with the pose."""
    table = features.feature_index_table(params.scanner, params.features)
    bottom = int(table["grid_row"].max())
    cells = [(bottom, 2), (bottom, 1), (bottom, 3), (bottom - 1, 2), (bottom - 1, 1)]
    cells += [(bottom - 1, 3), (bottom, 2)]
    kinds = ["mean"] * 6 + ["min"]
    models = []
    for (row, col), kind, name, heading in zip(
        cells, kinds, params.actions.names, params.actions.headings_deg, strict=True
    ):
        pick = (table["grid_row"] == row) & (table["grid_col"] == col) & (table["kind"] == kind)
        index = np.array([int(table.index[pick][0])])
        models.append(
            AffordanceModel(name, heading, index, np.zeros(1), np.ones(1), np.ones(1), -0.5)
        )
    return ModelSet(tuple(models), len(table))


@pytest.fixture(scope="module")
def placements(steady):
    return sim_to_real.fig6_placements(steady) + sim_to_real.office_placements(steady)


@pytest.fixture(scope="module")
def levelled(steady, placements):
    return synthetic.real_scan_study(steady, floor_models(steady), placements, INDICES, REAL)


def values(result, placement: int, source: str) -> np.ndarray:
    d = result.decisions
    return d[(d["placement"] == placement) & (d["source"] == source)]["decision"].to_numpy()


def mean_range_difference(a: np.ndarray, b: np.ndarray, params) -> float:
    """Mean |a - b| over the pixels both images hit (neither a miss nor unknown)."""
    both = ~scanner.miss_mask(a, params.scanner) & ~scanner.miss_mask(b, params.scanner)
    both &= ~np.isnan(a) & ~np.isnan(b)
    return float(np.abs(a.astype(np.float64) - b)[both].mean())


def test_every_format_gives_the_same_image_and_decisions(levelled):
    assert synthetic.formats_agree(levelled)
    for i in INDICES:
        reference = values(levelled, i, ".npy")
        for fmt in FORMATS:
            # uos goes through centimetres, ascii through text: equal up to rounding.
            np.testing.assert_allclose(values(levelled, i, fmt), reference, rtol=0, atol=1e-6)
    t = levelled.table
    assert list(t["format"]) == list(FORMATS) * len(INDICES)
    measured = ["height_error_mm", "pitch_error_deg", "roll_error_deg", "empty_px_after_fill"]
    spread = t.groupby("placement")[measured].agg(lambda c: c.max() - c.min())
    assert (spread.to_numpy() < 1e-6).all()


def test_levelling_finds_the_raised_tilted_scanners_pose(levelled):
    t = levelled.table
    assert t["height_error_mm"].abs().max() < 5.0
    assert t["pitch_error_deg"].abs().max() < 0.2 and t["roll_error_deg"].abs().max() < 0.2
    assert (t["points"] > 10_000).all()
    # Filling never empties a pixel; the sky stays empty.
    assert (t["empty_px_after_fill"] <= t["empty_px_before_fill"]).all()
    assert (t["empty_px_after_fill"] > 0).all()


def test_a_wrong_height_given_shows_in_the_pose_and_the_decisions(steady, placements, levelled):
    """--scanner-height at the model's height (the raise forgotten), the tilt right: the
    table reports the height 10 cm off, and the image and the decisions move away from
    the level scan's, where the fitted pose keeps them near it."""
    wrong = ScannerPose(steady.robot.scanner_height_m, REAL.pitch_deg, REAL.roll_deg)
    models = floor_models(steady)
    given = synthetic.real_scan_study(steady, models, placements, INDICES, REAL, pose=wrong)
    assert given.table["height_error_mm"].to_numpy() == pytest.approx(-1e3 * REAL.raise_m, abs=5)
    for i in INDICES:
        level = values(levelled, i, LEVEL_SCAN)
        np.testing.assert_array_equal(values(given, i, LEVEL_SCAN), level)  # the same draw
        fitted = np.abs(values(levelled, i, ".npy") - level).max()
        off = np.abs(values(given, i, ".npy") - level).max()
        assert off > 1.5 * fitted, (off, fitted)
        images = levelled.images[i]
        near = mean_range_difference(
            images["real scan, levelled and filled"], images[LEVEL_SCAN], steady
        )
        far = mean_range_difference(
            given.images[i]["real scan, posed and filled"], images[LEVEL_SCAN], steady
        )
        assert far > 1.5 * near, (far, near)


def test_the_truth_and_the_level_scan_are_the_experiments(steady, placements, levelled):
    """The first reality-profile draw of ``run_experiment``: the same scan and physics."""
    models = floor_models(steady)
    with World(steady.world, steady.robot) as world:
        for i in INDICES:
            rng = sim_to_real.placement_rng(steady.sim_to_real.seed, "reality", i, 0)
            run = sim_to_real.run_placement(
                world, steady, models, placements[i], steady.reality, rng
            )
            np.testing.assert_array_equal(values(levelled, i, LEVEL_SCAN), run.decisions)
            np.testing.assert_array_equal(levelled.images[i][LEVEL_SCAN], run.image)
            d = levelled.decisions
            truth = d[(d["placement"] == i) & (d["source"] == TRUTH)]["afforded"].to_numpy()
            np.testing.assert_array_equal(truth, run.truth)


def test_the_decisions_table_and_the_metrics(steady, levelled):
    table = synthetic.afforded_table(levelled)
    sources = [TRUTH, LEVEL_SCAN, "every format", NOT_LEVELLED]
    assert list(table.index.get_level_values("source")) == sources * len(INDICES)
    assert list(table.columns) == list(steady.actions.names)
    assert set(np.unique(table.to_numpy())) <= {"+", "-"}
    m = synthetic.real_scan_metrics(levelled)
    assert m["placements"] == len(INDICES) and m["formats"] == list(FORMATS)
    assert m["every_format_same_decisions"] is True
    assert m["max_abs_height_error_mm"] < 5.0
    for key in (
        "agreement_with_truth",
        "agreement_with_level_scan",
        "level_scan_agreement_with_truth",
        "not_levelled_agreement_with_level_scan",
    ):
        assert 0.0 <= m[key] <= 1.0
    t = levelled.table
    assert m["agreement_with_level_scan"] == pytest.approx(
        t["agree_level_scan"].sum() / t["actions"].sum(), abs=1e-4
    )


def test_a_real_scanner_at_the_models_pose_records_the_models_scan(steady, placements):
    """No raise, no tilt, the model's grid, no profile: the cloud is the scan's own points."""
    with World(steady.world, steady.robot) as world:
        world.reset(list(placements[0].objects))
        expected = scanner.scan_points(scanner.scan(world, steady.scanner), steady.scanner)
        points, tilt = synthetic.record_cloud(world, steady, RealScanner(0.0))
    np.testing.assert_array_equal(points, expected)
    np.testing.assert_array_equal(tilt, np.eye(3))


@pytest.mark.parametrize(("pitch", "roll"), TILTS_DEG)
def test_the_true_pose_of_a_tilt_and_of_a_tilt_on_a_tilt(pitch, roll):
    pose = synthetic.true_pose(0.52, tilt_rotation(pitch, roll))
    assert (pose.height_m, pose.pitch_deg, pose.roll_deg) == pytest.approx((0.52, pitch, roll))
    # A small tilt on the mount's: about the sum (exactly so for pitch alone).
    both = tilt_rotation(pitch, roll) @ tilt_rotation(0.5, -0.3)
    pose = synthetic.true_pose(0.52, both)
    assert pose.pitch_deg == pytest.approx(pitch + 0.5, abs=0.05)
    assert pose.roll_deg == pytest.approx(roll - 0.3, abs=0.05)


def test_the_formats_are_every_one_read_input_knows(tmp_path):
    points = np.array([[1.0, 0.5, -0.4], [2.0, -0.25, 0.1], [1.5, 0.0, 0.0]])
    paths = synthetic.write_formats(points, tmp_path / "made")
    assert {p.suffix for p in paths.values()} == {".3d", ".pcd", ".ply", ".npy"}
    assert len(set(paths.values())) == len(FORMATS)
    for path in paths.values():
        np.testing.assert_allclose(read_point_cloud(path), points, rtol=0, atol=1e-12)
