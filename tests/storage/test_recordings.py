"""Recordings: a real two-action episode (notebook 01's), two sim-to-real placements (06's)
and a four-decision wander (04's) are written, read back and compared with the
simulator's outcomes and the scenes; every file holds its blueprint and is compacted;
failed writes leave nothing behind."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from tests import helpers_recordings
from tests.conftest import committed_params
from traversa.experiments.sim_to_real import Placement, PlacementResult
from traversa.storage import placement_views, recording_views, recordings, wander_views
from traversa.world.robot import make_actions, turn_in_place
from traversa.world.scene import ObjectSpec
from traversa.world.sim import World

PARAMS = committed_params()
OBJECTS = [
    ObjectSpec("box", 0.3, 0.8, 0.0),
    ObjectSpec("sphere", 0.25, 0.7, 0.5),
]
N_POINTS = 30_000  # above MAX_CLOUD_POINTS, so the cloud must be strided down
MAX_RANGE_M = PARAMS.scanner.max_range_m


def range_image(shape=(360, 360)) -> np.ndarray:
    """No returns (the scanner's range) in the upper half, returns at 1.5 m below."""
    image = np.full(shape, MAX_RANGE_M, np.float32)
    image[shape[0] // 2 :] = 1.5
    return image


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
        "range_image": range_image(),
        "points_world": points,
        "actions": actions,
        "outcomes": outcomes,
        "robot_params": PARAMS.robot,
        "initial_states": initial_states,
    }


@pytest.fixture(scope="module")
def rrd(episode, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "episode.rrd"
    recording_views.record_episode(path, **episode)
    return path


def test_episode_has_both_outcomes(episode):
    # The scene must exercise a failure and a success, or the colour tests prove nothing.
    assert [o.success for o in episode["outcomes"]] == [False, True]


def _rerun_verify(path: Path) -> subprocess.CompletedProcess:
    rerun_cli = Path(sys.executable).with_name("rerun")
    if not rerun_cli.exists() and shutil.which("rerun") is None:
        pytest.skip("no rerun CLI")
    cli = str(rerun_cli) if rerun_cli.exists() else "rerun"
    done = subprocess.run(
        [cli, "rrd", "verify", str(path)], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    return done


def test_file_verifies_and_leaves_no_temp_file(rrd):
    assert sorted(p.name for p in rrd.parent.iterdir()) == ["episode.rrd"]
    _rerun_verify(rrd)


def test_file_is_small(rrd):
    # 360x360 float32 image (0.5 MB) + 20k float32 points (0.24 MB) + ~70 pose samples.
    assert rrd.stat().st_size < 1_500_000


def test_entity_layout(rrd, episode):
    paths = helpers_recordings.read_entity_paths(rrd)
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
    logged = np.array(
        helpers_recordings.read_column(rrd, recordings.ROBOT, "Transform3D:translation")
    )[:, 0]
    expected = [[0.0, 0.0]]
    for outcome in episode["outcomes"]:
        expected += [[0.0, 0.0]] + outcome.trajectory[:, 1:3].tolist()
    np.testing.assert_allclose(logged[:, :2], expected, atol=1e-6)
    np.testing.assert_array_equal(logged[:, 2], 0.0)
    quats = np.array(
        helpers_recordings.read_column(rrd, recordings.ROBOT, "Transform3D:quaternion")
    )[:, 0]
    yaws = 2.0 * np.arctan2(quats[:, 2], quats[:, 3])
    last = episode["outcomes"][-1].trajectory
    np.testing.assert_allclose(yaws[-len(last) :], last[:, 3], atol=1e-5)


def test_object_poses_match_outcome_and_reset_per_action(rrd, episode):
    # The box is pushed by "forward", so its reset before left_40 is visible in the data.
    logged = np.array(
        helpers_recordings.read_column(rrd, "/world/objects/0_box", "Transform3D:translation")
    )
    logged = logged[:, 0]
    forward, left = episode["outcomes"]
    n = len(forward.trajectory)
    np.testing.assert_allclose(logged[2 : 2 + n], forward.object_trajectory[:, 0, :3], atol=1e-6)
    assert np.linalg.norm(logged[1 + n, :2] - logged[0, :2]) > 0.01  # moved by the push
    np.testing.assert_allclose(logged[2 + n], logged[0])  # reset before the next action
    np.testing.assert_allclose(logged[3 + n :], left.object_trajectory[:, 0, :3], atol=1e-6)


def _rgb(rgba: int) -> tuple[int, int, int]:
    return rgba >> 24, (rgba >> 16) & 0xFF, (rgba >> 8) & 0xFF


def _strip(path: Path, action_name: str, component: str, root=recordings.TRAJECTORIES):
    return helpers_recordings.read_column(
        path, f"{root}/{action_name}", f"LineStrips3D:{component}"
    )[-1]


def test_trajectory_strips_end_at_end_pose_in_the_actions_colour(rrd, episode):
    for action, outcome in zip(episode["actions"], episode["outcomes"], strict=True):
        (strip,) = _strip(rrd, action.name, "strips")
        strip = np.array(strip)
        assert len(strip) == len(outcome.trajectory) + 2  # start + samples + end pose
        np.testing.assert_allclose(strip[-1, :2], outcome.end_pose[:2], atol=1e-6)
        (rgba,) = _strip(rrd, action.name, "colors")
        assert _rgb(rgba) == recording_views.ACTION_COLORS[action.name]
        verdict = "success" if outcome.success else "stopped"
        # The label at the path's end, not at its start, where every path begins.
        end = f"{recordings.TRAJECTORIES}/{action.name}/end"
        assert helpers_recordings.read_column(rrd, end, "Points3D:labels") == [
            [f"{action.name}: {verdict}"]
        ]
        ((xyz,),) = helpers_recordings.read_column(rrd, end, "Points3D:positions")
        np.testing.assert_allclose(xyz[:2], outcome.end_pose[:2], atol=1e-6)
        assert (
            helpers_recordings.read_column(
                rrd, f"{recordings.TRAJECTORIES}/{action.name}", "LineStrips3D:labels"
            )
            == []
        )
        want = (
            recording_views._SUCCESS_RADIUS_M
            if outcome.success
            else recording_views._FAILURE_RADIUS_M
        )
        assert _strip(rrd, action.name, "radii") == [pytest.approx(want)]


def test_given_success_labels_override_the_outcomes(episode, tmp_path):
    path = recording_views.record_episode(
        tmp_path / "relabelled.rrd", **episode, success=[True, True]
    )
    end = f"{recordings.TRAJECTORIES}/forward/end"
    assert helpers_recordings.read_column(path, end, "Points3D:labels") == [["forward: success"]]


def test_cloud_is_strided_float32(rrd, episode):
    (points,) = helpers_recordings.read_column(rrd, recordings.CLOUD, "Points3D:positions")
    stride = math.ceil(N_POINTS / recordings.MAX_CLOUD_POINTS)
    want = episode["points_world"][::stride].astype(np.float32)
    assert len(points) == len(want) <= recordings.MAX_CLOUD_POINTS
    np.testing.assert_array_equal(np.array(points, dtype=np.float32), want)


def _stored_image(path: Path, shape) -> np.ndarray:
    ((buffer,),) = helpers_recordings.read_column(
        path, recordings.RANGE_IMAGE, "DepthImage:buffer"
    )[-1:]
    return np.frombuffer(bytes(buffer), dtype=np.float32).reshape(shape)


def test_range_image_is_in_metres_with_no_returns_as_no_data(rrd, episode):
    image = _stored_image(rrd, (360, 360))
    misses = episode["range_image"] >= MAX_RANGE_M
    assert misses.any() and (~misses).any()
    assert np.isnan(image[misses]).all()  # not stored as 4 m returns
    np.testing.assert_array_equal(image[~misses], episode["range_image"][~misses])
    assert helpers_recordings.read_column(rrd, recordings.RANGE_IMAGE, "DepthImage:meter") == [
        [1.0]
    ]
    # A fixed colour scale: the same colour is the same range in every scan.
    depth_range = helpers_recordings.read_column(
        rrd, recordings.RANGE_IMAGE, "DepthImage:depth_range"
    )
    assert depth_range == [[[0.0, MAX_RANGE_M]]]


def test_default_range_is_the_committed_scanners():
    # Notebook 01 records without passing the scanner's range: the default must be it.
    assert recordings.DEFAULT_MAX_RANGE_M == MAX_RANGE_M


def test_action_colours_are_distinct_and_colour_blind_safe():
    names = PARAMS.actions.names
    colours = [recording_views.action_color(n, i) for i, n in enumerate(names)]
    assert set(names) <= set(recording_views.ACTION_COLORS)
    assert len(set(colours)) == len(names)
    assert set(colours) <= set(recording_views.OKABE_ITO.values())


def test_episode_opens_with_its_layout(rrd):
    blueprint = helpers_recordings.read_blueprint(rrd)
    assert blueprint["auto_layout"] is False and blueprint["auto_views"] is False
    assert blueprint["timeline"] == recordings.SIM_TIME
    assert {(v["class"], v["origin"]) for v in blueprint["views"]} == {
        ("3D", recordings.WORLD),
        ("2D", recordings.RANGE_IMAGE),
        ("TimeSeries", recordings.PROGRESS),
        ("TextLog", recordings.LOG),
    }


def test_episode_objects_stand_where_the_scene_puts_them(rrd, episode):
    states = episode["initial_states"]
    n_rows = 1 + sum(1 + len(o.trajectory) for o in episode["outcomes"])
    for i, spec in enumerate(OBJECTS):
        entity = recording_views.object_entity(i, spec)
        xyz = np.array(helpers_recordings.read_column(rrd, entity, "Transform3D:translation"))[:, 0]
        quat = np.array(helpers_recordings.read_column(rrd, entity, "Transform3D:quaternion"))[:, 0]
        assert len(xyz) == n_rows
        np.testing.assert_allclose(xyz[0], states[i, :3], atol=1e-6)  # the scan's row
        np.testing.assert_allclose(quat[0], states[i, 3:], atol=1e-6)


def test_progress_plot_has_action_colours_and_a_zero_line(rrd, episode):
    for action in episode["actions"]:
        entity = f"{recordings.PROGRESS}/{action.name}"
        ((rgba,),) = helpers_recordings.read_column(rrd, entity, "SeriesLines:colors")
        assert _rgb(rgba) == recording_views.ACTION_COLORS[action.name]
    zero = f"{recordings.PROGRESS}/{recordings.ZERO}"
    assert helpers_recordings.read_column(rrd, zero, "Scalars:scalars") == [[0.0], [0.0]]


def _chunks_per_entity(path: Path) -> dict[str, int]:
    """Chunks holding each (entity, timelines, component): 1 in a compacted file (rerun
    keeps rows on different timelines, and may keep an entity's archetypes, in separate
    chunks; never one component's rows on the same timelines)."""
    counts: dict[str, int] = {}
    for chunk in RrdReader(path).stream():
        kind = ",".join(sorted(chunk.timeline_names)) or "static"
        for name in chunk.to_record_batch().schema.names:
            if ":" in name:  # a component column, not a row id or a timeline
                key = f"{chunk.entity_path} {kind} {name}"
                counts[key] = counts.get(key, 0) + 1
    return counts


def test_files_are_compacted(tmp_path):
    # Flushing after every row writes one chunk per row; the file must hold one.
    target = tmp_path / "many.rrd"
    with recordings.open_recording(target) as rec:
        for i in range(200):
            recordings.set_time(rec, 0.01 * i)
            rec.log("/series", rr.Scalars(float(i)))
            rec.flush()
    assert _chunks_per_entity(target)["/series sim_time Scalars:scalars"] == 1
    assert helpers_recordings.read_column(target, "/series", "Scalars:scalars") == [
        [float(i)] for i in range(200)
    ]


def test_episode_file_is_compacted(rrd):
    assert max(_chunks_per_entity(rrd).values()) == 1


def test_downsample_drops_non_finite_points():
    points = np.array([[0, 0, 0], [np.nan, 0, 0], [1, 1, 1], [2, 2, 2]], np.float32)
    np.testing.assert_array_equal(recording_views.downsample(points, 2), [[0, 0, 0], [2, 2, 2]])


def test_rest_states_match_the_settled_simulator():
    objects = [
        ObjectSpec("box", 0.3, 1.0, 0.2, yaw_deg=30),
        ObjectSpec("cylinder_upright", 0.2, 1.0, -0.6, length=0.4),
        ObjectSpec("cylinder_lying", 0.2, 1.5, 0.6, yaw_deg=60, length=0.5),
    ]
    with World(PARAMS.world, PARAMS.robot) as world:
        world.reset(objects)
        settled = world.object_states()
    placed = recording_views.rest_states(objects)
    np.testing.assert_allclose(placed[:, :3], settled[:, :3], atol=2e-3)
    # q and -q are the same rotation.
    dots = np.abs(np.sum(placed[:, 3:] * settled[:, 3:], axis=1))
    np.testing.assert_allclose(dots, 1.0, atol=1e-4)


def test_bad_range_image_fails_clearly_and_writes_nothing(episode, tmp_path):
    target = tmp_path / "bad.rrd"
    with pytest.raises(ValueError, match=r"range image: .*got shape \(360,\)"):
        recording_views.record_episode(
            target, **{**episode, "range_image": np.zeros(360, np.float32)}
        )
    assert list(tmp_path.iterdir()) == []


def test_outcome_without_samples_is_rejected(episode, tmp_path):
    with World(PARAMS.world, PARAMS.robot) as world:
        world.reset(OBJECTS)
        unrecorded = world.run_action(episode["actions"][0])
    outcomes = [unrecorded, episode["outcomes"][1]]
    with pytest.raises(ValueError, match="record_every > 0"):
        recording_views.record_episode(tmp_path / "x.rrd", **{**episode, "outcomes": outcomes})
    assert list(tmp_path.iterdir()) == []


def test_crash_mid_write_keeps_the_previous_file(tmp_path):
    target = tmp_path / "keep.rrd"
    target.write_bytes(b"previous")
    with pytest.raises(RuntimeError, match="boom"), recordings.open_recording(target) as rec:
        recordings.set_time(rec, 0.0)
        recording_views.log_robot_pose(rec, (1.0, 2.0, 0.5))
        raise RuntimeError("boom")
    assert target.read_bytes() == b"previous"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.rrd"]


def test_lower_layer_writes_a_readable_recording(tmp_path):
    # The layer a wandering recorder reuses: several scans and poses on one timeline.
    target = tmp_path / "sub" / "wander.rrd"
    with recordings.open_recording(target, recording_id="wander") as rec:
        recording_views.log_object_shapes(rec, OBJECTS)
        for i in range(3):
            recordings.set_time(rec, 0.5 * i)
            recording_views.log_robot_pose(rec, (0.1 * i, 0.0, 0.0))
            recording_views.log_object_poses(rec, OBJECTS, recording_views.rest_states(OBJECTS))
            recording_views.log_scan(rec, np.full((4, 6), 2.0), np.zeros((10, 3)))
    paths = helpers_recordings.read_entity_paths(target)
    assert paths[recordings.ROBOT] == 3 and paths[recordings.RANGE_IMAGE] == 3
    xs = [
        row[0][0]
        for row in helpers_recordings.read_column(
            target, recordings.ROBOT, "Transform3D:translation"
        )
    ]
    np.testing.assert_allclose(xs, [0.0, 0.1, 0.2], atol=1e-7)


# -- sim-to-real placements (notebook 06) ------------------------------------------------

PLACEMENTS = [
    [ObjectSpec("box", 0.3, 0.8, 0.0, yaw_deg=20)],
    [
        ObjectSpec("cylinder_upright", 0.2, 0.7, 0.3, length=0.4),
        ObjectSpec("sphere", 0.25, 1.1, -0.4),
    ],
    [ObjectSpec("cylinder_lying", 0.2, 0.9, -0.2, yaw_deg=60, length=0.5)],
]


@pytest.fixture(scope="module")
def placements(tmp_path_factory):
    """Three placements of different objects, two actions run in each; the models'
    decision values are made up (one wrong on purpose)."""
    by_name = {a.name: a for a in make_actions(PARAMS.actions)}
    actions = [by_name["forward"], by_name["left_40"]]
    results, clouds = [], []
    rng = np.random.default_rng(1)
    with World(PARAMS.world, PARAMS.robot) as world:
        for k, objects in enumerate(PLACEMENTS):
            outcomes = []
            for action in actions:
                world.reset(objects)
                outcomes.append(world.run_action(action, PARAMS.actions.success_fraction, 8))
            placement = Placement("fig6", objects[0].shape, 0.8, 10.0 * k, tuple(objects))
            results.append(
                PlacementResult(
                    placement=placement,
                    world="reality",
                    repeat=0,
                    image=range_image(),
                    decisions=np.array([0.5 - k, -0.3 + 0.4 * k]),
                    outcomes=outcomes,
                    scan_objects=list(objects),
                )
            )
            clouds.append(rng.uniform(-3.0, 3.0, (500, 3)))
    path = tmp_path_factory.mktemp("rec06") / "placements.rrd"
    placement_views.record_placements(
        path, results, clouds, actions, PARAMS.robot, max_range_m=MAX_RANGE_M
    )
    return {"path": path, "results": results, "actions": actions}


def test_placements_verify_and_open_with_their_layout(placements):
    path = placements["path"]
    assert _rerun_verify(path).returncode == 0
    blueprint = helpers_recordings.read_blueprint(path)
    assert blueprint["timeline"] == recordings.PLACEMENT
    assert {(v["class"], v["origin"]) for v in blueprint["views"]} == {
        ("3D", recordings.WORLD),
        ("2D", recordings.RANGE_IMAGE),
        ("TimeSeries", recordings.VALUES),
        ("TextLog", recordings.LOG),
    }
    assert max(_chunks_per_entity(path).values()) == 1


def test_each_placements_objects_stand_where_its_scene_puts_them(placements):
    # The bug this guards against: each placement's objects were cleared and re-logged
    # at one timestamp, the Clear won, and every object was drawn at the origin.
    path, results = placements["path"], placements["results"]
    for k, result in enumerate(results):
        root = placement_views.placement_root(recordings.OBJECTS, k)
        want = recording_views.rest_states(result.scan_objects)
        for i, spec in enumerate(result.scan_objects):
            entity = recording_views.object_entity(i, spec, root)
            ((t, (xyz,)),) = helpers_recordings.read_rows(
                path, entity, "Transform3D:translation", recordings.PLACEMENT
            )
            ((_, (quat,)),) = helpers_recordings.read_rows(
                path, entity, "Transform3D:quaternion", recordings.PLACEMENT
            )
            assert t == k
            np.testing.assert_allclose(xyz, want[i, :3], atol=1e-6)
            np.testing.assert_allclose(quat, want[i, 3:], atol=1e-6)
            # The geometry is logged at the same placement, not static.
            assert helpers_recordings.read_rows(path, entity, "Transform3D:translation", None)
        # Placement k's objects and runs are cleared when placement k + 1 begins.
        clears = helpers_recordings.read_rows(
            path, root, "Clear:is_recursive", recordings.PLACEMENT
        )
        assert clears == ([(k + 1, [True])] if k + 1 < len(results) else [])


def _clears_hiding_data(path: Path, timeline: str) -> list[tuple[str, int]]:
    """(entity, time) of each row of data logged at the time of a Clear of it (or, if
    recursive, of a parent): the viewer shows the Clear, not the data."""
    clears, data = set(), set()
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        if timeline not in batch.schema.names:
            continue
        times = batch.column(timeline).to_pylist()
        names = [n for n in batch.schema.names if ":" in n]
        for j, t in enumerate(times):
            for name in names:
                if batch.column(name)[j].is_valid:
                    (clears if name.startswith("Clear:") else data).add((chunk.entity_path, t))
    return sorted(
        (entity, t)
        for entity, t in data
        for cleared, tc in clears
        if t == tc and (entity == cleared or entity.startswith(cleared + "/"))
    )


def test_no_clear_hides_a_placements_data(placements, tmp_path):
    assert _clears_hiding_data(placements["path"], recordings.PLACEMENT) == []
    # The check sees the old bug: a placement's objects cleared and re-logged at once.
    old = tmp_path / "old.rrd"
    with recordings.open_recording(old) as rec:
        rec.set_time(recordings.PLACEMENT, sequence=1)
        rec.log(recordings.OBJECTS, rr.Clear(recursive=True))
        recording_views.log_object_poses(rec, OBJECTS, recording_views.rest_states(OBJECTS))
    assert _clears_hiding_data(old, recordings.PLACEMENT) == [
        ("/world/objects/0_box", 1),
        ("/world/objects/1_sphere", 1),
    ]


def test_prediction_arrows_in_action_colours_outside_the_robot(placements):
    path, actions = placements["path"], placements["actions"]
    rows = helpers_recordings.read_rows(
        path, recordings.PREDICTIONS, "Arrows3D:origins", recordings.PLACEMENT
    )
    assert [t for t, _ in rows] == list(range(len(PLACEMENTS)))
    footprint = math.hypot(PARAMS.robot.length_m / 2, PARAMS.robot.width_m / 2)
    for _, origins in rows:
        assert np.hypot(*np.array(origins)[:, :2].T).min() > footprint
    colours = helpers_recordings.read_column(path, recordings.PREDICTIONS, "Arrows3D:colors")
    for row in colours:
        assert [_rgb(c) for c in row] == [recording_views.ACTION_COLORS[a.name] for a in actions]
    labels = helpers_recordings.read_column(path, recordings.PREDICTIONS, "Arrows3D:labels")
    result = placements["results"][1]
    assert labels[1] == [
        f"{a.name}: {'right' if p == t else 'WRONG'}"
        for a, p, t in zip(actions, result.predicted, result.truth, strict=True)
    ]


def test_decision_values_per_placement(placements):
    path, results = placements["path"], placements["results"]
    for j, action in enumerate(placements["actions"]):
        rows = helpers_recordings.read_rows(
            path, f"{recordings.VALUES}/{action.name}", "Scalars:scalars", recordings.PLACEMENT
        )
        assert rows == [(k, [pytest.approx(r.decisions[j])]) for k, r in enumerate(results)]
    zero = helpers_recordings.read_column(
        path, f"{recordings.VALUES}/{recordings.ZERO}", "Scalars:scalars"
    )
    assert zero == [[0.0]] * len(results)


def test_placement_range_images_keep_no_returns_as_no_data(placements):
    image = _stored_image(placements["path"], (360, 360))
    assert np.isnan(image[:180]).all() and (image[180:] == 1.5).all()


# -- wandering (notebook 04) -------------------------------------------------------------

#: Four decisions: forward asked and afforded; forward refused, then left_20 afforded;
#: nothing afforded (a random turn to right_60); nothing afforded (a turn in place).
TURN = turn_in_place(math.radians(135.0), PARAMS.actions.duration_s)
DECISIONS = [
    (["forward"], [0.8], "forward", False),
    (["forward", "left_20"], [-0.4, 0.3], "left_20", False),
    (["forward", "left_20", "right_20"], [-0.2, -0.1, -0.6], "right_60", True),
    (["forward"], [-0.3], "turn_in_place", True),
]


@pytest.fixture(scope="module")
def wander(tmp_path_factory):
    actions = make_actions(PARAMS.actions)
    by_name = {a.name: a for a in actions}
    path = tmp_path_factory.mktemp("rec04") / "wander.rrd"
    outcomes = []
    with (
        World(PARAMS.world, PARAMS.robot) as world,
        wander_views.open_wander_recording(path, "wander_test", 6.0) as rec,
    ):
        world.reset(OBJECTS)
        recorder = wander_views.WanderRecorder(
            rec, OBJECTS, [], PARAMS.robot, PARAMS.scanner, actions=actions
        )
        for step, (requested, values, executed, random_turn) in enumerate(DECISIONS):
            turn = TURN if executed == TURN.name else None
            decision = SimpleNamespace(
                requested=requested,
                values=values,
                executed=executed,
                random_turn=random_turn,
                rays=0,
                time_s=0.0,
                turn=turn,
            )
            recorder.before_action(world, step, decision)
            action = turn or by_name[executed]
            outcome = world.run_action(action, PARAMS.actions.success_fraction, 8)
            recorder.after_action(world, step, decision, outcome)
            outcomes.append(outcome)
    return {"path": path, "outcomes": outcomes, "actions": actions}


def test_wander_verifies_and_opens_on_the_decision_timeline(wander):
    path = wander["path"]
    assert _rerun_verify(path).returncode == 0
    blueprint = helpers_recordings.read_blueprint(path)
    assert blueprint["timeline"] == recordings.DECISION
    assert ("TimeSeries", recordings.VALUES) in {
        (v["class"], v["origin"]) for v in blueprint["views"]
    }
    assert max(_chunks_per_entity(path).values()) == 1


def test_decision_timeline_is_the_controllers_step(wander):
    path = wander["path"]
    rows = helpers_recordings.read_rows(
        path, wander_views.DECISION_LOG, "TextLog:text", recordings.DECISION
    )
    assert [t for t, _ in rows] == list(range(len(DECISIONS)))
    assert all(text.startswith(f"decision {t}: ") for t, (text,) in rows)
    # The robot's samples during a motion are on SIM_TIME only; at each decision, its pose.
    poses = helpers_recordings.read_rows(
        path, recordings.ROBOT, "Transform3D:translation", recordings.DECISION
    )
    assert [t for t, _ in poses if t is not None] == list(range(len(DECISIONS)))
    assert sum(t is None for t, _ in poses) == sum(
        len(o.trajectory) + 1 for o in wander["outcomes"]
    )


def test_value_plots_leave_gaps_where_an_action_was_not_asked(wander):
    path = wander["path"]
    for name in ("forward", "left_20", "right_20", "right_60"):
        rows = helpers_recordings.read_rows(
            path, f"{recordings.VALUES}/{name}", "Scalars:scalars", recordings.DECISION
        )
        want = []
        for t, (requested, values, _, _) in enumerate(DECISIONS):
            asked = dict(zip(requested, values, strict=True))
            if name in asked:  # no row where it was not asked
                want.append((t, [pytest.approx(asked[name])]))
        assert rows == want
    ((rgba,),) = helpers_recordings.read_column(
        path, f"{recordings.VALUES}/left_20", "SeriesPoints:colors"
    )
    assert _rgb(rgba) == recording_views.ACTION_COLORS["left_20"]


def test_requested_and_executed_actions_are_drawn(wander):
    path = wander["path"]
    labels = helpers_recordings.read_column(path, wander_views.REQUESTED, "Arrows3D:labels")
    assert labels[1] == ["forward -0.40", "left_20 +0.30"]
    executed = helpers_recordings.read_column(path, wander_views.EXECUTED, "Arrows3D:labels")
    assert executed == [
        ["executed: forward"],
        ["executed: left_20"],
        ["random turn: right_60"],
        ["random turn: turn in place +135°"],
    ]
    colours = helpers_recordings.read_column(path, wander_views.EXECUTED, "Arrows3D:colors")
    assert [_rgb(c) for (c,) in colours] == [
        recording_views.ACTION_COLORS[n] for n in ("forward", "left_20", "right_60")
    ] + [wander_views.TURN_IN_PLACE_COLOR]


def test_turn_in_place_is_an_arc_by_its_angle_in_its_own_colour(wander):
    path = wander["path"]
    colour = wander_views.TURN_IN_PLACE_COLOR
    assert colour not in recording_views.ACTION_COLORS.values()
    # The arc is drawn at the turn's decision only.
    ((t, (strip,)),) = helpers_recordings.read_rows(
        path, wander_views.TURN, "LineStrips3D:strips", recordings.DECISION
    )
    assert t == 3
    strip = np.array(strip)
    yaw = np.unwrap(np.arctan2(strip[:, 1], strip[:, 0]))
    assert yaw[0] == pytest.approx(0.0, abs=1e-6)
    assert np.all(np.diff(yaw) > 0)  # + is left: counter-clockwise
    # The arrowhead carries the arc on to the turn's angle.
    ((origin,),) = helpers_recordings.read_column(path, wander_views.EXECUTED, "Arrows3D:origins")[
        -1:
    ]
    ((vector,),) = helpers_recordings.read_column(path, wander_views.EXECUTED, "Arrows3D:vectors")[
        -1:
    ]
    tip = np.add(origin, vector)
    assert math.degrees(math.atan2(tip[1], tip[0])) == pytest.approx(135.0, abs=1e-3)
    np.testing.assert_allclose(origin, strip[-1], atol=1e-6)
    radius = np.hypot(strip[:, 0], strip[:, 1])
    footprint = math.hypot(PARAMS.robot.length_m / 2, PARAMS.robot.width_m / 2)
    assert np.all(radius > footprint)
    # One colour for the arc, the trail's stretch and both log lines, which name the angle.
    ((rgba,),) = helpers_recordings.read_column(path, wander_views.TURN, "LineStrips3D:colors")
    assert _rgb(rgba) == colour
    assert _rgb(
        helpers_recordings.read_column(path, wander_views.TRAIL, "LineStrips3D:colors")[-1][-1]
    ) == (colour)
    for entity in (wander_views.DECISION_LOG, recordings.LOG):
        texts = helpers_recordings.read_column(path, entity, "TextLog:text")
        colours = helpers_recordings.read_column(path, entity, "TextLog:color")
        assert "turn in place +135°" in texts[-1][0]
        assert all("turn in place" not in t for (t,) in texts[:-1])
        assert [c and _rgb(c[0]) for c in colours] == [None] * (len(texts) - 1) + [colour]


def test_turn_arc_turns_right_for_a_negative_angle():
    arc, origin, vector = wander_views.turn_arc(PARAMS.robot, math.radians(-100.0))
    yaw = np.unwrap(np.arctan2(arc[:, 1], arc[:, 0]))
    assert np.all(np.diff(yaw) < 0)
    tip = np.add(origin, vector)
    assert math.degrees(math.atan2(tip[1], tip[0])) == pytest.approx(-100.0, abs=1e-3)
    assert wander_views.turn_label(math.radians(-100.0)) == "turn in place -100°"


def test_trail_grows_along_the_path_in_action_colours(wander):
    path, outcomes = wander["path"], wander["outcomes"]
    trails = helpers_recordings.read_column(path, wander_views.TRAIL, "LineStrips3D:strips")
    assert [len(t) for t in trails] == [1, 2, 3, 4]
    for strip, outcome in zip(trails[-1], outcomes, strict=True):
        assert len(strip) <= wander_views.TRAIL_POINTS_PER_ACTION
        np.testing.assert_allclose(np.array(strip)[-1, :2], outcome.end_pose[:2], atol=1e-6)
    for a, b in zip(trails[-1][:-1], trails[-1][1:], strict=True):
        np.testing.assert_allclose(a[-1], b[0], atol=1e-6)  # each stretch starts at the last's end
    colours = helpers_recordings.read_column(path, wander_views.TRAIL, "LineStrips3D:colors")[-1]
    assert [_rgb(c) for c in colours] == [
        recording_views.ACTION_COLORS[n] for n in ("forward", "left_20", "right_60")
    ] + [wander_views.TURN_IN_PLACE_COLOR]


def test_no_value_is_logged_for_an_action_not_asked(wander):
    """An action not asked has no row at all at that decision (an empty row drew a dot
    at 0 in the viewer), and the plot draws points, no line across the gaps."""
    path = wander["path"]
    rows = helpers_recordings.read_rows(
        path, f"{recordings.VALUES}/right_60", "Scalars:scalars", recordings.DECISION
    )
    assert rows == []
    assert (
        helpers_recordings.read_column(path, f"{recordings.VALUES}/right_60", "SeriesLines:colors")
        == []
    )


def test_the_value_plot_says_the_margin_and_draws_it(tmp_path):
    path = tmp_path / "margin.rrd"
    with wander_views.open_wander_recording(path, "margin_test", 6.0, margin=1.0) as rec:
        wander_views.WanderRecorder(rec, OBJECTS, [], PARAMS.robot, PARAMS.scanner, margin=1.0)
    names = {v.get("name", "") for v in helpers_recordings.read_blueprint(path)["views"]}
    assert wander_views.values_title(1.0) in names
    assert "margin 1" in wander_views.values_title(1.0)
    assert "> 0: afforded" not in " ".join(names)
    styles = helpers_recordings.read_column(
        path, f"{recordings.VALUES}/{wander_views.MARGIN}", "SeriesLines:names"
    )
    assert styles == [["margin 1"]]


def _no_return_layer(path: Path, shape) -> np.ndarray:
    ((buffer,),) = helpers_recordings.read_column(
        path, recording_views.NO_RETURN, "SegmentationImage:buffer"
    )[-1:]
    return np.frombuffer(bytes(buffer), dtype=np.uint8).reshape(shape)


def test_no_returns_have_a_colour_of_their_own_over_the_range_image(rrd, episode):
    """Viridis draws 0 m darkest: the no-returns, which the depth image holds as no data,
    are drawn over it in their own colour (not viridis' 0 m), named in a colour key."""
    layer = _no_return_layer(rrd, (360, 360))
    misses = episode["range_image"] >= MAX_RANGE_M
    np.testing.assert_array_equal(layer == 1, misses)
    ((context,),) = helpers_recordings.read_column(
        rrd, recording_views.NO_RETURN, "AnnotationContext:context"
    )
    classes = {c["class_id"]: c["class_description"]["info"] for c in context}
    assert classes[1]["label"] == "no return"
    assert _rgb(classes[1]["color"]) == recording_views.NO_RETURN_COLOR
    assert classes[0]["color"] & 0xFF == 0  # a return: transparent, the depth image shows
    viridis_zero = (68, 1, 84)
    assert recording_views.NO_RETURN_COLOR != viridis_zero
    names = {v.get("name") for v in helpers_recordings.read_blueprint(rrd)["views"]}
    assert (
        recording_views.RANGE_VIEW_NAME in names and "no return" in recording_views.RANGE_VIEW_NAME
    )


def test_placements_go_by_the_notebooks_ids_with_the_verdict_first(placements, tmp_path):
    """Placements under the experiment's numbers (the notebook prints them), the log's
    first line per placement its verdict before anything a narrow column cuts off, and
    the runs drawn above the robot's top, unlabelled (the arrows' labels say it)."""
    path = tmp_path / "ids.rrd"
    results, actions = placements["results"], placements["actions"]
    clouds = [np.zeros((1, 3))] * len(results)
    ids = [3, 38, 71]
    placement_views.record_placements(
        path, results, clouds, actions, PARAMS.robot, max_range_m=MAX_RANGE_M, ids=ids
    )
    rows = helpers_recordings.read_rows(path, recordings.LOG, "TextLog:text", recordings.PLACEMENT)
    assert sorted({t for t, _ in rows}) == ids
    firsts = {}
    for t, (text,) in rows:
        firsts.setdefault(t, text)
    for k, result in zip(ids, results, strict=True):
        right = int((np.asarray(result.predicted) == np.asarray(result.truth)).sum())
        assert firsts[k].startswith(f"placement {k}: {right} of {len(actions)} right")
    assert sum(t == 38 for t, _ in rows) == 1 + len(actions)  # the verdict, then per action
    runs = placement_views.placement_root(recordings.TRAJECTORIES, 38)
    strip = helpers_recordings.read_column(path, f"{runs}/forward", "LineStrips3D:strips")
    assert strip and min(p[2] for p in strip[0][0]) > PARAMS.robot.height_m
    assert helpers_recordings.read_column(path, f"{runs}/forward", "LineStrips3D:labels") == []
    with pytest.raises(ValueError, match="ids"):
        placement_views.record_placements(
            tmp_path / "bad.rrd", results, clouds, actions, PARAMS.robot, ids=[1]
        )


def test_the_progress_plot_leaves_room_above_the_curves_for_its_legend():
    """The legend (top left) sat over the forward curve: the axis now reaches well above
    the longest chord, so the curves fill its lower half and the legend the rest."""
    side = recording_views.episode_blueprint(0.6).root_container.contents[1]
    plot = side.contents[1]
    assert plot.class_identifier == "TimeSeries"
    corner = plot.properties["PlotLegend"].corner.as_arrow_array().to_pylist()
    assert corner == [rrb.Corner2D.LeftTop.value]
    ((low, high),) = plot.properties["ScalarAxis"].range.as_arrow_array().to_pylist()
    assert low < 0 and high >= 2 * 0.6
