"""Episodes: scenes drawn as documented, seeds that replay, datasets that are the same
bytes whatever the number of workers, and resuming that loses and duplicates nothing."""

import dataclasses
import json
import math

import numpy as np
import pytest

from traversa.experiments import episodes
from traversa.experiments.episodes import EpisodeRunner, episode_seeds, generate, sample_scene
from traversa.storage import dataset
from traversa.world.scene import robot_clearance, scene_from_dict

FILES = ("features.npz", "outcomes.parquet", "episodes.parquet", "meta.json")


def with_episodes(params, **changes):
    return dataclasses.replace(params, episodes=dataclasses.replace(params.episodes, **changes))


def test_scenes_follow_the_documented_distribution(params):
    rng = np.random.default_rng(3)
    s = params.scenes
    shapes = set()
    for _ in range(30):
        objects = sample_scene(rng, s, params.robot)
        assert len(objects) == s.n_objects
        for i, o in enumerate(objects):
            shapes.add(o.shape)
            assert s.size_min_m <= o.size <= s.size_max_m
            assert s.distance_min_m - 1e-3 <= math.hypot(o.x, o.y) <= s.distance_max_m + 1e-3
            assert abs(math.degrees(math.atan2(o.y, o.x))) <= s.bearing_deg + 1e-6
            assert robot_clearance(o, params.robot) >= s.gap_m - 1e-3
            for p in objects[:i]:
                gap = math.hypot(o.x - p.x, o.y - p.y) - o.footprint_radius() - p.footprint_radius()
                assert gap >= s.gap_m - 1e-3
    assert shapes == set(s.shapes)


def test_seeds_are_distinct_and_stable():
    seeds = episode_seeds(2007, 100)
    assert len(set(seeds.tolist())) == 100
    assert np.array_equal(seeds[:10], episode_seeds(2007, 10))
    assert not np.array_equal(seeds[:10], episode_seeds(2008, 10))


def test_dataset_is_the_same_bytes_with_1_and_2_workers(tiny_params, tmp_path):
    outs = []
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        generate(tiny_params, out_dir=out, workers=workers, progress=False)
        outs.append(out)
    for name in FILES:
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name
    assert not (outs[0] / "partial").exists()


def test_an_episode_replays_from_its_stored_seed(tiny_params, tmp_path):
    generate(tiny_params, out_dir=tmp_path, workers=1, progress=False)
    data = dataset.load_dataset(tmp_path, tiny_params)
    row = data.episodes.iloc[3]
    runner = EpisodeRunner(tiny_params)
    replay = runner.run(int(row["seed"]))
    runner.close()
    assert scene_from_dict(json.loads(row["scene"])) == replay.objects
    assert np.array_equal(data.features[3], replay.features)
    assert np.array_equal(data.labels[3], replay.success)


def test_resume_after_interruption_loses_and_duplicates_nothing(tiny_params, tmp_path, monkeypatch):
    reference = tmp_path / "reference"
    generate(tiny_params, out_dir=reference, workers=2, progress=False)

    out = tmp_path / "interrupted"
    real_run_chunk = episodes._chunk_arrays
    calls = []

    def run_chunk_then_die(runner, task):
        if len(calls) == 2:
            raise KeyboardInterrupt  # killed while on the third chunk
        calls.append(task[0])
        return real_run_chunk(runner, task)

    monkeypatch.setattr(episodes, "_chunk_arrays", run_chunk_then_die)
    with pytest.raises(KeyboardInterrupt):
        generate(tiny_params, out_dir=out, workers=1, progress=False)
    assert sorted(p.name for p in (out / "partial").glob("chunk_*.npz")) == [
        "chunk_00000.npz",
        "chunk_00001.npz",
    ]
    assert not (out / "meta.json").exists()
    # A half-written temp file left by the kill is ignored.
    (out / "partial" / ".chunk_00002.npz.x.tmp").write_bytes(b"PK\x03\x04garbage")

    calls.clear()
    monkeypatch.setattr(
        episodes,
        "_chunk_arrays",
        lambda runner, task: calls.append(task[0]) or real_run_chunk(runner, task),
    )
    generate(tiny_params, out_dir=out, workers=1, progress=False)
    assert calls == [2]  # only the unfinished chunk ran again
    for name in FILES:
        assert (reference / name).read_bytes() == (out / name).read_bytes(), name
    assert not (out / "partial").exists()


def test_resume_refuses_chunks_made_with_other_params(tiny_params, tmp_path):
    partial = tmp_path / "partial"
    partial.mkdir()
    (partial / "fingerprint.txt").write_text("0123456789abcdef\n")
    with pytest.raises(dataset.DatasetError, match="other parameters"):
        generate(tiny_params, out_dir=tmp_path, workers=1, progress=False)


def test_truncated_dataset_file_is_one_clear_error(tiny_params, tmp_path):
    generate(tiny_params, out_dir=tmp_path, workers=1, progress=False)
    path = tmp_path / "features.npz"
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(dataset.DatasetError, match="features.npz: truncated or corrupt"):
        dataset.load_dataset(tmp_path, tiny_params)


def test_class_balance_is_reported(tiny_params, tmp_path):
    meta = generate(tiny_params, out_dir=tmp_path, workers=1, progress=False)
    data = dataset.load_dataset(tmp_path, tiny_params)
    for i, name in enumerate(data.actions):
        assert meta["afforded_share"][name] == pytest.approx(data.labels[:, i].mean(), abs=1e-4)


def test_a_one_worker_generation_gives_the_callers_blas_threads_back(tiny_params, tmp_path):
    from threadpoolctl import threadpool_info

    def blas_threads():
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    before = blas_threads()
    generate(tiny_params, out_dir=tmp_path / "d", workers=1, progress=False)
    assert blas_threads() == before


@pytest.mark.parametrize("grid_px", [4, 6, 15])
def test_stored_counts_read_back_as_the_features_own_float32_shares(params, grid_px):
    """The loader's table of the 256 shares gives the bits of count / pixels computed in
    float64 and rounded, as compute_features makes them, for every count."""
    feats = dataclasses.replace(params.features, grid_px=grid_px)
    counts = np.arange(grid_px**2 + 1, dtype=np.uint8).reshape(1, -1)
    shares = dataset.counts_to_shares(counts, feats)
    direct = (counts.astype(np.float64) / grid_px**2).astype(np.float32)
    assert shares.dtype == np.float32 and np.array_equal(
        shares.view(np.uint32), direct.view(np.uint32)
    )
    assert np.array_equal(dataset.shares_to_counts(shares, feats), counts)
