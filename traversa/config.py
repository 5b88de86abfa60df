"""Typed parameters read from ``params.yaml``, one frozen dataclass per section.

``params.yaml`` is the only place a value lives. The classes here give each field its
type, meaning and rule, never a default: ``load_params`` needs a complete file, and a
missing key, an unknown one or a wrong value is a ``ConfigError`` that names the field.
A variant of the committed parameters (tests/params_tiny.yaml, a study's tweak) is an
overlay: a partial mapping deep-merged over the file before it is validated.

pydantic validates, strictly: an integer field refuses 36.5, "36" and true, a float field
takes an integer as a float, a list becomes a tuple. The classes are pydantic dataclasses,
so real frozen dataclasses: ``dataclasses.replace`` (which validates again), ``asdict``,
``fields``, equality, hashing and pickling work as for any other.
"""

import dataclasses
import difflib
import operator
import re
import typing
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Annotated, Any

from pydantic import AfterValidator, ConfigDict, Strict, TypeAdapter, ValidationError
from pydantic.dataclasses import dataclass
from pydantic_core import PydanticCustomError

from traversa.errors import TraversaError, clip, read_document, shorten

SHAPES = ("box", "sphere", "cylinder_upright", "cylinder_lying")


class ConfigError(TraversaError):
    """A parameter file that is not what the pipeline expects; the message names the field."""


# -- rules: each failure reads ``<section>.<key>: <message>`` ------------------------------


def _fail(message: str, field: str | None = None) -> typing.NoReturn:
    """Reject a value; ``field`` (dotted, below the validated class) is the key to name."""
    raise PydanticCustomError("rule", message, {"field": field} if field else None)


def _require(ok: bool, field: str, message: str) -> None:
    """A check across keys, in ``__post_init__``: on failure, name ``field``."""
    if not ok:
        _fail(message, field)


def _rule(ok: Callable[[Any], bool], message: str | Callable[[Any], str]) -> AfterValidator:
    """A check of one key's value (``message`` may be made from the bad value)."""

    def check(value):
        if not ok(value):
            _fail(message(value) if callable(message) else message)
        return value

    return AfterValidator(check)


def _gt(bound) -> AfterValidator:
    return _rule(lambda v: v > bound, f"must be > {bound}")


def _ge(bound) -> AfterValidator:
    return _rule(lambda v: v >= bound, f"must be >= {bound}")


def _within(interval: str) -> AfterValidator:
    """``"(0, 1]"``: the value lies in this interval, brackets as in mathematics."""
    lo, hi = (float(x) for x in interval[1:-1].split(","))
    above = operator.gt if interval[0] == "(" else operator.ge
    below = operator.lt if interval[-1] == ")" else operator.le
    return _rule(lambda v: above(v, lo) and below(v, hi), f"must be in {interval}")


def _each(ok: Callable[[Any], bool], message: str) -> AfterValidator:
    return _rule(lambda values: all(ok(v) for v in values), message)


_NOT_EMPTY = _rule(len, "needs at least one value")
_UNIQUE = _rule(lambda v: len(set(v)) == len(v), "must be unique")

Int = Annotated[int, Strict()]  # 36.5, "36" and true are not integers
Float = Annotated[float, Strict()]  # an integer is one, as a float; true is not
Str = Annotated[str, Strict()]
Bool = Annotated[bool, Strict()]

Positive = Annotated[Float, _gt(0)]
NonNegative = Annotated[Float, _ge(0)]
Count = Annotated[Int, _ge(1)]
Natural = Annotated[Int, _ge(0)]
Seed = Natural
NonEmpty = Annotated[Str, _rule(bool, "must not be empty")]
Share = Annotated[Float, _within("[0, 1)")]

Shapes = Annotated[
    tuple[Str, ...],
    _rule(len, "needs at least one shape"),
    _rule(
        lambda v: set(v) <= set(SHAPES),
        lambda v: f"unknown shape {clip(next(s for s in v if s not in SHAPES))}; known: {SHAPES}",
    ),
]
Seeds = Annotated[
    tuple[Int, ...],
    _rule(lambda v: len(v) >= 2, "needs at least two seeds"),
    _each(lambda s: s >= 0, "seeds must be >= 0"),
    _UNIQUE,
]


