"""The physics gives the paper's semantics: boxes and upright cylinders stop the robot,
spheres roll away, a lying cylinder rolls when pushed across its axis and stops the robot
when pushed along it. Nothing but the simulated motion decides."""

import math

import numpy as np
import pytest

from traversa.world.robot import make_actions, turn_in_place
from traversa.world.scene import ObjectSpec, WallSpec
from traversa.world.sim import World


@pytest.fixture(scope="module")
def actions(params):
    return {a.name: a for a in make_actions(params.actions)}


def run(world, params, action, objects):
    world.reset(objects)
    return world.run_action(action, params.actions.success_fraction)


def test_empty_scene_affords_every_action(world, params, actions):
    for action in actions.values():
        outcome = run(world, params, action, [])
        assert outcome.success, action.name
        assert outcome.touched == ()


@pytest.mark.parametrize("size", [0.2, 0.3, 0.4])
@pytest.mark.parametrize("distance", [0.45, 0.7])
@pytest.mark.parametrize("shape", ["box", "cylinder_upright"])
def test_non_rolling_objects_stop_the_robot(world, params, actions, shape, size, distance):
    objects = [ObjectSpec(shape, size, distance + size / 2, 0.0, yaw_deg=15.0)]
    outcome = run(world, params, actions["forward"], objects)
    assert not outcome.success
    assert outcome.touched == (0,)
    # The robot's front stopped at the object: it moved about the free gap, no more.
    gap = distance - params.robot.length_m / 2
    assert gap - 0.03 < outcome.progress_m < gap + 0.1  # plus an impact nudge
    assert outcome.object_shift_m[0] < 0.12  # an impact nudge, not a push


@pytest.mark.parametrize("size", [0.2, 0.3, 0.4])
@pytest.mark.parametrize("distance", [0.45, 0.7])
def test_spheres_roll_away(world, params, actions, size, distance):
    objects = [ObjectSpec("sphere", size, distance + size / 2, 0.0)]
    outcome = run(world, params, actions["forward"], objects)
    assert outcome.success
    assert outcome.touched == (0,)
    # The run ends as soon as success is certain, so a far sphere is pushed only a little.
    assert outcome.object_shift_m[0] > 0.03


@pytest.mark.parametrize("size", [0.2, 0.4])
def test_lying_cylinder_rolls_across_its_axis(world, params, actions, size):
    objects = [ObjectSpec("cylinder_lying", size, 0.5 + size / 2, 0.0, yaw_deg=90.0)]
    outcome = run(world, params, actions["forward"], objects)
    assert outcome.success
    assert outcome.object_shift_m[0] > 0.1


@pytest.mark.parametrize("size", [0.2, 0.4])
def test_lying_cylinder_along_its_axis_stops_the_robot(world, params, actions, size):
    objects = [ObjectSpec("cylinder_lying", size, 0.5 + size / 2, 0.0, yaw_deg=0.0)]
    outcome = run(world, params, actions["forward"], objects)
    assert not outcome.success
    assert outcome.touched == (0,)


def test_turning_avoids_an_object_ahead(world, params, actions):
    objects = [ObjectSpec("box", 0.3, 0.75, 0.0)]
    assert not run(world, params, actions["forward"], objects).success
    assert run(world, params, actions["left_60"], objects).success
    assert run(world, params, actions["right_60"], objects).success


def test_object_type_plays_no_part_only_geometry(world, params, actions):
    """A box on the side of the path is passed by the forward action: contact, if any, is
    not failure."""
    objects = [ObjectSpec("box", 0.3, 0.8, 0.45)]
    assert run(world, params, actions["forward"], objects).success


def test_rebuilt_world_replays_bit_for_bit(params, actions):
    objects = [
        ObjectSpec("sphere", 0.3, 0.7, 0.05),
        ObjectSpec("cylinder_lying", 0.3, 0.9, -0.3, 40),
    ]
    results = []
    for _ in range(2):
        with World(params.world, params.robot) as w:
            w.reset([ObjectSpec("box", 0.3, 0.8, 0.4)])  # a different history first
            w.run_action(actions["left_20"], 0.9)
            w.reset(objects)
            out = w.run_action(actions["forward"], 0.9, record_every=8)
            results.append((out.trajectory, w.object_states()))
    assert np.array_equal(results[0][0], results[1][0])
    assert np.array_equal(results[0][1], results[1][1])


def _with_renderer(make):
    from unittest import mock

    from traversa.world import sim

    with mock.patch.object(sim, "_drop_renderer", lambda client: None):
        return make()


def test_the_renderer_left_out_changes_no_outcome(params, actions):
    """World drops pybullet's software renderer (a render mesh per body, half a rebuild's
    cost); with it loaded again, every action replays the same bits."""
    objects = [
        ObjectSpec("sphere", 0.3, 0.7, 0.05),
        ObjectSpec("cylinder_lying", 0.3, 0.9, -0.3, 40),
        ObjectSpec("box", 0.25, 0.6, -0.35, 10),
        ObjectSpec("cylinder_upright", 0.2, 1.0, 0.4),
    ]
    runs = []
    for world in (
        World(params.world, params.robot),
        _with_renderer(lambda: World(params.world, params.robot)),
    ):
        with world as w:
            for action in actions.values():
                w.reset(objects)
                out = w.run_action(action, 0.9, record_every=8)
                runs.append((out.trajectory, out.touched, w.object_states()))
    half = len(runs) // 2
    for (a_traj, a_touched, a_objects), (b_traj, b_touched, b_objects) in zip(
        runs[:half], runs[half:], strict=True
    ):
        assert np.array_equal(a_traj, b_traj) and a_touched == b_touched
        assert np.array_equal(a_objects, b_objects)
    assert any(touched for _, touched, _ in runs)  # something was pushed


@pytest.mark.parametrize("angle_deg", [-170.0, -90.0, 100.0, 180.0])
def test_a_turn_in_place_turns_on_the_spot(world, params, angle_deg):
    """In free space the robot turns by the angle (not by it modulo 360) and hardly moves."""
    world.reset([])
    outcome = world.run_action(
        turn_in_place(math.radians(angle_deg), params.actions.duration_s),
        params.actions.success_fraction,
    )
    x, y, yaw = world.robot_pose()
    turned = math.degrees(yaw) if abs(angle_deg) < 180 else abs(math.degrees(yaw))
    assert outcome.success
    assert abs(turned - angle_deg) < 20.0 or (angle_deg == 180.0 and turned > 150.0)
    assert math.hypot(x, y) < 0.03


def test_a_turn_in_place_wedged_between_walls_fails(world, params):
    """Walls 2 cm beside both flanks: the corners cannot swing, so the turn fails, touching
    a wall; in the open the same turn succeeds."""
    half_w = params.robot.width_m / 2 + 0.02
    walls = [WallSpec(0.0, side * (half_w + 0.1), 1.0, 0.1, 0.6) for side in (1, -1)]
    spin = turn_in_place(math.radians(120.0), params.actions.duration_s)
    world.reset([], walls)
    wedged = world.run_action(spin, params.actions.success_fraction)
    assert not wedged.success and wedged.touched_wall
    world.reset([])
    assert world.run_action(spin, params.actions.success_fraction).success
