"""The reality profile changes what it claims to change, and nothing when switched off;
the office objects are built, seen and pushed as documented."""

import dataclasses
import math

import numpy as np
import pytest

from tests.conftest import PARAMS_YAML, committed_params
from tests.helpers_world import object_dynamics
from traversa.config import ConfigError, RealityParams, load_params
from traversa.experiments import reality
from traversa.experiments.office import OFFICE_OBJECTS, office_object
from traversa.perception import scanner
from traversa.world.robot import make_actions
from traversa.world.scene import ObjectSpec, SceneError, scene_from_dict, scene_to_dict

SCAN = dataclasses.replace(
    committed_params().scanner, rows=60, cols=61
)  # an odd width: column 30 looks straight ahead
#: More pixels for measuring the noise's statistics.
FINE = dataclasses.replace(committed_params().scanner, rows=120, cols=120)
SCENE = [
    ObjectSpec("box", 0.3, 0.9, 0.2, 30.0),
    ObjectSpec("cylinder_upright", 0.25, 1.1, -0.5),
    ObjectSpec("sphere", 0.3, 0.7, -0.1),
]


def only(**fields) -> RealityParams:
    return dataclasses.replace(reality.OFF, **fields)


def test_switched_off_changes_nothing(world, params):
    world.reset(SCENE)
    clean = scanner.scan(world, SCAN)
    off = reality.scan(world, SCAN, reality.OFF, np.random.default_rng(1))
    assert off.dtype == clean.dtype and np.array_equal(off.view(np.uint32), clean.view(np.uint32))
    rng = np.random.default_rng(1)
    assert reality.draw_dynamics(SCENE, reality.OFF, params.world, rng) == SCENE
    assert reality.displace(SCENE, reality.draw_pose_error(reality.OFF, rng)) == SCENE
    assert reality.draw_tilt(reality.OFF, rng) == (0.0, 0.0)
    # Nothing drawn either: the generator is where it started.
    assert rng.random() == np.random.default_rng(1).random()


def test_switched_off_outcomes_are_bitwise_the_training_worlds(world, params):
    action = make_actions(params.actions)[0]
    world.reset(SCENE)
    reference = world.run_action(action, params.actions.success_fraction)
    rng = np.random.default_rng(3)
    objects = reality.draw_dynamics(SCENE, reality.OFF, params.world, rng)
    world.reset(reality.displace(objects, reality.draw_pose_error(reality.OFF, rng)))
    again = world.run_action(action, params.actions.success_fraction)
    assert again.progress_m == reference.progress_m
    assert again.end_pose == reference.end_pose
    assert np.array_equal(again.object_shift_m, reference.object_shift_m)


def _noise(world, profile, seed=0):
    world.reset([])
    clean = scanner.scan(world, FINE).astype(np.float64)
    noisy = reality.scan(world, FINE, profile, np.random.default_rng(seed)).astype(np.float64)
    hit = ~scanner.miss_mask(clean, FINE)
    return clean, noisy, hit


def test_range_noise_has_the_set_std(world):
    clean, noisy, hit = _noise(world, only(range_noise_std_m=0.01))
    assert hit.sum() > 5000
    std = (noisy - clean)[hit].std()
    assert std == pytest.approx(0.01, rel=0.04)
    assert np.array_equal(noisy[~hit], clean[~hit])


def test_downscaling_averages_four_readings(world):
    _, noisy, _ = _noise(world, only(range_noise_std_m=0.01, downscale=2))
    _, clean, _ = _noise(world, only(downscale=2))
    near = clean < 3.0  # all four readings of the pixel hit
    assert near.sum() > 4000
    assert (noisy - clean)[near].std() == pytest.approx(0.005, rel=0.05)


def test_dropouts_have_the_set_share(world):
    clean, noisy, hit = _noise(world, only(dropout_share=0.1))
    lost = (scanner.miss_mask(noisy, FINE) | np.isnan(noisy)) & hit
    assert lost[hit].mean() == pytest.approx(0.1, abs=0.01)
    assert np.array_equal(noisy[hit & ~lost], clean[hit & ~lost])
    # Read as the robot reads its scan: lost where the floor lies within range, unknown.
    reach = scanner.floor_reach(FINE, float(world.scanner_pose()[0][2]))
    assert np.isnan(noisy[lost & reach]).all() and (lost & reach).sum() > 100
    assert not np.isnan(noisy[~reach]).any()


def test_pixels_lost_after_averaging_are_unknown_where_the_floor_is_in_range(world):
    clean, noisy, hit = _noise(world, only(downscale=2, pixel_dropout_share=0.05))
    unknown = np.isnan(noisy)
    reach = scanner.floor_reach(FINE, float(world.scanner_pose()[0][2]))
    assert unknown[hit & reach].mean() == pytest.approx(0.05, abs=0.01)
    assert not unknown[~reach].any()


