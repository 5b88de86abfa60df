"""The analytic ray caster reads hand-computed hits off each primitive, ignores the body a
ray starts in, is bitwise independent of the batch, and agrees with Bullet's rayTestBatch
up to Bullet's own tolerance (its GJK ray cast stops within 1 mm of a shape)."""

import math

import numpy as np
import pybullet
import pytest

from traversa.experiments import episodes
from traversa.perception import scanner
from traversa.world import raycast
from traversa.world.raycast import Primitive
from traversa.world.scene import ObjectSpec

I3 = np.eye(3)


def rot_z(deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


#: Local z (a cylinder's axis) along world y.
Z_TO_Y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def cast1(start, end, prims, floor=False) -> float:
    return float(raycast.cast(np.array([start], float), np.array([end], float), prims, floor)[0])


def box(centre, half, rotation=I3) -> Primitive:
    return Primitive("box", np.array(centre, float), rotation, tuple(half))


def sphere(centre, radius) -> Primitive:
    return Primitive("sphere", np.array(centre, float), I3, (radius,))


def cylinder(centre, radius, half_height, rotation=I3) -> Primitive:
    return Primitive("cylinder", np.array(centre, float), rotation, (radius, half_height))


# -- hand-computed hits -------------------------------------------------------------------


def test_box_face_and_rotated_edge():
    b = box([2.0, 0.0, 0.5], [0.5, 0.5, 0.5])
    assert cast1([0, 0, 0.5], [4, 0, 0.5], [b]) == pytest.approx(1.5 / 4, abs=1e-15)
    assert cast1([2, 0.2, 3], [2, 0.2, -1], [b]) == pytest.approx(2.0 / 4, abs=1e-15)
    turned = box([2.0, 0.0, 0.5], [0.5, 0.5, 0.5], rot_z(45))
    assert cast1([0, 0, 0.5], [4, 0, 0.5], [turned]) == pytest.approx((2 - 0.5 * math.sqrt(2)) / 4)


def test_sphere_centre_and_offset_rays():
    s = sphere([3.0, 0.0, 1.0], 0.5)
    assert cast1([0, 0, 1], [4, 0, 1], [s]) == pytest.approx(2.5 / 4, abs=1e-15)
    assert cast1([0, 0.3, 1], [4, 0.3, 1], [s]) == pytest.approx((3 - 0.4) / 4, abs=1e-15)


def test_upright_cylinder_side_and_cap():
    c = cylinder([2.0, 0.0, 0.5], 0.25, 0.5)
    assert cast1([0, 0, 0.5], [4, 0, 0.5], [c]) == pytest.approx(1.75 / 4, abs=1e-15)
    assert cast1([2, 0.1, 3], [2, 0.1, -1], [c]) == pytest.approx(2.0 / 4, abs=1e-15)
    # Slanted onto the cap: from (0, 0, 2) towards (4, 0, 0), z = 1 at x = 2.
    assert cast1([0, 0, 2], [4, 0, 0], [c]) == pytest.approx(0.5, abs=1e-15)


def test_lying_cylinder_side_and_cap():
    c = cylinder([2.0, 0.0, 0.25], 0.25, 0.4, Z_TO_Y)
    assert cast1([0, 0, 0.25], [4, 0, 0.25], [c]) == pytest.approx(1.75 / 4, abs=1e-15)
    assert cast1([0, 0.3, 0.25], [4, 0.3, 0.25], [c]) == pytest.approx(1.75 / 4, abs=1e-15)
    assert cast1([2, -3, 0.25], [2, 1, 0.25], [c]) == pytest.approx(2.6 / 4, abs=1e-15)
    assert cast1([0, 0.45, 0.25], [4, 0.45, 0.25], [c]) == 1.0, "beyond the cap"


@pytest.mark.parametrize("angle_deg", [5.0, 30.0, 60.0, 90.0])
def test_floor_from_a_known_height(angle_deg):
    h, a = 0.42, math.radians(angle_deg)
    end = [4 * math.cos(a), 0.0, h - 4 * math.sin(a)]
    expected = h / math.sin(a) / 4
    got = cast1([0, 0, h], end, [], floor=True)
    assert got == (1.0 if expected > 1 else pytest.approx(expected, rel=1e-14))
    assert cast1([0, 0, h], [4, 0, h + 1], [], floor=True) == 1.0, "going up"


def test_ray_starting_inside_does_not_see_that_primitive():
    inner = [
        box([0, 0, 0], [0.5, 0.5, 0.5], rot_z(30)),
        sphere([0, 0, 0], 0.5),
        cylinder([0, 0, 0], 0.5, 0.5),
        cylinder([0, 0, 0], 0.5, 0.5, Z_TO_Y),
    ]
    beyond = sphere([3.0, 0.0, 0.0], 0.5)
    for prim in inner:
        assert cast1([0.1, 0, 0], [4.1, 0, 0], [prim]) == 1.0, prim.kind
        assert cast1([0.1, 0, 0], [4.1, 0, 0], [prim, beyond]) == pytest.approx(2.4 / 4), prim.kind


def test_misses():
    prims = [
        box([2, 0, 0.5], [0.5] * 3),
        sphere([2, 2, 0.5], 0.5),
        cylinder([2, -2, 0.5], 0.3, 0.5),
    ]
    for start, end in [
        ([0, 0.6, 0.5], [4, 0.6, 0.5]),  # beside the box
        ([0, 0, 0.5], [-4, 0, 0.5]),  # away from all
        ([0, 0, 0.5], [1.4, 0, 0.5]),  # ends short of the box face
        ([0, 0, 1.1], [4, 0, 1.1]),  # over the box
        ([0, 2.51, 0.5], [4, 2.51, 0.5]),  # grazes past the sphere
        ([2.0, -2, 1.01], [2.0, -2, 4]),  # up, from above the cylinder's cap
    ]:
        assert cast1(start, end, prims) == 1.0, (start, end)


def test_nearest_of_several_and_per_ray_origins():
    prims = [box([2, 0, 0.5], [0.5] * 3), sphere([1.0, 0, 0.5], 0.2)]
    starts = np.array([[0, 0, 0.5], [3, 0, 0.5], [0, 0, 0.5]], float)
    ends = np.array([[4, 0, 0.5], [-1, 0, 0.5], [4, 0, -3.5]], float)
    got = raycast.cast(starts, ends, prims, floor=True)
    np.testing.assert_allclose(got, [0.8 / 4, 0.5 / 4, 0.5 / 4], rtol=1e-14)


def test_quaternion_matrix_matches_bullet():
    q = pybullet.getQuaternionFromEuler([0.3, -1.1, 2.0])
    expected = np.array(pybullet.getMatrixFromQuaternion(q)).reshape(3, 3)
    np.testing.assert_allclose(raycast.quaternion_matrix(q), expected, atol=1e-15)


# -- the world's caster -------------------------------------------------------------------


def scan_rays(world, params):
    """The scanner's actual rays from its current pose."""
    origin, rotation = world.scanner_pose()
    d = scanner.ray_directions(params.scanner).reshape(-1, 3)
    ends = origin + params.scanner.max_range_m * d @ rotation.T
    return np.broadcast_to(origin, ends.shape), ends


def surface_distances(points, primitives) -> np.ndarray:
    """(points, 1 + primitives) signed distance of each point to the floor and to each
    primitive's exact surface."""
    out = [points[:, 2]]
    for p in primitives:
        q = (points - p.centre) @ p.rotation
        if p.kind == "sphere":
            out.append(np.linalg.norm(q, axis=1) - p.dims[0])
            continue
        if p.kind == "box":
            e = np.abs(q) - np.array(p.dims)
        else:
            radial = np.hypot(q[:, 0], q[:, 1]) - p.dims[0]
            e = np.stack([radial, np.abs(q[:, 2]) - p.dims[1]], axis=1)
        out.append(np.linalg.norm(np.maximum(e, 0.0), axis=1) + np.minimum(e.max(axis=1), 0.0))
    return np.stack(out, axis=1)


def surface_ids(starts, ends, fractions, primitives, tolerance_m):
    """Per ray, the surface its hit lies on (0: floor, k: primitive k - 1; -1: no hit;
    -2: a hit farther than tolerance_m from every surface)."""
    ids = np.full(len(fractions), -1)
    hit = fractions < 1.0
    points = starts[hit] + fractions[hit, None] * (ends[hit] - starts[hit])
    distance = np.abs(surface_distances(points, primitives))
    nearest = distance.argmin(axis=1)
    ids[hit] = np.where(distance.min(axis=1) <= tolerance_m, nearest, -2)
    return ids


def silhouette(ids: np.ndarray) -> np.ndarray:
    """Pixels with an 8-neighbour on another surface (or a miss); the image's border
    counts, as the neighbour just outside it is unknown."""
    rows, cols = ids.shape
    pad = np.pad(ids, 1, constant_values=-3)
    edge = np.zeros(ids.shape, dtype=bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            edge |= pad[1 + dy : rows + 1 + dy, 1 + dx : cols + 1 + dx] != ids
    return edge


def test_world_primitives_read_hand_computed_ranges(world, params):
    """Lying cylinder (Bullet's z axis turned horizontal by the body's quaternion) and an
    upright one, through World.cast_rays: poses come from Bullet after settling."""
    world.reset(
        [
            ObjectSpec("cylinder_lying", size=0.4, x=2.0, y=0.0, yaw_deg=90, length=0.6),
            ObjectSpec("cylinder_upright", size=0.4, x=2.0, y=1.5, length=0.8),
        ]
    )
    starts = np.array([[0, 0, 0.2], [0, 0.29, 0.2], [2, -3, 0.2], [0, 1.5, 0.4], [2, 1.5, 3]])
    ends = starts + np.array([[4, 0, 0], [4, 0, 0], [0, 4, 0], [4, 0, 0], [0, 0, -4]])
    ranges = world.cast_rays(starts, ends) * 4
    np.testing.assert_allclose(ranges, [1.8, 1.8, 2.7, 1.8, 2.2], atol=1e-3)
    np.testing.assert_allclose(ranges, world.cast_rays_bullet(starts, ends) * 4, atol=1.5e-3)


def test_agrees_with_bullet_on_sampled_scenes(world, params):
    """Bullet's GJK ray cast stops once within 1 mm of a shape (btGjkConvexCast, radius
    0.001), so it reads up to 1 mm / cos(incidence) short, and its cylinders' rims are
    rounded by the collision margin. So: every Bullet hit lies within 1 mm of an exact
    surface; where the ranges differ by more than 1 mm, both hit the same surface, or the
    pixel is on a silhouette (Bullet saw past a grazed edge, or missed it)."""
    r = params.scanner.max_range_m
    stats = []
    for seed in range(4):
        world.reset(episodes.sample_scene(np.random.default_rng(seed), params.scenes, params.robot))
        starts, ends = scan_rays(world, params)
        mine = world.cast_rays(starts, ends)
        ref = world.cast_rays_bullet(starts, ends)
        _, primitives = world._analytic_scene()
        mine_ids = surface_ids(starts, ends, mine, primitives, 1e-9)
        ref_ids = surface_ids(starts, ends, ref, primitives, 1e-3 + 1e-9)
        assert (mine_ids != -2).all(), "an analytic hit off every exact surface"
        assert (ref_ids != -2).all(), "a Bullet hit farther than 1 mm from every surface"
        close = np.abs(mine - ref) * r <= 1e-3
        same_surface = ~close & (mine_ids == ref_ids)
        other = ~close & ~same_surface
        edges = silhouette(mine_ids.reshape(360, 360)).ravel()
        assert edges[other].all(), "Bullet and the caster see different surfaces off a silhouette"
        stats.append((close.mean(), same_surface.mean(), other.mean()))
    close_share, same_share, other_share = np.array(stats).T
    assert close_share.min() > 0.97, stats
    # Silhouette pixels (where the two may see different surfaces) are ~0.1-0.2% of a
    # cluttered 10-object scene; every one of them was checked to be on a silhouette above.
    assert (close_share + same_share).min() > 0.997, stats


def test_subset_and_order_of_rays_do_not_change_a_bit(world, params):
    world.reset(episodes.sample_scene(np.random.default_rng(11), params.scenes, params.robot))
    starts, ends = scan_rays(world, params)
    full = world.cast_rays(starts, ends)
    rng = np.random.default_rng(0)
    for size in (1, 7, 1000, len(ends) // 3):
        pick = rng.permutation(len(ends))[:size]
        part = world.cast_rays(starts[pick], ends[pick])
        np.testing.assert_array_equal(part, full[pick])
    # Per-ray origins (one ray from elsewhere) take the other cull: same bits for the rest.
    pick = rng.permutation(len(ends))[:5000]
    mixed_starts = np.vstack([starts[pick], [[0.5, 0.5, 0.3]]])
    mixed_ends = np.vstack([ends[pick], [[3.0, 0.5, 0.3]]])
    mixed = world.cast_rays(mixed_starts, mixed_ends)
    np.testing.assert_array_equal(mixed[:-1], full[pick])
    np.testing.assert_array_equal(world.cast_rays(starts, ends), full)


def test_unknown_shape_sends_every_ray_to_bullet(world, params):
    world.reset([ObjectSpec("box", size=0.4, x=1.5, y=0.0)])
    b = world._bullet
    capsule = b.createCollisionShape(pybullet.GEOM_CAPSULE, radius=0.1, height=0.3)
    b.createMultiBody(0, capsule, basePosition=[1.0, 0.8, 0.25])
    assert world._analytic_scene() is None
    starts, ends = scan_rays(world, params)
    pick = slice(0, None, 7)
    np.testing.assert_array_equal(
        world.cast_rays(starts[pick], ends[pick]), world.cast_rays_bullet(starts[pick], ends[pick])
    )


def test_world_held_still_reads_the_scene_once_and_refuses_to_move(world, params, monkeypatch):
    from traversa.world.robot import make_actions

    world.reset([ObjectSpec("sphere", size=0.4, x=1.2, y=0.0)])
    starts, ends = scan_rays(world, params)
    free = world.cast_rays(starts, ends)
    reads = []
    read = world._read_analytic_scene
    monkeypatch.setattr(world, "_read_analytic_scene", lambda: reads.append(1) or read())
    forward = make_actions(params.actions)[0]
    with world.still():
        with world.still():  # nests
            np.testing.assert_array_equal(world.cast_rays(starts, ends), free)
        np.testing.assert_array_equal(world.cast_rays(starts[::3], ends[::3]), free[::3])
        assert len(reads) == 1
        with pytest.raises(RuntimeError, match="run_action inside World.still"):
            world.run_action(forward)
        with pytest.raises(RuntimeError, match="reset inside World.still"):
            world.reset([])
    assert world.run_action(forward).success  # free to move again, and the scene re-read
    world.cast_rays(starts, ends)
    assert len(reads) == 2
    assert not np.array_equal(world.cast_rays(starts, ends), free)


def test_static_bodies_are_read_once_moving_ones_every_time(world, params):
    """Walls (mass 0) keep their primitive from the first read; an object's pose is read
    again at every read, so a pushed object is seen where it went."""
    from traversa.world.robot import make_actions
    from traversa.world.room import room_walls

    world.reset([ObjectSpec("sphere", size=0.4, x=0.7, y=0.0)], room_walls(params.room))
    _, first = world._analytic_scene()
    world.run_action(make_actions(params.actions)[0], params.actions.success_fraction)
    _, second = world._analytic_scene()
    assert all(a is b for a, b in zip(first[1:], second[1:], strict=True))  # the walls
    assert second[0] is not first[0] and second[0].centre[0] > first[0].centre[0] + 0.05