def _increasing(item, smallest) -> Any:
    """A non-empty, strictly increasing tuple, the first value at least ``smallest``."""
    return Annotated[
        tuple[item, ...],
        _NOT_EMPTY,
        _each(lambda v: v >= smallest, f"values must be >= {smallest}"),
        _rule(lambda v: list(v) == sorted(set(v)), "must be strictly increasing"),
    ]


_section = dataclass(frozen=True, config=ConfigDict(extra="forbid", allow_inf_nan=False))


# -- the sections -------------------------------------------------------------------------


@_section
class WorldParams:
    """Physics of the simulated world: the integrator and the shared object material."""

    time_step_s: Annotated[Float, _within("(0, 0.05]")]
    """Physics step; 1/180 s gives the same outcomes as 1/240 s on 97% of sampled runs, 25% faster."""
    solver_iterations: Count
    """Constraint solver iterations per step (Bullet's default 10; pybullet sets 50)."""
    gravity_mps2: Positive
    floor_friction: NonNegative
    """Friction coefficient of the floor; Bullet multiplies the two bodies' coefficients."""
    object_mass_kg: Positive
    """Every object weighs the same whatever its shape and size, so only shape matters."""
    object_friction: NonNegative
    """Friction coefficient of every object's surface."""
    object_rolling_friction: NonNegative
    """Rolling resistance of every object (m); small, like a hard ball on a hard floor."""
    settle_steps: Natural
    """Steps simulated after building a scene; 0: objects are placed exactly at rest."""


@_section
class RobotParams:
    """The Kurt3D-like robot: its body, its drive, and where the scanner sits."""

    length_m: Positive
    width_m: Positive
    height_m: Positive
    """Total height including the scanner on top."""
    body_height_m: Positive
    """Height of the chassis box; the scanner head stands on it."""
    ground_clearance_m: NonNegative
    mass_kg: Positive
    max_speed_mps: Positive
    max_drive_force_n: Positive
    """Longitudinal force limit: the traction of 20 kg of rubber on the floor (mu ~0.3)."""
    max_lateral_force_n: Positive
    """Sideways grip of the wheels, limiting sideways skid."""
    max_drive_torque_nm: Positive
    """Yaw torque limit of the skid-steer drive."""
    scanner_height_m: Positive
    """Height of the scanner's optical centre above the floor."""
    scanner_forward_m: Float
    """Forward offset of the scanner from the robot's centre."""

    def __post_init__(self):
        _require(
            self.ground_clearance_m + self.body_height_m < self.height_m,
            "body_height_m",
            "chassis must be lower than the total height",
        )
        _require(
            self.scanner_height_m <= self.height_m,
            "scanner_height_m",
            "must be within the robot's height",
        )
        _require(
            abs(self.scanner_forward_m) < self.length_m / 2,
            "scanner_forward_m",
            "must be within the robot's length",
        )


@_section
class ActionParams:
    """The seven hand-coded actions: arcs whose chord points along each heading."""

    headings_deg: Annotated[
        tuple[Float, ...], _NOT_EMPTY, _each(lambda h: -90 < h < 90, "must be in (-90, 90)")
    ]
    """Direction of each action's displacement from the robot's facing; + is left."""
    names: Annotated[tuple[Str, ...], _UNIQUE]
    duration_s: Positive
    displacement_m: Positive
    """Length of the chord each action travels in free space."""
    success_fraction: Annotated[Float, _within("(0, 1]")]
    """An action succeeds if the robot gets this share of its expected displacement."""

    def __post_init__(self):
        _require(
            len(self.names) == len(self.headings_deg),
            "names",
            f"has {len(self.names)} names for {len(self.headings_deg)} headings",
        )


@_section
class ScannerParams:
    """The pitching SICK LMS200 of Kurt3D: rows are pitch angles, columns fan angles."""

    rows: Annotated[Int, _ge(2)]
    cols: Annotated[Int, _ge(2)]
    fan_deg: Annotated[Float, _within("(0, 180]")]
    """Horizontal opening of one 2D scan line (the SICK's fan)."""
    pitch_deg: Annotated[Float, _within("(0, 90)")]
    """The scanner pitches over +-pitch_deg; row 0 looks highest up."""
    max_range_m: Positive
    """Beams that hit nothing within this range read as this range."""
    supersample: Count
    """Cast supersample x supersample rays per pixel and average (2: 720x720 -> 360x360)."""
    noise_std_m: NonNegative
    """Std of Gaussian range noise (0: none); the SICK LMS200 is about 0.01 m."""


