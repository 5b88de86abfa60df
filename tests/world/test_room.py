"""The room of Sec. V-B: its sampler, its walls in the physics and in both ray casters,
and the casters' agreement once pushed objects have rolled."""

import dataclasses
import math

import numpy as np
import pytest

from tests.world.test_raycast import scan_rays, silhouette, surface_ids
from traversa.perception import scanner
from traversa.world.robot import make_actions
from traversa.world.room import RoomError, objects_at, room_walls, sample_room
from traversa.world.scene import ObjectSpec


def test_room_objects_do_not_overlap_and_stay_inside(params):
    room = sample_room(3, params.room, params.robot)
    p = params.room
    assert len(room.objects) == p.n_objects == 40
    assert {o.shape for o in room.objects} == set(p.shapes)
    for i, a in enumerate(room.objects):
        assert p.size_min_m <= a.size <= p.size_max_m
        r = a.footprint_radius()
        assert max(abs(a.x), abs(a.y)) + r + p.gap_m <= p.size_m / 2 + 1e-9
        # clear of the robot's start footprint
        dx = max(abs(a.x) - params.robot.length_m / 2, 0.0)
        dy = max(abs(a.y) - params.robot.width_m / 2, 0.0)
        assert math.hypot(dx, dy) - r >= p.gap_m
        for b in room.objects[i + 1 :]:
            assert math.hypot(a.x - b.x, a.y - b.y) >= r + b.footprint_radius() + p.gap_m


def test_room_sampler_is_deterministic(params):
    a = sample_room(np.random.SeedSequence(11), params.room, params.robot)
    b = sample_room(np.random.SeedSequence(11), params.room, params.robot)
    c = sample_room(np.random.SeedSequence(12), params.room, params.robot)
    assert a == b and a.objects != c.objects


def test_impossible_room_is_a_one_line_error(params):
    crowded = dataclasses.replace(params.room, size_m=1.5, n_objects=40)
    with pytest.raises(RoomError, match="cannot place 40 objects"):
        sample_room(0, crowded, params.robot)


def test_walls_close_the_room(params):
    walls = room_walls(dataclasses.replace(params.room, size_m=4.0))
    # Every point of the inner boundary lies on some wall block's face.
    for t in np.linspace(-2.0, 2.0, 41):
        for x, y in ((2.0, t), (-2.0, t), (t, 2.0), (t, -2.0)):
            assert any(
                abs(x - w.x) <= w.half_x_m + 1e-9 and abs(y - w.y) <= w.half_y_m + 1e-9
                for w in walls
            ), (x, y)
    assert max(2 * max(w.half_x_m, w.half_y_m) for w in walls) <= 1.0 + 1e-9


def test_walls_block_the_robot_and_are_seen(params, world):
    walls = room_walls(dataclasses.replace(params.room, size_m=2.0))
    world.reset([], walls)
    forward = make_actions(params.actions)[0]
    first = world.run_action(forward, params.actions.success_fraction)
    assert first.success and not first.touched_wall
    second = world.run_action(forward, params.actions.success_fraction)
    assert not second.success and second.touched_wall and second.touched == ()
    x, _, _ = world.robot_pose()
    assert x + params.robot.length_m / 2 <= 1.0 + 0.01  # pressed against the wall at 1 m
    # The scanner's horizontal centre beam reads the wall (default: 360 rows, the two
    # middle ones at +-0.115 deg pitch).
    world.reset([], walls)
    image = scanner.scan(world, params.scanner)
    ahead = image[179:181, 179:181]
    np.testing.assert_allclose(ahead, 1.0 - params.robot.scanner_forward_m, atol=2e-3)
    world.reset([])
    assert scanner.scan(world, params.scanner)[179, 179] == params.scanner.max_range_m


def assert_casters_agree(world, params):
    """The analytic caster against Bullet's, as in test_raycast: within 1 mm, or on the
    same surface, or on a silhouette."""
    starts, ends = scan_rays(world, params)
    mine = world.cast_rays(starts, ends)
    ref = world.cast_rays_bullet(starts, ends)
    _, primitives = world._analytic_scene()
    mine_ids = surface_ids(starts, ends, mine, primitives, 1e-9)
    ref_ids = surface_ids(starts, ends, ref, primitives, 1e-3 + 1e-9)
    assert (mine_ids != -2).all() and (ref_ids != -2).all()
    close = np.abs(mine - ref) * params.scanner.max_range_m <= 1e-3
    other = ~close & (mine_ids != ref_ids)
    assert silhouette(mine_ids.reshape(360, 360)).ravel()[other].all()
    assert close.mean() > 0.97 and 1.0 - other.mean() > 0.997
    return mine_ids


def test_casters_agree_on_walls_and_rolled_objects(params, world):
    """Walls are seen by both casters alike; a sphere and a rollable lying cylinder, once
    pushed and rolled (rotated about a horizontal axis), are posed alike too."""
    objects = [
        ObjectSpec("sphere", 0.3, 0.75, 0.0),
        ObjectSpec("cylinder_lying", 0.3, 1.4, -0.1, yaw_deg=90.0),
        ObjectSpec("box", 0.3, 1.0, 0.9, yaw_deg=30.0),
    ]
    world.reset(objects, room_walls(dataclasses.replace(params.room, size_m=4.0)))
    ids = assert_casters_agree(world, params)
    assert len(set(ids.tolist()) - {-1, 0, 1, 2, 3}) >= 3  # some wall blocks in view
    forward = make_actions(params.actions)[0]
    placed = world.object_states()
    for _ in range(2):
        world.run_action(forward, params.actions.success_fraction)
    states = world.object_states()
    # Both rolled: turned about a horizontal axis, far from their placed orientation.
    turned = np.abs(np.sum(placed[:, 3:] * states[:, 3:], axis=1))
    assert turned[0] < 0.9 and turned[1] < 0.9 and turned[2] > 0.9999
    assert_casters_agree(world, params)


def test_objects_at_reads_headings_back(params, world):
    objects = [
        ObjectSpec("box", 0.3, 1.0, 0.5, yaw_deg=30.0),
        ObjectSpec("cylinder_lying", 0.3, 1.0, -0.5, yaw_deg=60.0),
    ]
    world.reset(objects)
    moved = objects_at(objects, world.object_states())
    for a, b in zip(objects, moved, strict=True):
        assert (a.shape, a.size) == (b.shape, b.size)
        assert b.x == pytest.approx(a.x, abs=1e-6) and b.y == pytest.approx(a.y, abs=1e-6)
        assert b.yaw_deg == pytest.approx(a.yaw_deg, abs=1e-4)