def test_dropped_readings_do_not_enter_the_downscaled_mean(world):
    clean2, _, hit = _noise(world, only(downscale=2))
    _, dropped, _ = _noise(world, only(downscale=2, dropout_share=0.2))
    # A pixel is a miss only if all four readings were lost (0.2^4): almost never.
    assert scanner.miss_mask(dropped, FINE)[hit].mean() < 0.01


def test_tilt_pitches_the_beams_by_the_drawn_angle(world, params):
    world.reset([])
    tilt = 3.0
    image = reality.scan(world, SCAN, only(tilt_std_deg=1.0), None, tilt_deg=(tilt, 0.0))
    pitch, _ = scanner.pixel_angles_deg(SCAN)
    h = params.robot.scanner_height_m
    effective = np.radians(pitch - tilt)
    down = effective < -0.15  # floor within range
    expected = h / np.sin(-effective[down])
    assert np.allclose(image[down, 30], expected, rtol=1e-5)
    assert not np.allclose(scanner.scan(world, SCAN)[down, 30], expected, rtol=1e-3)
    # Drawn per scan from the generator: two scans, two tilts.
    rng = np.random.default_rng(5)
    a = reality.scan(world, SCAN, only(tilt_std_deg=1.0), rng)
    b = reality.scan(world, SCAN, only(tilt_std_deg=1.0), rng)
    assert not np.array_equal(a, b)


def test_mass_and_friction_change_in_bullet(world, params):
    profile = only(mass_spread=0.3, friction_spread=0.3)
    objects = reality.draw_dynamics(SCENE, profile, params.world, np.random.default_rng(2))
    world.reset(objects)
    masses, frictions = [], []
    for i, o in enumerate(objects):
        info = object_dynamics(world, i)
        assert info["mass_kg"] == pytest.approx(o.mass_kg)
        assert info["friction"] == pytest.approx(o.friction)
        masses.append(info["mass_kg"] / params.world.object_mass_kg)
        frictions.append(info["friction"] / params.world.object_friction)
    for factors in (masses, frictions):
        assert all(0.7 <= f <= 1.3 for f in factors)
        assert len(set(np.round(factors, 6))) == len(factors)  # per object
        assert max(abs(f - 1) for f in factors) > 0.05


def test_pose_error_moves_the_scene_by_the_inverse_transform():
    o = [ObjectSpec("box", 0.3, 1.0, 0.0, 10.0)]
    (moved,) = reality.displace(o, (0.1, 0.0, 0.0))
    assert (moved.x, moved.y, moved.yaw_deg) == pytest.approx((0.9, 0.0, 10.0))
    (turned,) = reality.displace(o, (0.0, 0.0, 90.0))  # robot turned left: object on its right
    assert (turned.x, turned.y, turned.yaw_deg) == pytest.approx((0.0, -1.0, -80.0))
    profile = only(pose_std_m=0.02, pose_std_deg=2.0)
    draws = np.array(
        [reality.draw_pose_error(profile, np.random.default_rng(s)) for s in range(400)]
    )
    assert draws[:, :2].std() == pytest.approx(0.02, rel=0.15)
    assert draws[:, 2].std() == pytest.approx(2.0, rel=0.15)


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ({"dropout_share": 1.0}, "reality.dropout_share: must be in [0, 1)"),
        ({"mass_spread": -0.1}, "reality.mass_spread: must be in [0, 1)"),
        ({"downscale": 0}, "reality.downscale: must be in 1..4"),
        ({"range_noise_std_m": -1}, "reality.range_noise_std_m: must be >= 0"),
    ],
)
def test_bad_profile_values_name_the_field(section, message):
    with pytest.raises(ConfigError, match=re_escape(message)):
        load_params(PARAMS_YAML, overlay={"reality": section})


def re_escape(text):
    import re

    return re.escape(text)


# -- office objects ------------------------------------------------------------------------


def test_new_object_fields_are_opt_in_and_round_trip():
    old = ObjectSpec("cylinder_lying", 0.25, 1.0, -0.4, 90.0, length=0.5)
    assert list(old.to_dict()) == ["shape", "size", "x", "y", "yaw_deg", "length"]
    new = [office_object(name, 0.8, 20.0) for name in OFFICE_OBJECTS]
    assert scene_from_dict(scene_to_dict(new)) == new
    case = office_object("pc_case", 0.8, 0.0)
    assert case.size == 0.45 and case.height() == 0.45 and case.box_extents == (0.45, 0.2, 0.45)