@_section
class FeatureParams:
    """The perceptual representation: grids over the range image, three distances and two
    angle histograms per grid."""

    grid_px: Annotated[Int, _ge(2)]
    bins: Count
    normals: Annotated[
        Str,
        _rule(
            lambda v: v in ("plane", "central"),
            lambda v: f"must be 'plane' or 'central', got {clip(v)}",
        ),
    ]
    """Normal estimator (see ``traversa.perception.features``): "plane", a least-squares plane over a
    window of about normal_support_m that stops at depth jumps, or "central", the cross
    product of 1-pixel central differences."""
    normal_support_m: Positive
    """"plane": half-width of a pixel's window at its range, seen face-on."""
    normal_max_px: Annotated[Int, _within("[1, 20]")]
    """"plane": the window's largest half-width in pixels (the halo of a grid subset - 1)."""
    depth_jump: Positive
    """"plane": neighbours whose ranges differ by more than this share of the nearer
    range (and by more than depth_jump_min_m) lie on two surfaces."""
    depth_jump_min_m: NonNegative


@_section
class SceneParams:
    """How the episodes' random scenes are drawn."""

    n_objects: Natural
    shapes: Shapes
    size_min_m: Positive
    size_max_m: Positive
    distance_min_m: Positive
    """Object centres lie at least this far from the robot's centre."""
    distance_max_m: Positive
    bearing_deg: Annotated[Float, _within("(0, 180]")]
    """Objects are scattered over [-bearing_deg, +bearing_deg] of the robot's front."""
    gap_m: NonNegative
    """Smallest clearance between any two objects' footprints, and to the robot."""

    def __post_init__(self):
        _require(self.size_max_m >= self.size_min_m, "size_max_m", "must be >= size_min_m")
        _require(
            self.distance_max_m > self.distance_min_m, "distance_max_m", "must be > distance_min_m"
        )


@_section
class EpisodeParams:
    """The labeled dataset: how many episodes, from which root seed, where to."""

    n_episodes: Count
    seed: Seed
    workers: Count
    out_dir: NonEmpty
    chunk_size: Count
    """Episodes per stored chunk: the unit of atomic writes and of resuming."""


@_section
class LearningParams:
    """The learning protocol of Sec. V-A: splits, ReliefF, threshold search, linear SVM."""

    n_test: Count
    """Episodes held out for the final test; they play no part in any choice."""
    n_relief: Annotated[Int, _ge(2)]
    """Training episodes that give the ReliefF weights; the rest pick the threshold."""
    relieff_neighbors: Count
    """ReliefF's k (hits and misses per instance); the paper does not give it."""
    candidate_counts: _increasing(Int, 1)
    """Thresholds tried: the weight of the m-th best feature, for each m here."""
    svm_c: Positive
    """Cost C of the linear SVM (the paper's "tolerance parameter set as 1")."""
    split_seed: Seed
    """Seed of the random train/test split of the main run."""
    spread_seeds: Seeds
    """Seeds of the extra random splits that measure the spread over splits."""
    curve_sizes: _increasing(Int, 4)
    """Training episodes (half ReliefF, half threshold choice) of the learning curve."""
    models_path: NonEmpty
    """Where the seven final models are saved (JSON)."""
    stability_episodes: Count
    """Test episodes replayed with jittered scenes to measure how often labels flip."""
    stability_shift_m: NonNegative
    """Largest shift of each object in x and in y in those replays (uniform)."""
    stability_yaw_deg: NonNegative
    """Largest turn of each object in those replays (uniform)."""


@_section
class SceneSweepParams:
    """The reach of the scenes swept: smaller datasets with other ``scenes.distance_max_m``,
    each run through the protocol at a third of its size per part."""

    distance_max_m: _increasing(Float, 0.0)
    """Outer radius of the objects' half-annulus, one dataset each."""
    n_episodes: Annotated[Int, _ge(6)]
    """Episodes per dataset: a third each for ReliefF, the threshold choice and the test."""
    seeds: Annotated[
        tuple[Int, ...],
        _rule(len, "needs at least one seed"),
        _each(lambda s: s >= 0, "seeds must be >= 0"),
    ]
    """Random splits per dataset."""
    out_dir: NonEmpty


