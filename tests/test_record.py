"""Episode recordings: a real two-action episode is written, read back and compared with
the simulator's outcomes; failed writes leave nothing behind."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from traversa.config import Params
from traversa.storage import recordings
from traversa.world.robot import make_actions
from traversa.world.scene import ObjectSpec
from traversa.world.sim import World

PARAMS = Params()
OBJECTS = [
    ObjectSpec("box", 0.3, 0.8, 0.0),
    ObjectSpec("sphere", 0.25, 0.7, 0.5),
]
N_POINTS = 30_000  # above MAX_CLOUD_POINTS, so the cloud must be strided down


@pytest.fixture(scope="module")
def episode():
    """Two actions run from the same start: forward into the box, left_40 past the sphere."""
    by_name = {a.name: a for a in make_actions(PARAMS.actions)}
    actions = [by_name["forward"], by_name["left_40"]]
    outcomes = []
    with World(PARAMS.world, PARAMS.robot) as world:
        for action in actions:
            world.reset(OBJECTS)
            initial_states = world.object_states()
            outcomes.append(world.run_action(action, PARAMS.actions.success_fraction, 8))
    rng = np.random.default_rng(0)
    points = rng.uniform(-4.0, 4.0, (N_POINTS, 3))
    return {
        "objects": OBJECTS,
        "range_image": np.full((360, 360), 4.0, np.float32),
        "points_world": points,
        "actions": actions,
        "outcomes": outcomes,
        "robot_params": PARAMS.robot,
        "initial_states": initial_states,
    }


@pytest.fixture(scope="module")
def rrd(episode, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "episode.rrd"
    recordings.record_episode(path, **episode)
    return path


def test_episode_has_both_outcomes(episode):
    # The scene must exercise a failure and a success, or the colour tests prove nothing.
    assert [o.success for o in episode["outcomes"]] == [False, True]


def test_file_verifies_and_leaves_no_temp_file(rrd):
    assert sorted(p.name for p in rrd.parent.iterdir()) == ["episode.rrd"]
    rerun_cli = Path(sys.executable).with_name("rerun")
    if not rerun_cli.exists() and shutil.which("rerun") is None:
        pytest.skip("no rerun CLI")
    cli = str(rerun_cli) if rerun_cli.exists() else "rerun"
    done = subprocess.run(
        [cli, "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr


def test_file_is_small(rrd):
    # 360x360 float32 image (0.5 MB) + 20k float32 points (0.24 MB) + ~70 pose samples.
    assert rrd.stat().st_size < 1_500_000


def test_entity_layout(rrd, episode):
    paths = recordings.read_entity_paths(rrd)
    expected = {
        recordings.WORLD,
        recordings.RANGE_IMAGE,
        recordings.CLOUD,
        recordings.ROBOT,
        recordings.ROBOT_BODY,
        recordings.LOG,
        "/world/objects/0_box",
        "/world/objects/1_sphere",
        "/world/trajectories/forward",
        "/world/trajectories/left_40",
        "/progress_m/forward",
        "/progress_m/left_40",
    }
    assert expected <= set(paths)
    # Scene row, then per action: a reset row and one row per sample.
    n_pose_rows = 1 + sum(1 + len(o.trajectory) for o in episode["outcomes"])
    assert paths[recordings.ROBOT] == n_pose_rows
    assert paths["/world/objects/0_box"] == n_pose_rows + 1  # + the static geometry
    assert paths[recordings.LOG] == 1 + 2 * len(episode["actions"])


def test_robot_positions_match_outcome_trajectories(rrd, episode):
    logged = np.array(recordings.read_column(rrd, recordings.ROBOT, "Transform3D:translation"))[
        :, 0
    ]
    expected = [[0.0, 0.0]]
    for outcome in episode["outcomes"]:
        expected += [[0.0, 0.0]] + outcome.trajectory[:, 1:3].tolist()
    np.testing.assert_allclose(logged[:, :2], expected, atol=1e-6)
    np.testing.assert_array_equal(logged[:, 2], 0.0)
    quats = np.array(recordings.read_column(rrd, recordings.ROBOT, "Transform3D:quaternion"))[:, 0]
    yaws = 2.0 * np.arctan2(quats[:, 2], quats[:, 3])
    last = episode["outcomes"][-1].trajectory
    np.testing.assert_allclose(yaws[-len(last) :], last[:, 3], atol=1e-5)


def test_object_poses_match_outcome_and_reset_per_action(rrd, episode):
    # The box is pushed by "forward", so its reset before left_40 is visible in the data.
    logged = np.array(
        recordings.read_column(rrd, "/world/objects/0_box", "Transform3D:translation")
    )
    logged = logged[:, 0]
    forward, left = episode["outcomes"]
    n = len(forward.trajectory)
    np.testing.assert_allclose(logged[2 : 2 + n], forward.object_trajectory[:, 0, :3], atol=1e-6)
    assert np.linalg.norm(logged[1 + n, :2] - logged[0, :2]) > 0.01  # moved by the push
    np.testing.assert_allclose(logged[2 + n], logged[0])  # reset before the next action
    np.testing.assert_allclose(logged[3 + n :], left.object_trajectory[:, 0, :3], atol=1e-6)


def _strip_rgb(path: Path, action_name: str) -> tuple[int, int, int]:
    (rgba,) = recordings.read_column(
        path, f"/world/trajectories/{action_name}", "LineStrips3D:colors"
    )[-1]
    return rgba >> 24, (rgba >> 16) & 0xFF, (rgba >> 8) & 0xFF


def test_trajectory_strips_end_at_end_pose_and_show_outcome(rrd, episode):
    for action, outcome in zip(episode["actions"], episode["outcomes"], strict=True):
        entity = f"/world/trajectories/{action.name}"
        (strip,) = recordings.read_column(rrd, entity, "LineStrips3D:strips")[-1]
        strip = np.array(strip)
        assert len(strip) == len(outcome.trajectory) + 2  # start + samples + end pose
        np.testing.assert_allclose(strip[-1, :2], outcome.end_pose[:2], atol=1e-6)
        want = recordings._SUCCESS_COLOR if outcome.success else recordings._FAILURE_COLOR
        assert _strip_rgb(rrd, action.name) == want


def test_given_success_labels_override_the_outcomes(episode, tmp_path):
    path = recordings.record_episode(tmp_path / "relabelled.rrd", **episode, success=[True, True])
    assert _strip_rgb(path, "forward") == recordings._SUCCESS_COLOR


def test_cloud_is_strided_float32(rrd, episode):
    (points,) = recordings.read_column(rrd, recordings.CLOUD, "Points3D:positions")
    stride = math.ceil(N_POINTS / recordings.MAX_CLOUD_POINTS)
    want = episode["points_world"][::stride].astype(np.float32)
    assert len(points) == len(want) <= recordings.MAX_CLOUD_POINTS
    np.testing.assert_array_equal(np.array(points, dtype=np.float32), want)


def test_range_image_is_stored_in_metres(rrd):
    ((buffer,),) = recordings.read_column(rrd, recordings.RANGE_IMAGE, "DepthImage:buffer")
    image = np.frombuffer(bytes(buffer), dtype=np.float32)
    assert image.size == 360 * 360
    np.testing.assert_array_equal(image, 4.0)
    assert recordings.read_column(rrd, recordings.RANGE_IMAGE, "DepthImage:meter") == [[1.0]]


def test_downsample_drops_non_finite_points():
    points = np.array([[0, 0, 0], [np.nan, 0, 0], [1, 1, 1], [2, 2, 2]], np.float32)
    np.testing.assert_array_equal(recordings.downsample(points, 2), [[0, 0, 0], [2, 2, 2]])


def test_rest_states_match_the_settled_simulator():
    objects = [
        ObjectSpec("box", 0.3, 1.0, 0.2, yaw_deg=30),
        ObjectSpec("cylinder_upright", 0.2, 1.0, -0.6, length=0.4),
        ObjectSpec("cylinder_lying", 0.2, 1.5, 0.6, yaw_deg=60, length=0.5),
    ]
    with World(PARAMS.world, PARAMS.robot) as world:
        world.reset(objects)
        settled = world.object_states()
    placed = recordings.rest_states(objects)
    np.testing.assert_allclose(placed[:, :3], settled[:, :3], atol=2e-3)
    # q and -q are the same rotation.
    dots = np.abs(np.sum(placed[:, 3:] * settled[:, 3:], axis=1))
    np.testing.assert_allclose(dots, 1.0, atol=1e-4)


def test_bad_range_image_fails_clearly_and_writes_nothing(episode, tmp_path):
    target = tmp_path / "bad.rrd"
    with pytest.raises(ValueError, match=r"range image: .*got shape \(360,\)"):
        recordings.record_episode(target, **{**episode, "range_image": np.zeros(360, np.float32)})
    assert list(tmp_path.iterdir()) == []


def test_outcome_without_samples_is_rejected(episode, tmp_path):
    with World(PARAMS.world, PARAMS.robot) as world:
        world.reset(OBJECTS)
        unrecorded = world.run_action(episode["actions"][0])
    outcomes = [unrecorded, episode["outcomes"][1]]
    with pytest.raises(ValueError, match="record_every > 0"):
        recordings.record_episode(tmp_path / "x.rrd", **{**episode, "outcomes": outcomes})
    assert list(tmp_path.iterdir()) == []


def test_crash_mid_write_keeps_the_previous_file(tmp_path):
    target = tmp_path / "keep.rrd"
    target.write_bytes(b"previous")
    with pytest.raises(RuntimeError, match="boom"), recordings.open_recording(target) as rec:
        recordings.set_time(rec, 0, 0.0)
        recordings.log_robot_pose(rec, (1.0, 2.0, 0.5))
        raise RuntimeError("boom")
    assert target.read_bytes() == b"previous"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.rrd"]


def test_lower_layer_writes_a_readable_recording(tmp_path):
    # The layer a wandering recorder reuses: several scans and poses on one timeline.
    target = tmp_path / "sub" / "wander.rrd"
    with recordings.open_recording(target, recording_id="wander") as rec:
        recordings.log_object_shapes(rec, OBJECTS)
        for i in range(3):
            recordings.set_time(rec, i, 0.5 * i)
            recordings.log_robot_pose(rec, (0.1 * i, 0.0, 0.0))
            recordings.log_object_poses(rec, OBJECTS, recordings.rest_states(OBJECTS))
            recordings.log_scan(rec, np.full((4, 6), 2.0), np.zeros((10, 3)))
    paths = recordings.read_entity_paths(target)
    assert paths[recordings.ROBOT] == 3 and paths[recordings.RANGE_IMAGE] == 3
    xs = [
        row[0][0]
        for row in recordings.read_column(target, recordings.ROBOT, "Transform3D:translation")
    ]
    np.testing.assert_allclose(xs, [0.0, 0.1, 0.2], atol=1e-7)