@pytest.mark.parametrize(
    ("obj", "message"),
    [
        ({"shape": "sphere", "size": 0.3, "extents": [0.1, 0.2, 0.3]}, "only boxes have extents"),
        ({"shape": "box", "extents": [0.1, 0.2]}, "expected a list of 3 numbers"),
        ({"shape": "box", "extents": [0.1, -0.2, 0.3]}, "extents[1]: must be in (0, 5] m"),
        ({"shape": "box", "size": 0.2, "extents": [0.1, 0.2, 0.3]}, "size max(extents) or none"),
        ({"shape": "box", "size": 0.3, "mass_kg": 0}, "mass_kg: must be > 0"),
        ({"shape": "box", "size": 0.3, "friction": -1}, "friction: must be in [0, 10]"),
        ({"shape": "bin_upright", "size": 0.03}, "a bin must be wider"),
    ],
)
def test_bad_office_objects_name_the_problem(obj, message):
    with pytest.raises(SceneError, match=re_escape(message)):
        scene_from_dict({"objects": [{"x": 1, "y": 0, **obj}]})


def test_the_scanner_sees_inside_the_open_bin(world):
    bin_ = office_object("trash_bin", 1.0, 0.0)
    world.reset([bin_])
    # Straight down into the bin: its bottom (1 cm thick), not its rim or a solid top.
    down = world.cast_rays(np.array([[1.0, 0.0, 1.0]]), np.array([[1.0, 0.0, -1.0]]))
    assert down[0] * 2.0 == pytest.approx(1.0 - 0.01, abs=2e-3)
    # Down at a slant through the opening: the inside of the far wall.
    slant = world.cast_rays(np.array([[0.9, 0.0, 0.6]]), np.array([[1.3, 0.0, 0.0]]))
    hit = np.array([0.9, 0.0, 0.6]) + slant[0] * np.array([0.4, 0.0, -0.6])
    assert hit[0] == pytest.approx(1.0 + 0.15 - 0.01, abs=5e-3) and 0.0 < hit[2] < 0.4
    # A compound: the analytic caster does not know it, so every ray goes to Bullet.
    world.reset([bin_, SCENE[0]])
    rays = np.array([[2.0, y, 0.2] for y in np.linspace(-0.5, 0.5, 11)])
    assert np.array_equal(
        world.cast_rays(np.zeros((11, 3)), rays), world.cast_rays_bullet(np.zeros((11, 3)), rays)
    )


def test_the_pc_case_is_the_box_it_claims_to_be(world):
    world.reset([office_object("pc_case", 1.0, 0.0)])
    # Narrow front to the robot: 45 cm deep along x, so the near face is at 1.0 - 0.225.
    ahead = world.cast_rays(np.array([[0.0, 0.0, 0.3]]), np.array([[2.0, 0.0, 0.3]]))
    assert ahead[0] * 2.0 == pytest.approx(0.775, abs=1e-3)
    beside = world.cast_rays(np.array([[0.0, 0.12, 0.3]]), np.array([[2.0, 0.12, 0.3]]))
    assert beside[0] == 1.0  # 20 cm wide: a ray 12 cm off the axis passes
    over = world.cast_rays(np.array([[1.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]]))
    assert over[0] == pytest.approx(1.0 - 0.45, abs=1e-6)


def test_light_bin_is_pushed_heavy_case_is_not(world, params):
    forward = make_actions(params.actions)[0]
    results = {}
    for name in ("trash_bin", "pc_case"):
        world.reset([office_object(name, 0.6, 0.0)])
        results[name] = world.run_action(forward, params.actions.success_fraction)
    assert results["trash_bin"].success and results["trash_bin"].touched == (0,)
    assert results["trash_bin"].object_shift_m[0] > 0.2
    assert not results["pc_case"].success and results["pc_case"].touched == (0,)


def test_lying_bin_rolls_away(world, params):
    forward = make_actions(params.actions)[0]
    world.reset([office_object("trash_bin_lying", 0.6, 0.0)])
    outcome = world.run_action(forward, params.actions.success_fraction)
    assert outcome.success and outcome.touched == (0,)
    assert math.isfinite(outcome.object_shift_m[0]) and outcome.object_shift_m[0] > 0.2


# -- the experiment ----------------------------------------------------------------------


def _tiny_experiment(tiny_params):
    from traversa.learning.models import ConstantModel, ModelSet
    from traversa.perception.features import feature_layout

    n = feature_layout(tiny_params.scanner, tiny_params.features).n_features
    names = tiny_params.actions.names
    headings = tiny_params.actions.headings_deg
    model_set = ModelSet(
        tuple(ConstantModel(a, h, True) for a, h in zip(names, headings, strict=True)), n
    )
    return model_set