@_section
class GeneralizationParams:
    """Table I (Sec. V-C): one object ahead of the robot, one action, models trained on
    subsets of the object types and tested on each type alone.

    One dataset per shape (``episodes_per_shape`` episodes each), so every type has exactly
    as many episodes. The object lies on the robot's path and within the action's reach, so
    the physics, not the placement, decides every outcome.
    """

    action: NonEmpty
    """The one action tried (the paper: forward only); must be one of ``actions.names``."""
    episodes_per_shape: Count
    seed: Seed
    """Root seed; each shape's dataset gets its own child seed of it."""
    workers: Count
    out_dir: NonEmpty
    """One sub-folder per shape."""
    chunk_size: Count
    size_min_m: Positive
    size_max_m: Positive
    gap_min_m: NonNegative
    """Free distance, along the path, from the robot's front to the object's footprint circle."""
    gap_max_m: NonNegative
    """Kept well below the 0.54 m the forward action needs to succeed, so a blocking object
    is always met before success."""
    lateral_max_m: NonNegative
    """The object's centre lies within +-this of the path's centre line (robot half-width
    0.165 m), so the object is on the path."""
    n_test_per_shape: Count
    """Test episodes of each shape per split; they play no part in any choice."""
    n_relief: Annotated[Int, _ge(2)]
    """Training episodes per case that give the ReliefF weights."""
    n_select: Count
    """Training episodes per case that choose the weight threshold; the training set of
    every case is n_relief + n_select episodes, shared equally by the case's shapes."""
    split_seeds: Seeds
    """One random split (test sets, training draws) per seed; Table I is mean +- std."""

    def __post_init__(self):
        _require(self.size_max_m >= self.size_min_m, "size_max_m", "must be >= size_min_m")
        _require(self.gap_max_m >= self.gap_min_m, "gap_max_m", "must be >= gap_min_m")
        needed = self.n_test_per_shape + self.n_relief + self.n_select
        _require(
            self.episodes_per_shape >= needed,
            "episodes_per_shape",
            f"{self.episodes_per_shape} is fewer than n_test_per_shape + n_relief + n_select "
            f"({needed}), which a one-shape case needs",
        )


@_section
class RealityParams:
    """The "reality" profile of Sec. V-D's substitute: how a real Kurt3D differs from the
    training world. All zero: the training world, bit for bit."""

    range_noise_std_m: NonNegative
    """Gaussian range noise of hit pixels; the SICK LMS200's error is of the order of 1 cm."""
    dropout_share: Share
    """Share of hit pixels whose echo is lost (dark, shiny, grazing): they read max range."""
    tilt_std_deg: Annotated[Float, _within("[0, 10]")]
    """Std of the scanner's pitch and roll offset, drawn per scan (servo and mount play)."""
    downscale: Annotated[Int, _rule(lambda v: 1 <= v <= 4, "must be in 1..4")]
    """The real scan has downscale x the image's rows and columns, and each pixel is the
    mean of its valid readings (the paper's 720 x 720 -> 360 x 360); 1: read as is."""
    mass_spread: Share
    """Each object's mass is its nominal one times U(1 - spread, 1 + spread)."""
    friction_spread: Share
    """Each object's friction is its nominal one times U(1 - spread, 1 + spread)."""
    pose_std_m: NonNegative
    """Std of the robot's start position error (x and y), drawn per scan and per action run."""
    pose_std_deg: NonNegative
    """Std of the robot's start heading error."""


_Distances = Annotated[tuple[Float, ...], _NOT_EMPTY, _each(lambda v: v > 0, "must be > 0")]
_Bearings = Annotated[
    tuple[Float, ...], _NOT_EMPTY, _each(lambda v: abs(v) <= 90, "must be in [-90, 90]")
]


@_section
class SimToRealParams:
    """The experiment of Sec. V-D / Fig. 6: single objects over a grid of placements in
    front of the robot, in the training world and in the reality profile."""

    shapes: Shapes
    """The two sets of experiments (the paper: boxes, then cylinders)."""
    size_m: Annotated[Float, _within("(0, 1]")]
    """Box edge, or cylinder diameter and height."""
    distances_m: _Distances
    """Distances of the object's centre from the robot's centre."""
    bearings_deg: _Bearings
    office_distances_m: _Distances
    office_bearings_deg: _Bearings
    repeats: Count
    """Independent draws of the reality profile per placement (the training world has one)."""
    seed: Seed
    record_placements: Natural
    """Reality-profile placements written to the rerun recording."""
    ablation_every: Count
    """The ablation of the profile runs every this-many-th Fig. 6 placement, one draw each."""
    workers: Count
    """Processes the placements run on (``traversa.engine``); no result depends on it."""


