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
import re
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated

from pydantic import TypeAdapter, ValidationError

from traversa.config_rules import (
    _NOT_EMPTY,
    _UNIQUE,
    ConfigError,
    Count,
    Float,
    Int,
    Natural,
    NonEmpty,
    NonNegative,
    Positive,
    Seed,
    Seeds,
    Shapes,
    Str,
    _each,
    _ge,
    _increasing,
    _require,
    _rule,
    _section,
    _within,
)
from traversa.config_rules import SHAPES as SHAPES  # the scenes' shapes, named with the rules
from traversa.errors import clip, read_document, shorten
from traversa.study_params import (
    CuriosityParams,
    ExperienceParams,
    GeneralizationParams,
    LearningWhileWanderingParams,
    MissingDataParams,
    PerceptionStudyParams,
    RealityParams,
    RoomParams,
    SimToRealParams,
    WanderingParams,
)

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
    missing_data: MissingDataParams
    curiosity: CuriosityParams
    learning_while_wandering: LearningWhileWanderingParams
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
        lw, e = self.learning_while_wandering, self.experience
        _require(
            lw.steps_per_room <= e.steps_per_room and lw.rounds * lw.rooms_per_round <= e.n_rooms,
            "learning_while_wandering.rounds",
            f"{lw.rounds} x {lw.rooms_per_round} wanders of {lw.steps_per_room} steps: more than "
            f"the experience's {e.n_rooms} walks of {e.steps_per_room} to compare them with",
        )
        _require(
            lw.final_rooms >= self.wandering.n_rooms,
            "learning_while_wandering.final_rooms",
            f"{lw.final_rooms} is fewer than wandering.n_rooms ({self.wandering.n_rooms}):"
            " the last points are scored in 04's rooms and more",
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
