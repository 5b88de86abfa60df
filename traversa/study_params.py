"""The sections of the studies on top of the paper's core: Table I's generalization, the
reality profile and sim-to-real, the room, wandering and experience, the perception study
and curiosity (``traversa.config.Params`` holds them beside the core's)."""

from typing import Annotated

from traversa.config_rules import (
    _NOT_EMPTY,
    _UNIQUE,
    Bool,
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
    Share,
    Str,
    _each,
    _ge,
    _increasing,
    _require,
    _rule,
    _section,
    _within,
)
from traversa.errors import clip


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
    """Share of hit readings whose echo is lost (dark, shiny, grazing): they read max
    range, before the readings are averaged to the image (``downscale``)."""
    pixel_dropout_share: Share
    """Share of the image's hit pixels lost after averaging: lost echoes at the final
    resolution (a scanner read at it, a depth camera's holes); they read max range."""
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
    """Also run the other learned controllers of ``wandering.LEARNED``: each deviation
    taken away from the deployed robot, all four (the paper's robot), and each added alone
    to the paper's robot (``traversa.experiments.deviations``); reported apart."""
    record_every: Count
    """Physics steps between recorded trajectory samples."""
    economy_repeats: Count
    """Repeats of each timing in the economy table (the fastest is kept)."""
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
class MissingDataParams:
    """Unknown is not free: the test episodes' scenes rescanned with the readings a real
    sensor loses, measured against the physics' labels (``traversa.experiments.missing_data``)."""

    n_scenes: Annotated[Int, _ge(1)]
    """The first n of the learning split's test episodes, rescanned."""
    lost_shares: Annotated[
        tuple[Float, ...], _NOT_EMPTY, _each(lambda v: 0 < v < 1, "must be in (0, 1)")
    ]
    """Shares of the hit pixels whose echo is lost at the final resolution."""
    noise_std_m: NonNegative
    """Range noise added to the lost-echo images in a second row each."""
    sparse_share: Annotated[Float, _rule(lambda v: 0 < v < 1, "must be in (0, 1)")]
    """A dense cloud decimated to this share of its points, at random."""
    row_step: Annotated[Int, _ge(2)]
    """A dense cloud of every n-th scan row only."""
    camera_fov_deg: Annotated[
        tuple[Float, ...],
        _rule(
            lambda v: len(v) == 2 and all(0 < x < 180 for x in v),
            "must be [horizontal, vertical], each in (0, 180)",
        ),
    ]
    """A depth camera's field of view, centred on the heading: the rest is unknown."""
    seed: Seed
    workers: Count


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


@_section
class LearningWhileWanderingParams:
    """The robot learning from its own wandering (``traversa.experiments.learning_while_
    wandering``): rounds in the training rooms of ``experience`` with every action tried
    from each state met (the simulator's privilege), and the real robot's protocol, one
    outcome per state, beside random walks of the same budget."""

    seed: Seed
    """Root of every wander's random turns and exploration draws."""
    rounds: Count
    """Privileged rounds after round 0 (the episodes' models): each wanders, labels and relearns."""
    rooms_per_round: Annotated[Int, _ge(2)]
    """Training rooms wandered per round (whole walks: one is held out for the test)."""
    steps_per_room: Count
    """Actions per wander of a training room; each state met is labelled."""
    max_labelled_states: Count
    """The privileged rounds' budget: rounds x rooms_per_round x steps_per_room at most."""
    one_outcome_steps: Count
    """Steps of the one-outcome robot's own wandering (and of the random walks beside it)."""
    relearn_every: Count
    """The one-outcome models are relearned (and scored) every this many steps: whole
    wanders of ``steps_per_room``."""
    epsilon: Share
    """Share of steps on which the one-outcome robot executes another action than its
    decision (its exploration)."""
    band: NonNegative
    """On an exploration step, the action is drawn among those its model is unsure of,
    ``|f| < band`` (notebook 07's curiosity band, in units of the SVM's margin), or among
    all seven if it is sure of every one; 0: among all seven always (uniform)."""
    margins: _increasing(Float, 0)
    """Margins the privileged learner tries after each relearn, in runs from the starts of
    the round's training rooms: it acts on the most cautious that keeps ``distance_share``
    of the best distance there (``learning_while_wandering.choose_margin``). One value: no
    choice."""
    distance_share: Share
    """Share of the best tuning distance a more cautious margin must keep."""
    final_rooms: Count
    """Rooms the last point of each learner, the oracle and today's robot are scored in,
    the first ``final_rooms`` of ``wandering.seed``'s stream (notebook 04's
    ``wandering.n_rooms`` first, their runs reused): the targets are judged there, since
    one room's streak of stops moves a mean over a few rooms by more than the learners
    differ. The curves stay on 04's rooms."""
    workers: Count
    """Processes the wanders and the scoring runs go to (``traversa.engine``)."""
    models_path: NonEmpty
    """The last privileged round's models (for the notebook's recording)."""

    def __post_init__(self):
        states = self.rounds * self.rooms_per_round * self.steps_per_room
        _require(
            states <= self.max_labelled_states,
            "rounds",
            f"{self.rounds} rounds of {self.rooms_per_round} x {self.steps_per_room} label "
            f"{states} states, over max_labelled_states ({self.max_labelled_states})",
        )
        _require(
            self.relearn_every % self.steps_per_room == 0,
            "relearn_every",
            f"{self.relearn_every} is not whole wanders of steps_per_room ({self.steps_per_room})",
        )
        _require(
            self.one_outcome_steps % self.relearn_every == 0,
            "one_outcome_steps",
            f"{self.one_outcome_steps} is not a multiple of relearn_every ({self.relearn_every})",
        )