@_section
class RoomParams:
    """The walled room of Sec. V-B that the robot wanders in after learning."""

    size_m: Annotated[Float, _ge(1.0)]
    """Inner side of the square room, centred on the robot's start (the origin)."""
    wall_thickness_m: Positive
    wall_height_m: Positive
    """Higher than the robot's scanner, so a wall reads as a wall."""
    n_objects: Natural
    shapes: Shapes
    size_min_m: Positive
    size_max_m: Positive
    gap_m: NonNegative
    """Smallest clearance between objects' footprint circles, to the walls and to the
    robot's start footprint."""

    def __post_init__(self):
        _require(self.size_max_m >= self.size_min_m, "size_max_m", "must be >= size_min_m")
        _require(
            self.size_max_m * 2 < self.size_m,
            "size_max_m",
            f"objects of {self.size_max_m} m do not fit a {self.size_m} m room",
        )


@_section
class WanderingParams:
    """The room runs of Sec. V-B: how many rooms and actions, and the baselines' settings."""

    n_rooms: Count
    """Rooms drawn; every controller wanders each of them from the same start."""
    n_actions: Count
    """Actions per run (one run: one controller in one room)."""
    seed: Seed
    """Root seed: each room's layout and each run's random turns are spawned from it."""
    obstacle_margin_m: NonNegative
    """Obstacle avoidance: clearance added around the robot's swept footprint."""
    obstacle_floor_m: Positive
    """Obstacle avoidance: scan points higher than this above the floor are obstacles."""
    decision_margin: NonNegative
    """The learned controller takes an action only if its model's decision value exceeds
    this (the paper: 0, the sign): a false "afforded" costs a stop, a false "not
    afforded" only the ask of the next action (docs/wandering.md)."""
    turn_in_place_deg: Annotated[
        tuple[Float, Float],
        _each(lambda a: 0 < a <= 180, "must be in (0, 180]"),
        _rule(lambda v: len(v) == 2 and v[0] <= v[1], "must be [low, high] with low <= high"),
    ]
    """A random turn (no action afforded) turns on the spot by an angle drawn uniformly from
    this range, to either side (the paper: "a random turn"): from a state pressed against a
    box none of the seven forward-driving actions leaves (docs/wandering.md)."""
    variants_run: Bool
    """Also run the other learned controllers of ``wandering.LEARNED`` (each takes a
    deviation away: no veto, the episodes' models alone, or both); reported apart."""
    record_every: Count
    """Physics steps between recorded trajectory samples."""
    economy_repeats: Count
    """Repeats of each timing in the economy table (the median is kept)."""
    workers: Count
    """Processes that run the untimed room runs (``wandering.run_rooms``); the timed
    ``affordance`` runs stay in the calling process, alone. No result depends on it."""


@_section
class ExperienceParams:
    """The robot's own experience (a deviation, README "Deviations"): walks through
    training rooms drawn like ``room`` from their own seed, every state labeled by trying
    every action from it; the wandering robot's models learn from it beside the episodes."""

    n_rooms: Annotated[Int, _rule(lambda v: v >= 3, "must be >= 3 (ReliefF, selection, test)")]
    """Training rooms, one walk each (never the rooms of ``wandering``: another seed)."""
    steps_per_room: Count
    """States per walk: each is scanned and labeled, then the robot makes its move."""
    policy: Annotated[
        Str,
        _rule(
            lambda v: v in ("random", "mixed"),
            lambda v: f"unknown {clip(v)}; known: ['random', 'mixed']",
        ),
    ]
    """How the walking robot moves on: ``random`` (any action) or ``mixed`` (half the time
    the first action in priority order that succeeds); see ``experience.POLICIES``."""
    seed: Seed
    workers: Count
    out_dir: NonEmpty
    test_share: Annotated[Float, _within("(0, 1)")]
    """Share of the walks held out (whole walks: a walk's states are alike) to test on."""
    max_features: Count
    """The threshold search tries only ``learning.candidate_counts`` up to this: the
    paper's models kept 100-400 features, and beyond 400 the search curves of the
    experienced models are flat within a point while every feature costs perception time."""
    models_path: NonEmpty
    """The models learned from the episodes and the walks together."""


