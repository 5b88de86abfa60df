"""Typed parameters mirroring ``params.yaml``, one frozen dataclass per section.

Every value the pipeline uses comes from here, so a typo in ``params.yaml`` is an error
that names the field, not a default silently used.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from traversa.errors import TraversaError


class ConfigError(TraversaError):
    """A parameter file that is not what the pipeline expects; the message names the field."""


def _check(condition: bool, where: str, message: str) -> None:
    if not condition:
        raise ConfigError(f"{where}: {message}")


def _check_increasing(values, smallest: int, where: str) -> None:
    """A non-empty, strictly increasing list of numbers, the first at least ``smallest``."""
    _check(len(values) >= 1, where, "needs at least one value")
    _check(min(values) >= smallest, where, f"values must be >= {smallest}")
    _check(list(values) == sorted(set(values)), where, "must be strictly increasing")


@dataclass(frozen=True)
class WorldParams:
    """Physics of the simulated world: the integrator and the shared object material."""

    time_step_s: float = 1.0 / 180.0
    """Physics step; 1/180 s gives the same outcomes as 1/240 s on 97% of sampled runs, 25% faster."""
    solver_iterations: int = 10
    """Constraint solver iterations per step (Bullet's default 10; pybullet sets 50)."""
    gravity_mps2: float = 9.81
    floor_friction: float = 1.0
    """Friction coefficient of the floor; Bullet multiplies the two bodies' coefficients."""
    object_mass_kg: float = 12.0
    """Every object weighs the same whatever its shape and size, so only shape matters."""
    object_friction: float = 0.8
    """Friction coefficient of every object's surface."""
    object_rolling_friction: float = 0.0005
    """Rolling resistance of every object (m); small, like a hard ball on a hard floor."""
    settle_steps: int = 0
    """Steps simulated after building a scene; 0: objects are placed exactly at rest."""

    def validate(self, where: str) -> None:
        _check(0 < self.time_step_s <= 0.05, f"{where}.time_step_s", "must be in (0, 0.05] s")
        _check(self.solver_iterations >= 1, f"{where}.solver_iterations", "must be >= 1")
        _check(self.gravity_mps2 > 0, f"{where}.gravity_mps2", "must be > 0")
        for name in ("floor_friction", "object_friction", "object_rolling_friction"):
            _check(getattr(self, name) >= 0, f"{where}.{name}", "must be >= 0")
        _check(self.object_mass_kg > 0, f"{where}.object_mass_kg", "must be > 0")
        _check(self.settle_steps >= 0, f"{where}.settle_steps", "must be >= 0")


@dataclass(frozen=True)
class RobotParams:
    """The Kurt3D-like robot: its body, its drive, and where the scanner sits."""

    length_m: float = 0.45
    width_m: float = 0.33
    height_m: float = 0.47
    """Total height including the scanner on top."""
    body_height_m: float = 0.25
    """Height of the chassis box; the scanner head stands on it."""
    ground_clearance_m: float = 0.03
    mass_kg: float = 20.0
    max_speed_mps: float = 0.9
    max_drive_force_n: float = 60.0
    """Longitudinal force limit: the traction of 20 kg of rubber on the floor (mu ~0.3)."""
    max_lateral_force_n: float = 150.0
    """Sideways grip of the wheels, limiting sideways skid."""
    max_drive_torque_nm: float = 15.0
    """Yaw torque limit of the skid-steer drive."""
    scanner_height_m: float = 0.42
    """Height of the scanner's optical centre above the floor."""
    scanner_forward_m: float = 0.12
    """Forward offset of the scanner from the robot's centre."""

    def validate(self, where: str) -> None:
        for name in ("length_m", "width_m", "height_m", "body_height_m", "mass_kg"):
            _check(getattr(self, name) > 0, f"{where}.{name}", "must be > 0")
        for name in ("max_speed_mps", "max_drive_force_n", "max_lateral_force_n"):
            _check(getattr(self, name) > 0, f"{where}.{name}", "must be > 0")
        _check(self.max_drive_torque_nm > 0, f"{where}.max_drive_torque_nm", "must be > 0")
        _check(self.ground_clearance_m >= 0, f"{where}.ground_clearance_m", "must be >= 0")
        _check(
            self.ground_clearance_m + self.body_height_m < self.height_m,
            f"{where}.body_height_m",
            "chassis must be lower than the total height",
        )
        _check(
            0 < self.scanner_height_m <= self.height_m,
            f"{where}.scanner_height_m",
            "must be within the robot's height",
        )
        _check(
            abs(self.scanner_forward_m) < self.length_m / 2,
            f"{where}.scanner_forward_m",
            "must be within the robot's length",
        )


@dataclass(frozen=True)
class ActionParams:
    """The seven hand-coded actions: arcs whose chord points along each heading."""

    headings_deg: tuple[float, ...] = (0.0, 20.0, -20.0, 40.0, -40.0, 60.0, -60.0)
    """Direction of each action's displacement from the robot's facing; + is left."""
    names: tuple[str, ...] = (
        "forward",
        "left_20",
        "right_20",
        "left_40",
        "right_40",
        "left_60",
        "right_60",
    )
    duration_s: float = 1.2
    displacement_m: float = 0.6
    """Length of the chord each action travels in free space."""
    success_fraction: float = 0.9
    """An action succeeds if the robot gets this share of its expected displacement."""

    def validate(self, where: str) -> None:
        _check(len(self.headings_deg) >= 1, f"{where}.headings_deg", "needs at least one")
        _check(
            len(self.names) == len(self.headings_deg),
            f"{where}.names",
            f"has {len(self.names)} names for {len(self.headings_deg)} headings",
        )
        _check(len(set(self.names)) == len(self.names), f"{where}.names", "must be unique")
        for h in self.headings_deg:
            _check(-90 < h < 90, f"{where}.headings_deg", f"{h} is outside (-90, 90)")
        _check(self.duration_s > 0, f"{where}.duration_s", "must be > 0")
        _check(self.displacement_m > 0, f"{where}.displacement_m", "must be > 0")
        _check(0 < self.success_fraction <= 1, f"{where}.success_fraction", "must be in (0, 1]")


@dataclass(frozen=True)
class ScannerParams:
    """The pitching SICK LMS200 of Kurt3D: rows are pitch angles, columns fan angles."""

    rows: int = 360
    cols: int = 360
    fan_deg: float = 180.0
    """Horizontal opening of one 2D scan line (the SICK's fan)."""
    pitch_deg: float = 82.8
    """The scanner pitches over +-pitch_deg; row 0 looks highest up."""
    max_range_m: float = 4.0
    """Beams that hit nothing within this range read as this range."""
    supersample: int = 1
    """Cast supersample x supersample rays per pixel and average (2: 720x720 -> 360x360)."""
    noise_std_m: float = 0.0
    """Std of Gaussian range noise (0: none); the SICK LMS200 is about 0.01 m."""

    def validate(self, where: str) -> None:
        _check(self.rows >= 2, f"{where}.rows", "must be >= 2")
        _check(self.cols >= 2, f"{where}.cols", "must be >= 2")
        _check(0 < self.fan_deg <= 180, f"{where}.fan_deg", "must be in (0, 180]")
        _check(0 < self.pitch_deg < 90, f"{where}.pitch_deg", "must be in (0, 90)")
        _check(self.max_range_m > 0, f"{where}.max_range_m", "must be > 0")
        _check(self.supersample >= 1, f"{where}.supersample", "must be >= 1")
        _check(self.noise_std_m >= 0, f"{where}.noise_std_m", "must be >= 0")


@dataclass(frozen=True)
class FeatureParams:
    """The perceptual representation: grids over the range image, three distances and two
    angle histograms per grid."""

    grid_px: int = 12
    bins: int = 18
    normals: str = "plane"
    """Normal estimator (see ``traversa.perception.features``): "plane", a least-squares plane over a
    window of about normal_support_m that stops at depth jumps, or "central", the cross
    product of 1-pixel central differences."""
    normal_support_m: float = 0.04
    """"plane": half-width of a pixel's window at its range, seen face-on."""
    normal_max_px: int = 6
    """"plane": the window's largest half-width in pixels (the halo of a grid subset - 1)."""
    depth_jump: float = 0.15
    """"plane": neighbours whose ranges differ by more than this share of the nearer
    range (and by more than depth_jump_min_m) lie on two surfaces."""
    depth_jump_min_m: float = 0.06

    def validate(self, where: str) -> None:
        _check(self.grid_px >= 2, f"{where}.grid_px", "must be >= 2")
        _check(self.bins >= 1, f"{where}.bins", "must be >= 1")
        _check(
            self.normals in ("plane", "central"),
            f"{where}.normals",
            f"must be 'plane' or 'central', got {self.normals!r}",
        )
        _check(self.normal_support_m > 0, f"{where}.normal_support_m", "must be > 0")
        _check(1 <= self.normal_max_px <= 20, f"{where}.normal_max_px", "must be in [1, 20]")
        _check(self.depth_jump > 0, f"{where}.depth_jump", "must be > 0")
        _check(self.depth_jump_min_m >= 0, f"{where}.depth_jump_min_m", "must be >= 0")


@dataclass(frozen=True)
class SceneParams:
    """How the episodes' random scenes are drawn."""

    n_objects: int = 10
    shapes: tuple[str, ...] = ("box", "sphere", "cylinder_upright", "cylinder_lying")
    size_min_m: float = 0.2
    size_max_m: float = 0.4
    distance_min_m: float = 0.25
    """Object centres lie at least this far from the robot's centre."""
    distance_max_m: float = 2.5
    bearing_deg: float = 90.0
    """Objects are scattered over [-bearing_deg, +bearing_deg] of the robot's front."""
    gap_m: float = 0.02
    """Smallest clearance between any two objects' footprints, and to the robot."""

    def validate(self, where: str) -> None:
        _check(self.n_objects >= 0, f"{where}.n_objects", "must be >= 0")
        _check(len(self.shapes) >= 1, f"{where}.shapes", "needs at least one shape")
        for s in self.shapes:
            _check(s in SHAPES, f"{where}.shapes", f"unknown shape {s!r}; known: {SHAPES}")
        _check(self.size_min_m > 0, f"{where}.size_min_m", "must be > 0")
        _check(self.size_max_m >= self.size_min_m, f"{where}.size_max_m", "must be >= size_min_m")
        _check(self.distance_min_m > 0, f"{where}.distance_min_m", "must be > 0")
        _check(
            self.distance_max_m > self.distance_min_m,
            f"{where}.distance_max_m",
            "must be > distance_min_m",
        )
        _check(0 < self.bearing_deg <= 180, f"{where}.bearing_deg", "must be in (0, 180]")
        _check(self.gap_m >= 0, f"{where}.gap_m", "must be >= 0")


@dataclass(frozen=True)
class EpisodeParams:
    """The labeled dataset: how many episodes, from which root seed, where to."""

    n_episodes: int = 3000
    seed: int = 2007
    workers: int = 2
    out_dir: str = "data/episodes"
    chunk_size: int = 25
    """Episodes per stored chunk: the unit of atomic writes and of resuming."""

    def validate(self, where: str) -> None:
        _check(self.n_episodes >= 1, f"{where}.n_episodes", "must be >= 1")
        _check(self.seed >= 0, f"{where}.seed", "must be >= 0")
        _check(self.workers >= 1, f"{where}.workers", "must be >= 1")
        _check(self.chunk_size >= 1, f"{where}.chunk_size", "must be >= 1")
        _check(bool(self.out_dir), f"{where}.out_dir", "must not be empty")


@dataclass(frozen=True)
class LearningParams:
    """The learning protocol of Sec. V-A: splits, ReliefF, threshold search, linear SVM."""

    n_test: int = 1000
    """Episodes held out for the final test; they play no part in any choice."""
    n_relief: int = 1000
    """Training episodes that give the ReliefF weights; the rest pick the threshold."""
    relieff_neighbors: int = 10
    """ReliefF's k (hits and misses per instance); the paper does not give it."""
    candidate_counts: tuple[int, ...] = (5, 10, 20, 35, 50, 75, 100, 150, 200, 300, 400, 600, 800)
    """Thresholds tried: the weight of the m-th best feature, for each m here."""
    svm_c: float = 1.0
    """Cost C of the linear SVM (the paper's "tolerance parameter set as 1")."""
    split_seed: int = 2007
    """Seed of the random train/test split of the main run."""
    spread_seeds: tuple[int, ...] = (1, 2, 3, 4, 5)
    """Seeds of the extra random splits that measure the spread over splits."""
    curve_sizes: tuple[int, ...] = (100, 200, 500, 1000, 2000)
    """Training episodes (half ReliefF, half threshold choice) of the learning curve."""
    models_path: str = "data/models/affordances.json"
    """Where the seven final models are saved (JSON)."""
    stability_episodes: int = 300
    """Test episodes replayed with jittered scenes to measure how often labels flip."""
    stability_shift_m: float = 0.005
    """Largest shift of each object in x and in y in those replays (uniform)."""
    stability_yaw_deg: float = 0.5
    """Largest turn of each object in those replays (uniform)."""

    def validate(self, where: str) -> None:
        _check(self.n_test >= 1, f"{where}.n_test", "must be >= 1")
        _check(self.n_relief >= 2, f"{where}.n_relief", "must be >= 2")
        _check(self.relieff_neighbors >= 1, f"{where}.relieff_neighbors", "must be >= 1")
        _check_increasing(self.candidate_counts, 1, f"{where}.candidate_counts")
        _check(self.svm_c > 0, f"{where}.svm_c", "must be > 0")
        _check(self.split_seed >= 0, f"{where}.split_seed", "must be >= 0")
        _check(len(self.spread_seeds) >= 2, f"{where}.spread_seeds", "needs at least two seeds")
        _check(min(self.spread_seeds) >= 0, f"{where}.spread_seeds", "seeds must be >= 0")
        _check(
            len(set(self.spread_seeds)) == len(self.spread_seeds),
            f"{where}.spread_seeds",
            "must be unique",
        )
        _check_increasing(self.curve_sizes, 4, f"{where}.curve_sizes")
        _check(bool(self.models_path), f"{where}.models_path", "must not be empty")
        _check(self.stability_episodes >= 1, f"{where}.stability_episodes", "must be >= 1")
        _check(self.stability_shift_m >= 0, f"{where}.stability_shift_m", "must be >= 0")
        _check(self.stability_yaw_deg >= 0, f"{where}.stability_yaw_deg", "must be >= 0")


@dataclass(frozen=True)
class SceneSweepParams:
    """The reach of the scenes swept: smaller datasets with other ``scenes.distance_max_m``,
    each run through the protocol at a third of its size per part."""

    distance_max_m: tuple[float, ...] = (1.3, 1.8, 2.5)
    """Outer radius of the objects' half-annulus, one dataset each."""
    n_episodes: int = 1500
    """Episodes per dataset: a third each for ReliefF, the threshold choice and the test."""
    seeds: tuple[int, ...] = (1, 2)
    """Random splits per dataset."""
    out_dir: str = "data/scene_sweep"

    def validate(self, where: str) -> None:
        _check_increasing(self.distance_max_m, 0.0, f"{where}.distance_max_m")
        _check(self.n_episodes >= 6, f"{where}.n_episodes", "must be >= 6")
        _check(len(self.seeds) >= 1, f"{where}.seeds", "needs at least one seed")
        _check(min(self.seeds) >= 0, f"{where}.seeds", "seeds must be >= 0")
        _check(bool(self.out_dir), f"{where}.out_dir", "must not be empty")


@dataclass(frozen=True)
class GeneralizationParams:
    """Table I (Sec. V-C): one object ahead of the robot, one action, models trained on
    subsets of the object types and tested on each type alone.

    One dataset per shape (``episodes_per_shape`` episodes each), so every type has exactly
    as many episodes. The object lies on the robot's path and within the action's reach, so
    the physics, not the placement, decides every outcome.
    """

    action: str = "forward"
    """The one action tried (the paper: forward only); must be one of ``actions.names``."""
    episodes_per_shape: int = 1250
    seed: int = 2008
    """Root seed; each shape's dataset gets its own child seed of it."""
    workers: int = 2
    out_dir: str = "data/generalization"
    """One sub-folder per shape."""
    chunk_size: int = 50
    size_min_m: float = 0.2
    size_max_m: float = 0.4
    gap_min_m: float = 0.02
    """Free distance, along the path, from the robot's front to the object's footprint circle."""
    gap_max_m: float = 0.3
    """Kept well below the 0.54 m the forward action needs to succeed, so a blocking object
    is always met before success."""
    lateral_max_m: float = 0.15
    """The object's centre lies within +-this of the path's centre line (robot half-width
    0.165 m), so the object is on the path."""
    n_test_per_shape: int = 250
    """Test episodes of each shape per split; they play no part in any choice."""
    n_relief: int = 500
    """Training episodes per case that give the ReliefF weights."""
    n_select: int = 500
    """Training episodes per case that choose the weight threshold; the training set of
    every case is n_relief + n_select episodes, shared equally by the case's shapes."""
    split_seeds: tuple[int, ...] = (1, 2, 3, 4, 5)
    """One random split (test sets, training draws) per seed; Table I is mean +- std."""

    def validate(self, where: str) -> None:
        _check(bool(self.action), f"{where}.action", "must not be empty")
        _check(self.episodes_per_shape >= 1, f"{where}.episodes_per_shape", "must be >= 1")
        _check(self.seed >= 0, f"{where}.seed", "must be >= 0")
        _check(self.workers >= 1, f"{where}.workers", "must be >= 1")
        _check(bool(self.out_dir), f"{where}.out_dir", "must not be empty")
        _check(self.chunk_size >= 1, f"{where}.chunk_size", "must be >= 1")
        _check(self.size_min_m > 0, f"{where}.size_min_m", "must be > 0")
        _check(self.size_max_m >= self.size_min_m, f"{where}.size_max_m", "must be >= size_min_m")
        _check(self.gap_min_m >= 0, f"{where}.gap_min_m", "must be >= 0")
        _check(self.gap_max_m >= self.gap_min_m, f"{where}.gap_max_m", "must be >= gap_min_m")
        _check(self.lateral_max_m >= 0, f"{where}.lateral_max_m", "must be >= 0")
        _check(self.n_test_per_shape >= 1, f"{where}.n_test_per_shape", "must be >= 1")
        _check(self.n_relief >= 2, f"{where}.n_relief", "must be >= 2")
        _check(self.n_select >= 1, f"{where}.n_select", "must be >= 1")
        _check(
            self.episodes_per_shape >= self.n_test_per_shape + self.n_relief + self.n_select,
            f"{where}.episodes_per_shape",
            f"{self.episodes_per_shape} is fewer than n_test_per_shape + n_relief + n_select "
            f"({self.n_test_per_shape + self.n_relief + self.n_select}), which a one-shape "
            "case needs",
        )
        _check(len(self.split_seeds) >= 2, f"{where}.split_seeds", "needs at least two seeds")
        _check(min(self.split_seeds) >= 0, f"{where}.split_seeds", "seeds must be >= 0")
        _check(
            len(set(self.split_seeds)) == len(self.split_seeds),
            f"{where}.split_seeds",
            "must be unique",
        )


@dataclass(frozen=True)
class RealityParams:
    """The "reality" profile of Sec. V-D's substitute: how a real Kurt3D differs from the
    training world. All zero: the training world, bit for bit."""

    range_noise_std_m: float = 0.01
    """Gaussian range noise of hit pixels; the SICK LMS200's error is of the order of 1 cm."""
    dropout_share: float = 0.02
    """Share of hit pixels whose echo is lost (dark, shiny, grazing): they read max range."""
    tilt_std_deg: float = 0.5
    """Std of the scanner's pitch and roll offset, drawn per scan (servo and mount play)."""
    downscale: int = 2
    """The real scan has downscale x the image's rows and columns, and each pixel is the
    mean of its valid readings (the paper's 720 x 720 -> 360 x 360); 1: read as is."""
    mass_spread: float = 0.3
    """Each object's mass is its nominal one times U(1 - spread, 1 + spread)."""
    friction_spread: float = 0.3
    """Each object's friction is its nominal one times U(1 - spread, 1 + spread)."""
    pose_std_m: float = 0.02
    """Std of the robot's start position error (x and y), drawn per scan and per action run."""
    pose_std_deg: float = 2.0
    """Std of the robot's start heading error."""

    def validate(self, where: str) -> None:
        for name in ("range_noise_std_m", "tilt_std_deg", "pose_std_m", "pose_std_deg"):
            _check(getattr(self, name) >= 0, f"{where}.{name}", "must be >= 0")
        _check(0 <= self.dropout_share < 1, f"{where}.dropout_share", "must be in [0, 1)")
        for name in ("mass_spread", "friction_spread"):
            _check(0 <= getattr(self, name) < 1, f"{where}.{name}", "must be in [0, 1)")
        _check(self.tilt_std_deg <= 10, f"{where}.tilt_std_deg", "must be <= 10 deg")
        _check(1 <= self.downscale <= 4, f"{where}.downscale", "must be in 1..4")


@dataclass(frozen=True)
class SimToRealParams:
    """The experiment of Sec. V-D / Fig. 6: single objects over a grid of placements in
    front of the robot, in the training world and in the reality profile."""

    shapes: tuple[str, ...] = ("box", "cylinder_upright")
    """The two sets of experiments (the paper: boxes, then cylinders)."""
    size_m: float = 0.3
    """Box edge, or cylinder diameter and height."""
    distances_m: tuple[float, ...] = (0.5, 0.7, 0.9, 1.1, 1.3)
    """Distances of the object's centre from the robot's centre."""
    bearings_deg: tuple[float, ...] = (-60.0, -40.0, -20.0, 0.0, 20.0, 40.0, 60.0)
    office_distances_m: tuple[float, ...] = (0.6, 0.9)
    office_bearings_deg: tuple[float, ...] = (-20.0, 0.0, 20.0)
    repeats: int = 2
    """Independent draws of the reality profile per placement (the training world has one)."""
    seed: int = 2007
    record_placements: int = 4
    """Reality-profile placements written to the rerun recording."""
    ablation_every: int = 2
    """The ablation of the profile runs every this-many-th Fig. 6 placement, one draw each."""

    def validate(self, where: str) -> None:
        _check(len(self.shapes) >= 1, f"{where}.shapes", "needs at least one shape")
        for s in self.shapes:
            _check(s in SHAPES, f"{where}.shapes", f"unknown shape {s!r}; known: {SHAPES}")
        _check(0 < self.size_m <= 1, f"{where}.size_m", "must be in (0, 1] m")
        for name in ("distances_m", "office_distances_m"):
            values = getattr(self, name)
            _check(len(values) >= 1, f"{where}.{name}", "needs at least one value")
            _check(min(values) > 0, f"{where}.{name}", "must be > 0")
        for name in ("bearings_deg", "office_bearings_deg"):
            values = getattr(self, name)
            _check(len(values) >= 1, f"{where}.{name}", "needs at least one value")
            _check(max(abs(v) for v in values) <= 90, f"{where}.{name}", "must be in [-90, 90]")
        _check(self.repeats >= 1, f"{where}.repeats", "must be >= 1")
        _check(self.seed >= 0, f"{where}.seed", "must be >= 0")
        _check(self.record_placements >= 0, f"{where}.record_placements", "must be >= 0")
        _check(self.ablation_every >= 1, f"{where}.ablation_every", "must be >= 1")


SHAPES = ("box", "sphere", "cylinder_upright", "cylinder_lying")


@dataclass(frozen=True)
class RoomParams:
    """The walled room of Sec. V-B that the robot wanders in after learning."""

    size_m: float = 6.0
    """Inner side of the square room, centred on the robot's start (the origin)."""
    wall_thickness_m: float = 0.1
    wall_height_m: float = 0.6
    """Higher than the robot's scanner, so a wall reads as a wall."""
    n_objects: int = 40
    shapes: tuple[str, ...] = SHAPES
    size_min_m: float = 0.2
    size_max_m: float = 0.4
    gap_m: float = 0.05
    """Smallest clearance between objects' footprint circles, to the walls and to the
    robot's start footprint."""

    def validate(self, where: str) -> None:
        _check(self.size_m >= 1.0, f"{where}.size_m", "must be >= 1 m")
        _check(self.wall_thickness_m > 0, f"{where}.wall_thickness_m", "must be > 0")
        _check(self.wall_height_m > 0, f"{where}.wall_height_m", "must be > 0")
        _check(self.n_objects >= 0, f"{where}.n_objects", "must be >= 0")
        _check(len(self.shapes) >= 1, f"{where}.shapes", "needs at least one shape")
        for s in self.shapes:
            _check(s in SHAPES, f"{where}.shapes", f"unknown shape {s!r}; known: {SHAPES}")
        _check(self.size_min_m > 0, f"{where}.size_min_m", "must be > 0")
        _check(self.size_max_m >= self.size_min_m, f"{where}.size_max_m", "must be >= size_min_m")
        _check(self.gap_m >= 0, f"{where}.gap_m", "must be >= 0")
        _check(
            self.size_max_m * 2 < self.size_m,
            f"{where}.size_max_m",
            f"objects of {self.size_max_m} m do not fit a {self.size_m} m room",
        )


@dataclass(frozen=True)
class WanderingParams:
    """The room runs of Sec. V-B: how many rooms and actions, and the baselines' settings."""

    n_rooms: int = 5
    """Rooms drawn; every controller wanders each of them from the same start."""
    n_actions: int = 80
    """Actions per run (one run: one controller in one room)."""
    seed: int = 2007
    """Root seed: each room's layout and each run's random turns are spawned from it."""
    obstacle_margin_m: float = 0.05
    """Obstacle avoidance: clearance added around the robot's swept footprint."""
    obstacle_floor_m: float = 0.03
    """Obstacle avoidance: scan points higher than this above the floor are obstacles."""
    variants_run: bool = True
    """Also run the other learned controllers of ``wandering.LEARNED`` (each takes a
    deviation away: no veto, the episodes' models alone, or both); reported apart."""
    record_every: int = 8
    """Physics steps between recorded trajectory samples."""
    economy_repeats: int = 15
    """Repeats of each timing in the economy table (the median is kept)."""

    def validate(self, where: str) -> None:
        _check(self.n_rooms >= 1, f"{where}.n_rooms", "must be >= 1")
        _check(self.n_actions >= 1, f"{where}.n_actions", "must be >= 1")
        _check(self.seed >= 0, f"{where}.seed", "must be >= 0")
        _check(self.obstacle_margin_m >= 0, f"{where}.obstacle_margin_m", "must be >= 0")
        _check(self.obstacle_floor_m > 0, f"{where}.obstacle_floor_m", "must be > 0")
        _check(self.record_every >= 1, f"{where}.record_every", "must be >= 1")
        _check(self.economy_repeats >= 1, f"{where}.economy_repeats", "must be >= 1")


@dataclass(frozen=True)
class ExperienceParams:
    """The robot's own experience (a deviation, README "Deviations"): walks through
    training rooms drawn like ``room`` from their own seed, every state labeled by trying
    every action from it; the wandering robot's models learn from it beside the episodes."""

    n_rooms: int = 20
    """Training rooms, one walk each (never the rooms of ``wandering``: another seed)."""
    steps_per_room: int = 150
    """States per walk: each is scanned and labeled, then the robot makes its move."""
    policy: str = "random"
    """How the walking robot moves on: ``random`` (any action) or ``mixed`` (half the time
    the first action in priority order that succeeds); see ``experience.POLICIES``."""
    seed: int = 1977
    workers: int = 2
    out_dir: str = "data/experience"
    test_share: float = 0.3
    """Share of the walks held out (whole walks: a walk's states are alike) to test on."""
    max_features: int = 400
    """The threshold search tries only ``learning.candidate_counts`` up to this: the
    paper's models kept 100-400 features, and beyond 400 the search curves of the
    experienced models are flat within a point while every feature costs perception time."""
    models_path: str = "data/models_experienced/affordances.json"
    """The models learned from the episodes and the walks together."""

    def validate(self, where: str) -> None:
        _check(self.n_rooms >= 3, f"{where}.n_rooms", "must be >= 3 (ReliefF, selection, test)")
        _check(self.steps_per_room >= 1, f"{where}.steps_per_room", "must be >= 1")
        _check(
            self.policy in ("random", "mixed"),
            f"{where}.policy",
            f"unknown {self.policy!r}; known: ['random', 'mixed']",
        )
        _check(self.seed >= 0, f"{where}.seed", "must be >= 0")
        _check(self.workers >= 1, f"{where}.workers", "must be >= 1")
        _check(bool(self.out_dir), f"{where}.out_dir", "must not be empty")
        _check(0 < self.test_share < 1, f"{where}.test_share", "must be in (0, 1)")
        _check(self.max_features >= 1, f"{where}.max_features", "must be >= 1")
        _check(bool(self.models_path), f"{where}.models_path", "must not be empty")


@dataclass(frozen=True)
class PerceptionStudyParams:
    """The normal estimator and the training scanner's noise, measured side by side: the
    episodes' scenes rescanned (their labels are the physics', whatever the scanner),
    each variant learned and tested on the same splits, then met in the reality profile."""

    n_episodes: int = 1500
    """The first n episodes of the dataset: a third each for ReliefF, threshold and test."""
    noise_std_m: tuple[float, ...] = (0.0, 0.005, 0.01)
    """Training scanner noise levels (scanner.noise_std_m) tried."""
    supports_m: tuple[float, ...] = (0.02, 0.04, 0.06)
    """normal_support_m of the "plane" variants; "central" is always one variant."""
    split_seed: int = 1
    seed: int = 2007
    """Root of the rescans' noise draws and of the reality placements' draws."""
    floor_draws: int = 5
    """Noisy scans of the empty floor per variant for the floor-bin share."""
    harsh_range_noise_std_m: float = 0.02
    """Range noise per reading of the harsh reality profile (2 cm: 1 cm per averaged pixel,
    a scanner read at the image's resolution with 1 cm of noise, as a real scan is)."""
    workers: int = 2
    out_dir: str = "data/perception_study"

    def validate(self, where: str) -> None:
        _check(self.n_episodes >= 6, f"{where}.n_episodes", "must be >= 6")
        _check(len(self.noise_std_m) >= 1, f"{where}.noise_std_m", "needs at least one value")
        _check(min(self.noise_std_m) >= 0, f"{where}.noise_std_m", "must be >= 0")
        _check(min(self.supports_m, default=1) > 0, f"{where}.supports_m", "must be > 0")
        _check(self.split_seed >= 0, f"{where}.split_seed", "must be >= 0")
        _check(self.seed >= 0, f"{where}.seed", "must be >= 0")
        _check(self.floor_draws >= 1, f"{where}.floor_draws", "must be >= 1")
        _check(
            self.harsh_range_noise_std_m >= 0, f"{where}.harsh_range_noise_std_m", "must be >= 0"
        )
        _check(self.workers >= 1, f"{where}.workers", "must be >= 1")
        _check(bool(self.out_dir), f"{where}.out_dir", "must not be empty")


@dataclass(frozen=True)
class Params:
    """All of ``params.yaml``."""

    world: WorldParams = field(default_factory=WorldParams)
    robot: RobotParams = field(default_factory=RobotParams)
    actions: ActionParams = field(default_factory=ActionParams)
    scanner: ScannerParams = field(default_factory=ScannerParams)
    features: FeatureParams = field(default_factory=FeatureParams)
    scenes: SceneParams = field(default_factory=SceneParams)
    episodes: EpisodeParams = field(default_factory=EpisodeParams)
    learning: LearningParams = field(default_factory=LearningParams)
    scene_sweep: SceneSweepParams = field(default_factory=SceneSweepParams)
    generalization: GeneralizationParams = field(default_factory=GeneralizationParams)
    reality: RealityParams = field(default_factory=RealityParams)
    sim_to_real: SimToRealParams = field(default_factory=SimToRealParams)
    room: RoomParams = field(default_factory=RoomParams)
    wandering: WanderingParams = field(default_factory=WanderingParams)
    experience: ExperienceParams = field(default_factory=ExperienceParams)
    perception_study: PerceptionStudyParams = field(default_factory=PerceptionStudyParams)

    def validate(self) -> None:
        for f in dataclasses.fields(self):
            getattr(self, f.name).validate(f.name)
        img = self.scanner
        g = self.features.grid_px
        _check(
            img.rows % g == 0 and img.cols % g == 0,
            "features.grid_px",
            f"{g} does not divide the {img.rows} x {img.cols} range image",
        )
        k = self.features.normal_max_px
        _check(
            self.features.normals == "central" or k + 1 < g,
            "features.normal_max_px",
            f"{k}: a grid's plane windows must reach less than a grid beyond it"
            f" (normal_max_px + 1 < grid_px = {g})",
        )
        _check(
            min(self.scene_sweep.distance_max_m) > self.scenes.distance_min_m,
            "scene_sweep.distance_max_m",
            f"values must be > scenes.distance_min_m ({self.scenes.distance_min_m})",
        )
        _check(
            min(self.learning.candidate_counts) <= self.experience.max_features,
            "experience.max_features",
            f"{self.experience.max_features} is below every learning.candidate_counts value",
        )
        _check(
            self.generalization.action in self.actions.names,
            "generalization.action",
            f"{self.generalization.action!r} is not one of actions.names {list(self.actions.names)}",
        )


def _coerce(value, annotation, where: str):
    """Convert a YAML value to the annotated type, or raise naming the field."""
    origin = typing.get_origin(annotation)
    if origin is tuple:
        (item_type, _) = typing.get_args(annotation)
        _check(isinstance(value, list | tuple), where, f"expected a list, got {value!r}")
        return tuple(_coerce(v, item_type, f"{where}[{i}]") for i, v in enumerate(value))
    if origin in (typing.Union, types.UnionType):
        raise TypeError(f"unsupported annotation {annotation}")
    if annotation is bool:
        _check(isinstance(value, bool), where, f"expected true/false, got {value!r}")
        return value
    if annotation is int:
        _check(
            isinstance(value, int) and not isinstance(value, bool),
            where,
            f"expected an integer, got {value!r}",
        )
        return value
    if annotation is float:
        _check(
            isinstance(value, int | float) and not isinstance(value, bool),
            where,
            f"expected a number, got {value!r}",
        )
        _check(math.isfinite(value), where, f"expected a finite number, got {value!r}")
        return float(value)
    if annotation is str:
        _check(isinstance(value, str), where, f"expected a string, got {value!r}")
        return value
    if dataclasses.is_dataclass(annotation):
        return _build(annotation, value, where)
    raise TypeError(f"unsupported annotation {annotation}")


def _build(cls, data, where: str):
    _check(isinstance(data, dict), where, f"expected a mapping, got {data!r}")
    hints = typing.get_type_hints(cls)
    known = [f.name for f in dataclasses.fields(cls)]
    kwargs = {}
    for key, value in data.items():
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(
                f"{where}.{key}: unknown key{hint}" if where else f"{key}: unknown section{hint}"
            )
        kwargs[key] = _coerce(value, hints[key], f"{where}.{key}" if where else key)
    return cls(**kwargs)


def params_from_dict(data: dict) -> Params:
    """Build and validate parameters from a parsed mapping (missing keys take defaults)."""
    params = _build(Params, data or {}, "")
    params.validate()
    return params


def load_params(path: str | Path) -> Params:
    """Read and validate ``params.yaml``; every problem is a ConfigError naming the field."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    try:
        return params_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