def test_a_placement_replays_exactly_and_the_profile_changes_it(world, tiny_params):
    from traversa.experiments import sim_to_real

    model_set = _tiny_experiment(tiny_params)
    (placement,) = [p for p in sim_to_real.fig6_placements(tiny_params) if p.bearing_deg == 0]
    runs = [
        sim_to_real.run_placement(
            world,
            tiny_params,
            model_set,
            placement,
            tiny_params.reality,
            sim_to_real.placement_rng(7, "reality", 0, 0),
        )
        for _ in range(2)
    ]
    a, b = runs
    assert np.array_equal(a.image.view(np.uint32), b.image.view(np.uint32))
    assert [o.progress_m for o in a.outcomes] == [o.progress_m for o in b.outcomes]
    assert a.run_objects == b.run_objects and a.tilt_deg == b.tilt_deg
    train = sim_to_real.run_placement(
        world, tiny_params, model_set, placement, reality.OFF, np.random.default_rng(0)
    )
    world.reset(list(placement.objects))
    assert np.array_equal(train.image, scanner.scan(world, tiny_params.scanner))
    assert not np.array_equal(train.image, a.image)
    assert train.run_objects[0] == list(placement.objects) != a.run_objects[0]


def test_accuracy_table_counts_both_errors():
    import pandas as pd

    from traversa.experiments.sim_to_real import accuracy_table

    rows = pd.DataFrame(
        {
            "world": ["reality"] * 4,
            "group": ["fig6"] * 4,
            "kind": ["box", "box", "box", "cylinder_upright"],
            "action": ["forward", "forward", "left_20", "forward"],
            "predicted": [True, False, True, True],
            "truth": [True, True, False, True],
        }
    )
    t = accuracy_table(rows).set_index(["kind", "action"])
    assert t.loc[("box", "forward"), "accuracy"] == 0.5
    assert t.loc[("box", "all"), "false_afforded"] == 1
    assert t.loc[("box", "all"), "false_eliminated"] == 1
    assert t.loc[("all", "all"), "accuracy"] == 0.5
    assert t.loc[("all", "forward"), "n"] == 3


def test_a_box_of_three_extents_reads_the_same_analytically_and_in_bullet(world):
    world.reset([office_object("pc_case", 0.7, 20.0), office_object("pc_case", 0.9, -30.0)])
    origin, rotation = world.scanner_pose()
    d = scanner.ray_directions(SCAN).reshape(-1, 3) @ rotation.T
    ends = origin + SCAN.max_range_m * d
    starts = np.broadcast_to(origin, ends.shape)
    analytic, bullet = world.cast_rays(starts, ends), world.cast_rays_bullet(starts, ends)
    agree = np.abs(analytic - bullet) * SCAN.max_range_m < 1e-3
    assert agree.mean() > 0.98
    on_case = origin[2] + analytic * SCAN.max_range_m * d[:, 2] > 0.01  # above the floor
    assert on_case.sum() > 50 and agree[on_case].mean() > 0.95


def test_same_physics_only_where_the_draws_after_the_scan_line_up(params):
    noisy, quiet = params.scanner, dataclasses.replace(params.scanner, noise_std_m=0.0)
    profile = params.reality
    harsher = dataclasses.replace(profile, range_noise_std_m=3 * profile.range_noise_std_m)
    assert reality.same_physics(profile, harsher, quiet)
    assert not reality.same_physics(profile, dataclasses.replace(harsher, pose_std_m=0.0), quiet)
    assert not reality.same_physics(profile, dataclasses.replace(profile, dropout_share=0.5), quiet)
    silent = dataclasses.replace(profile, range_noise_std_m=0.0)
    assert not reality.same_physics(profile, silent, quiet)  # the noiseless scan draws nothing
    assert reality.same_physics(profile, silent, noisy) == (noisy.noise_std_m > 0)


def test_profiles_of_the_same_physics_meet_the_same_outcomes(world, tiny_params):
    """What the perception study relies on to scan its harsh profile without its runs."""
    from traversa.experiments import sim_to_real

    placements = sim_to_real.fig6_placements(tiny_params)[:3]
    profile = tiny_params.reality
    harsh = dataclasses.replace(profile, range_noise_std_m=4 * profile.range_noise_std_m)
    assert reality.same_physics(profile, harsh, tiny_params.scanner)
    for i, placement in enumerate(placements):
        seen = [
            sim_to_real.observe_placement(
                world, tiny_params, placement, p, sim_to_real.placement_rng(7, "reality", i, 0)
            )
            for p in (profile, harsh)
        ]
        assert [o.progress_m for o in seen[0].outcomes] == [o.progress_m for o in seen[1].outcomes]
        assert seen[0].run_objects == seen[1].run_objects
        assert not np.array_equal(seen[0].image, seen[1].image)
        *_, image = sim_to_real.scan_placement(
            world, tiny_params, placement, harsh, sim_to_real.placement_rng(7, "reality", i, 0)
        )
        assert np.array_equal(image.view(np.uint32), seen[1].image.view(np.uint32))