@_section
class PerceptionStudyParams:
    """The normal estimator and the training scanner's noise, measured side by side: the
    episodes' scenes rescanned (their labels are the physics', whatever the scanner),
    each variant learned and tested on the same splits, then met in the reality profile."""

    n_episodes: Annotated[Int, _ge(6)]
    """The first n episodes of the dataset: a third each for ReliefF, threshold and test."""
    noise_std_m: Annotated[tuple[Float, ...], _NOT_EMPTY, _each(lambda v: v >= 0, "must be >= 0")]
    """Training scanner noise levels (scanner.noise_std_m) tried."""
    supports_m: Annotated[tuple[Float, ...], _each(lambda v: v > 0, "must be > 0")]
    """normal_support_m of the "plane" variants; "central" is always one variant."""
    split_seed: Seed
    seed: Seed
    """Root of the rescans' noise draws and of the reality placements' draws."""
    floor_draws: Count
    """Noisy scans of the empty floor per variant for the floor-bin share."""
    harsh_range_noise_std_m: NonNegative
    """Range noise per reading of the harsh reality profile (2 cm: 1 cm per averaged pixel,
    a scanner read at the image's resolution with 1 cm of noise, as a real scan is)."""
    workers: Count
    out_dir: NonEmpty


@_section
class CuriosityParams:
    """Curiosity-driven learning (beyond the paper: Ugur et al., ICDL 2007): a bootstrap of
    random interactions picks each action's features (ReliefF) and trains its SVM; then
    each new percept is interacted with only when the SVM's output lies in a band around
    the hyperplane (docs/curiosity.md)."""

    seeds: Seeds
    """One random split (``learning``'s sizes) and stream order per seed: mean +- std."""
    bootstrap_sizes: _increasing(Int, 2)
    """Random interactions before curiosity starts, one run each (the figure's panels)."""
    band_widths: Annotated[
        tuple[Float, ...], _NOT_EMPTY, _each(lambda v: v > 0, "must be > 0"), _UNIQUE
    ]
    """Half-widths of the curiosity band in units of the SVM's margin: a percept is
    interacted with when |w.x + b| < width (1: inside the margin). The first is the
    headline one (``budget_within_1pt``)."""
    n_features: Count
    """Features kept per action: the top ReliefF weights of the labelled interactions."""
    retrain_every: Count
    """An action's SVM is refitted after every this-many of its new interactions."""
    refresh_every: Natural
    """ReliefF is run again on an action's labelled interactions after every this-many of
    them (0: never; the bootstrap's features are kept)."""
    budgets: _increasing(Int, 1)
    """Interactions per action at which both learners are scored on the test episodes."""
    live_scenes: Annotated[Int, _ge(3)]
    """Scenes of the short live demo against the Gymnasium scene environment (the first
    of the first seed's stream, rebuilt from their seeds), the bootstrap's included."""
    live_bootstrap: Annotated[Int, _ge(2)]
    """Scenes that bootstrap the live demo (every action tried on each)."""

    def __post_init__(self):
        _require(self.live_bootstrap < self.live_scenes, "live_bootstrap", "must be < live_scenes")


#: A dask scheduler's address (``traversa.engine`` checks ``--scheduler`` with it too).
SCHEDULER_ADDRESS = re.compile(r"^(tcp|tls)://(\[[0-9a-fA-F:]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


def is_scheduler_address(value: str) -> bool:
    match = SCHEDULER_ADDRESS.match(value)
    return match is not None and 0 < int(match.group(3)) < 65536


@_section
class EngineParams:
    """Where parallel loops run (``traversa.engine``); no result depends on it, so no
    stage lists this section."""

    scheduler: Annotated[Str, _rule(is_scheduler_address, "expected tcp://HOST:PORT")] | None
    """A running dask scheduler (``tcp://HOST:PORT``) whose workers take the tasks; null: a
    LocalCluster of the section's ``workers`` on this machine (one: no cluster at all)."""


@_section
class Params:
    """All of ``params.yaml``; the checks here are the ones across sections."""

    world: WorldParams
    robot: RobotParams
    actions: ActionParams
    scanner: ScannerParams
    features: FeatureParams
    scenes: SceneParams
    episodes: EpisodeParams
    learning: LearningParams
    scene_sweep: SceneSweepParams
    generalization: GeneralizationParams
    reality: RealityParams
    sim_to_real: SimToRealParams
    room: RoomParams
    wandering: WanderingParams
    experience: ExperienceParams
    perception_study: PerceptionStudyParams
    curiosity: CuriosityParams
    engine: EngineParams

    def __post_init__(self):
        img, f = self.scanner, self.features
        g = f.grid_px
        _require(
            img.rows % g == 0 and img.cols % g == 0,
            "features.grid_px",
            f"{g} does not divide the {img.rows} x {img.cols} range image",
        )
        _require(
            f.normals == "central" or f.normal_max_px + 1 < g,
            "features.normal_max_px",
            f"{f.normal_max_px}: a grid's plane windows must reach less than a grid beyond it"
            f" (normal_max_px + 1 < grid_px = {g})",
        )
        _require(
            min(self.scene_sweep.distance_max_m) > self.scenes.distance_min_m,
            "scene_sweep.distance_max_m",
            f"values must be > scenes.distance_min_m ({self.scenes.distance_min_m})",
        )
        _require(
            min(self.learning.candidate_counts) <= self.experience.max_features,
            "experience.max_features",
            f"{self.experience.max_features} is below every learning.candidate_counts value",
        )
        _require(
            self.generalization.action in self.actions.names,
            "generalization.action",
            f"{clip(self.generalization.action)} is not one of actions.names {list(self.actions.names)}",
        )


# -- loading ------------------------------------------------------------------------------

_PARAMS = TypeAdapter(Params)
_MESSAGES = {  # pydantic's error types, in the words of a YAML file
    "int_type": "expected an integer",
    "float_type": "expected a number",
    "finite_number": "expected a finite number",
    "string_type": "expected a string",
    "bool_type": "expected true/false",
    "tuple_type": "expected a list",
    "dataclass_type": "expected a mapping",
}


def _one_line(error: dict) -> str:
    """One of pydantic's errors as ``section.key: what is wrong``."""
    loc = error["loc"]
    field = (error.get("ctx") or {}).get("field")
    if field:
        loc = (*loc, *field.split("."))
    where = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in loc).lstrip(".")
    kind = error["type"]
    if kind == "unexpected_keyword_argument":
        cls = Params
        for part in loc[:-1]:
            cls = typing.get_type_hints(cls)[part]
        known = [f.name for f in dataclasses.fields(cls)]
        close = difflib.get_close_matches(str(loc[-1]), known, n=1)
        message = "unknown key" if len(loc) > 1 else "unknown section"
        message += f" (did you mean {close[0]!r}?)" if close else ""
    elif kind == "missing":
        message = "missing key" if len(loc) > 1 else "missing section"
    elif kind in _MESSAGES:
        message = f"{_MESSAGES[kind]}, got {clip(error['input'])}"
    else:
        message = shorten(" ".join(error["msg"].split()), 200)
    return f"{where}: {message}" if where else message


def merge(base: Mapping, overlay: Mapping) -> dict:
    """``base`` with ``overlay``'s values: mappings merge key by key, other values replace."""
    out = dict(base)
    for key, value in overlay.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            value = merge(out[key], value)
        out[key] = value
    return out


def params_from_dict(data: Mapping) -> Params:
    """Validate a complete parsed mapping; every problem is a ConfigError naming the field."""
    try:
        return _PARAMS.validate_python(data)
    except ValidationError as exc:
        raise ConfigError(_one_line(exc.errors(include_url=False)[0])) from None


def read_yaml(path: str | Path) -> dict:
    """The mapping a YAML file holds, or a one-line ConfigError naming the file."""
    data = read_document(path, ConfigError, syntax="yaml")
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of sections, got {clip(data)}")
    return data


def load_params(path: str | Path, overlay: str | Path | Mapping | None = None) -> Params:
    """Read and validate the complete ``path``, with ``overlay`` (a partial mapping, or a
    YAML file of one) merged over it first."""
    data, where = read_yaml(path), str(path)
    if overlay is not None:
        if not isinstance(overlay, Mapping):
            where, overlay = f"{path} + {overlay}", read_yaml(overlay)
        data = merge(data, overlay)
    try:
        return params_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
