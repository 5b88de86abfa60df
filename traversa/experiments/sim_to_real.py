"""Sec. V-D / Fig. 6 without a real Kurt3D: one object placed over a grid of distances and
bearings in front of the robot; per placement, the actions the learned models eliminate
against what the physics says when each action is run, in the training world and in the
reality profile (``traversa.experiments.reality``). Also office objects never seen in training
(``traversa.experiments.office``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from traversa import engine
from traversa.config import Params, RealityParams
from traversa.experiments import office, reality
from traversa.learning import known
from traversa.learning.models import ModelSet
from traversa.perception import scanner
from traversa.perception.features import compute_features, feature_layout
from traversa.perception.tilt import tilt_rotation
from traversa.world.robot import make_actions
from traversa.world.scene import ObjectSpec
from traversa.world.sim import ActionOutcome, World

__all__ = [
    "WORLDS",
    "Placement",
    "PlacementResult",
    "accuracy_table",
    "fig6_placements",
    "office_placements",
    "run_experiment",
    "run_placement",
]

#: The two worlds compared: the one the models were trained in, and the perturbed one.
WORLDS = ("training", "reality")


@dataclass(frozen=True)
class Placement:
    """One object of kind ``kind`` at ``distance_m`` and ``bearing_deg`` from the robot."""

    group: str
    """"fig6" (the paper's box and cylinder sets) or "office"."""
    kind: str
    distance_m: float
    bearing_deg: float
    objects: tuple[ObjectSpec, ...]


def fig6_placements(params: Params) -> list[Placement]:
    """Each shape of ``sim_to_real.shapes`` over the distance x bearing grid."""
    p = params.sim_to_real
    out = []
    for shape in p.shapes:
        template = ObjectSpec(shape, p.size_m, 0.0, 0.0)
        for d in p.distances_m:
            for b in p.bearings_deg:
                out.append(Placement("fig6", shape, d, b, (office.place(template, d, b),)))
    return out


def office_placements(params: Params) -> list[Placement]:
    """Each office object (``office.OFFICE_OBJECTS``) over the office grid: on each
    action's heading, so that one action is in play (``office.in_play``)."""
    p = params.sim_to_real
    return [
        Placement("office", name, d, b, (office.office_object(name, d, b),))
        for name in office.OFFICE_OBJECTS
        for d in p.office_distances_m
        for b in p.office_bearings_deg
    ]


@dataclass
class PlacementResult:
    """What the models predicted from one scan, and what each action really did."""

    placement: Placement
    world: str
    repeat: int
    image: np.ndarray
    decisions: np.ndarray
    """(actions,) decision values; > 0: afforded."""
    outcomes: list[ActionOutcome]
    scan_objects: list[ObjectSpec]
    """The objects as built for the scan (displaced by the pose error, perturbed)."""
    tilt_deg: tuple[float, float] = (0.0, 0.0)
    run_objects: list[list[ObjectSpec]] = field(default_factory=list)
    """Per action, the objects as built for its run."""
    deployed_decisions: np.ndarray | None = None
    """(actions,) the deployed models' decision values from the same scan, if asked."""

    @property
    def predicted(self) -> np.ndarray:
        return self.decisions > 0

    @property
    def truth(self) -> np.ndarray:
        return np.array([o.success for o in self.outcomes])


def placement_key(world: str, placement_index: int, repeat: int) -> tuple[int, int, int]:
    """The spawn key of one (world, placement, repeat)'s draws."""
    return (WORLDS.index(world), placement_index, repeat)


def placement_rng(seed: int, world: str, placement_index: int, repeat: int):
    """The Generator of one (world, placement, repeat): independent of the run order."""
    key = placement_key(world, placement_index, repeat)
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))


@dataclass
class Observation:
    """One placement as the robot met it: the scan, and what each action really did."""

    image: np.ndarray
    outcomes: list[ActionOutcome]
    scan_objects: list[ObjectSpec]
    tilt_deg: tuple[float, float]
    run_objects: list[list[ObjectSpec]]

    @property
    def truth(self) -> np.ndarray:
        return np.array([o.success for o in self.outcomes])


def scan_placement(
    world: World,
    params: Params,
    placement: Placement,
    profile: RealityParams,
    rng: np.random.Generator,
):
    """The first half of :func:`observe_placement`, with its draws from ``rng``: the
    object's dynamics, the scan's pose error and tilt, and the scan. Returns (objects with
    their dynamics, the objects as scanned, tilt, image); the actions' runs draw next."""
    objects = reality.draw_dynamics(list(placement.objects), profile, params.world, rng)
    scan_objects = reality.displace(objects, reality.draw_pose_error(profile, rng))
    world.reset(scan_objects)
    tilt = reality.draw_tilt(profile, rng)
    image = reality.scan(world, params.scanner, profile, rng, tilt_deg=tilt)
    return objects, scan_objects, tilt, image


def observe_placement(
    world: World,
    params: Params,
    placement: Placement,
    profile: RealityParams,
    rng: np.random.Generator,
    record_every: int = 0,
) -> Observation:
    """Scan once, then run every action from a fresh start.

    The object's mass and friction are drawn once (the same physical object throughout);
    the robot's pose error is drawn for the scan and again for each action's run, as a
    robot put back at its mark starts each trial a little elsewhere.
    """
    actions = make_actions(params.actions)
    objects, scan_objects, tilt, image = scan_placement(world, params, placement, profile, rng)
    outcomes, run_objects = [], []
    for action in actions:
        run = reality.displace(objects, reality.draw_pose_error(profile, rng))
        world.reset(run)
        outcomes.append(world.run_action(action, params.actions.success_fraction, record_every))
        run_objects.append(run)
    return Observation(image, outcomes, scan_objects, tilt, run_objects)


def run_placement(
    world: World,
    params: Params,
    model_set: ModelSet,
    placement: Placement,
    profile: RealityParams,
    rng: np.random.Generator,
    world_name: str = "reality",
    repeat: int = 0,
    record_every: int = 0,
    deployed: ModelSet | None = None,
) -> PlacementResult:
    """Observe the placement (``observe_placement``) and predict every action from its
    scan, with ``model_set`` and, if given, the ``deployed`` models too. An action the
    scan's unknown pixels leave undecided is not afforded (``known.cautious_decision``)."""
    seen = observe_placement(world, params, placement, profile, rng, record_every)
    vector = compute_features(seen.image, params.scanner, params.features)
    per_grid = feature_layout(params.scanner, params.features).per_grid
    return PlacementResult(
        placement=placement,
        world=world_name,
        repeat=repeat,
        image=seen.image,
        decisions=known.cautious_decisions(model_set, vector, per_grid),
        deployed_decisions=None
        if deployed is None
        else known.cautious_decisions(deployed, vector, per_grid),
        outcomes=seen.outcomes,
        scan_objects=seen.scan_objects,
        tilt_deg=seen.tilt_deg,
        run_objects=seen.run_objects,
    )


def profile_of(world_name: str, params: Params) -> RealityParams:
    return reality.OFF if world_name == "training" else params.reality


def run_experiment(
    params: Params,
    model_set: ModelSet,
    placements: list[Placement],
    deployed: ModelSet | None = None,
):
    """Every placement once in the training world and ``repeats`` times in the reality
    profile; one row per (world, placement, repeat, action). With ``deployed``, those
    models' predictions from the same scans too (``deployed_predicted``)."""
    actions = make_actions(params.actions)
    if model_set.names != [a.name for a in actions]:
        raise ValueError(
            f"models are for {model_set.names}, actions are {[a.name for a in actions]}"
        )
    tasks = [
        (
            placement,
            i,
            profile_of(world_name, params),
            world_name,
            r,
            placement_key(world_name, i, r),
        )
        for world_name in WORLDS
        for i, placement in enumerate(placements)
        for r in range(1 if world_name == "training" else params.sim_to_real.repeats)
    ]
    results = _run_placements(params, model_set, tasks, deployed)
    return pd.DataFrame([row for rows in results for row in rows])


@dataclass
class _PlacementWorker:
    """What an engine worker keeps between placements: the parameters, models and a world."""

    params: Params
    model_set: ModelSet
    actions: list
    world: World
    deployed: ModelSet | None = None

    def close(self) -> None:
        self.world.close()


def _placement_worker(
    params: Params, model_set: ModelSet, deployed: ModelSet | None = None
) -> _PlacementWorker:
    world = World(params.world, params.robot)
    return _PlacementWorker(params, model_set, make_actions(params.actions), world, deployed)


def _placement_rows(worker: _PlacementWorker, task) -> list[dict]:
    placement, index, profile, world_name, repeat, key = task
    params = worker.params
    rng = np.random.default_rng(np.random.SeedSequence(params.sim_to_real.seed, spawn_key=key))
    result = run_placement(
        worker.world,
        params,
        worker.model_set,
        placement,
        profile,
        rng,
        world_name,
        repeat,
        deployed=worker.deployed,
    )
    return result_rows(result, index, worker.actions)


def _run_placements(params: Params, model_set: ModelSet, tasks, deployed=None) -> list[list[dict]]:
    """Each task's rows, in task order, on ``sim_to_real.workers`` processes (each
    placement draws from its own key, so the rows do not depend on the workers)."""
    return list(
        engine.run(
            _placement_worker,
            (params, model_set, deployed),
            _placement_rows,
            tasks,
            workers=params.sim_to_real.workers,
            scheduler=params.engine.scheduler,
            progress=False,
        )
    )


def result_rows(result: PlacementResult, index: int, actions) -> list[dict]:
    p = result.placement
    rows = [
        {
            "world": result.world,
            "group": p.group,
            "kind": p.kind,
            "placement": index,
            "distance_m": p.distance_m,
            "bearing_deg": p.bearing_deg,
            "repeat": result.repeat,
            "action": a.name,
            "heading_deg": a.heading_deg,
            "decision": float(value),
            "predicted": bool(value > 0),
            "truth": bool(o.success),
            "progress_m": float(o.progress_m),
            "touched": bool(o.touched),
            "max_object_shift_m": float(o.object_shift_m.max()) if len(o.object_shift_m) else 0.0,
        }
        for a, value, o in zip(actions, result.decisions, result.outcomes, strict=True)
    ]
    if result.deployed_decisions is not None:
        for row, value in zip(rows, result.deployed_decisions, strict=True):
            row["deployed_decision"] = float(value)
            row["deployed_predicted"] = bool(value > 0)
    return rows


def deployed_accuracy(rows: pd.DataFrame) -> pd.DataFrame:
    """Per world and group, over every action: the scenes-only models' accuracy and the
    deployed ones' on the same scans and runs, beside the majority answer's (the share
    of the runs' more common outcome)."""
    out = []
    for (world, group), part in rows.groupby(["world", "group"], sort=False):
        truth = part["truth"]
        out.append(
            {
                "world": world,
                "group": group,
                "n": len(part),
                "scenes_only": float((part["predicted"] == truth).mean()),
                "deployed": float((part["deployed_predicted"] == truth).mean()),
                "majority": float(max(truth.mean(), 1 - truth.mean())),
            }
        )
    return pd.DataFrame(out)


def accuracy_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Accuracy per world, object kind and action, with "all" rows for every action and
    every kind: share of predictions equal to the physics, and the two kinds of error."""
    rows = rows.assign(
        correct=rows["predicted"] == rows["truth"],
        false_afforded=rows["predicted"] & ~rows["truth"],
        false_eliminated=~rows["predicted"] & rows["truth"],
    )
    parts = []
    for kind_key in ("kind", None):
        for action_key in ("action", None):
            keys = ["world", "group"] + [k for k in (kind_key, action_key) if k]
            g = rows.groupby(keys, sort=False)
            t = g.agg(
                n=("correct", "size"),
                accuracy=("correct", "mean"),
                afforded_share=("truth", "mean"),
                false_afforded=("false_afforded", "sum"),
                false_eliminated=("false_eliminated", "sum"),
            ).reset_index()
            if kind_key is None:
                t["kind"] = "all"
            if action_key is None:
                t["action"] = "all"
            parts.append(t)
    table = pd.concat(parts, ignore_index=True)
    columns = ["world", "group", "kind", "action", "n", "accuracy", "afforded_share"]
    return table[columns + ["false_afforded", "false_eliminated"]]


def outcome_flips(rows: pd.DataFrame) -> pd.DataFrame:
    """Per group and kind: share of (placement, action) whose physics outcome in the
    reality profile differs from the training world's (the profile changed the truth)."""
    train = rows[rows["world"] == "training"].set_index(["group", "placement", "action"])["truth"]
    real = rows[rows["world"] == "reality"]
    reference = train.loc[list(zip(real["group"], real["placement"], real["action"], strict=True))]
    real = real.assign(flipped=real["truth"].to_numpy() != reference.to_numpy())
    return real.groupby(["group", "kind"], sort=False)["flipped"].mean().reset_index()


def traversability(rows: pd.DataFrame) -> pd.DataFrame:
    """Per world and office object, how often each run succeeded while the robot touched
    the object (it pushed or rolled it away): what the physics says it affords."""
    office = rows[rows["group"] == "office"]
    g = office.groupby(["world", "kind"], sort=False)
    touched = office[office["touched"]].groupby(["world", "kind"], sort=False)
    out = g.agg(runs=("truth", "size"), afforded_share=("truth", "mean")).reset_index()
    t = touched.agg(touched_runs=("truth", "size"), afforded_when_touched=("truth", "mean"))
    return out.merge(t.reset_index(), on=["world", "kind"], how="left")


def points_in_world(result: PlacementResult, params: Params, world: World) -> np.ndarray:
    """The scan's points in the world frame the world was built in for the scan."""
    world.reset(result.scan_objects)
    origin, rotation = world.scanner_pose()
    tilt = tilt_rotation(*result.tilt_deg)
    return scanner.scan_points(result.image, params.scanner) @ (rotation @ tilt).T + origin


def ablation_profiles(profile: RealityParams) -> dict[str, RealityParams]:
    """The profile, each of its perturbations alone, the range noise alone at a fifth and
    a half of its value, and all but the range noise; every variant reads the scan at
    the profile's ``downscale``."""
    base = dataclasses.replace(reality.OFF, downscale=profile.downscale)
    alone = {
        "range noise": ("range_noise_std_m",),
        "dropouts": ("dropout_share", "pixel_dropout_share"),
        "tilt": ("tilt_std_deg",),
        "mass and friction": ("mass_spread", "friction_spread"),
        "pose": ("pose_std_m", "pose_std_deg"),
    }
    out = {"all": profile}
    for name, fields in alone.items():
        out[f"{name} only"] = dataclasses.replace(base, **{f: getattr(profile, f) for f in fields})
    for share in (0.2, 0.5):
        noise = profile.range_noise_std_m * share
        out[f"range noise {noise * 1000:.0f} mm only"] = dataclasses.replace(
            base, range_noise_std_m=noise
        )
    out["all but range noise"] = dataclasses.replace(profile, range_noise_std_m=0.0)
    out["downscale only"] = base
    return out


def run_ablation(params: Params, model_set: ModelSet, placements: list[Placement]):
    """Accuracy over ``placements`` (one draw each) under each ablation profile."""
    profiles = ablation_profiles(params.reality)
    tasks = [
        (placement, i, profile, name, 0, (len(WORLDS) + v, i, 0))
        for v, (name, profile) in enumerate(profiles.items())
        for i, placement in enumerate(placements)
    ]
    done = _run_placements(params, model_set, tasks)  # profile-major, as the tasks
    n = len(placements)
    records = []
    for v, name in enumerate(profiles):
        frame = pd.DataFrame([row for rows in done[v * n : (v + 1) * n] for row in rows])
        records.append(
            {
                "profile": name,
                "n": len(frame),
                "accuracy": float((frame["predicted"] == frame["truth"]).mean()),
                "afforded_share": float(frame["truth"].mean()),
                "predicted_afforded_share": float(frame["predicted"].mean()),
            }
        )
    return pd.DataFrame(records)


def recorded_indices(placements: list[Placement], n: int) -> list[int]:
    """Up to ``n`` placements, one per kind in order of appearance: each kind's nearest
    placement, the most nearly straight ahead among those (where the action decisions
    are hardest)."""
    best: dict[str, int] = {}
    for i, p in enumerate(placements):
        j = best.get(p.kind)
        if j is None or (p.distance_m, abs(p.bearing_deg)) < (
            placements[j].distance_m,
            abs(placements[j].bearing_deg),
        ):
            best[p.kind] = i
    return list(best.values())[: max(n, 0)]


def summary(
    rows: pd.DataFrame,
    table: pd.DataFrame,
    ablation: pd.DataFrame,
    shift: pd.DataFrame | None = None,
) -> dict:
    """The numbers of the stage's metrics file: accuracy per world, group, kind and action,
    how often the profile changed the physics' verdict, the ablation, and (``shift``, of
    ``decision_shift``) how often range noise alone flips each model's prediction."""

    def pick(world, group, kind="all", action="all"):
        t = table[
            (table["world"] == world)
            & (table["group"] == group)
            & (table["kind"] == kind)
            & (table["action"] == action)
        ]
        return round(float(t["accuracy"].iloc[0]), 4) if len(t) else None

    out = {"n_rows": int(len(rows))}
    for group in sorted(rows["group"].unique()):
        kinds = list(dict.fromkeys(rows.loc[rows["group"] == group, "kind"]))
        actions = list(dict.fromkeys(rows["action"]))
        out[group] = {
            world: {
                "accuracy": pick(world, group),
                "by_kind": {k: pick(world, group, k) for k in kinds},
                "by_action": {a: pick(world, group, "all", a) for a in actions},
            }
            for world in WORLDS
        }
    flips = outcome_flips(rows)
    out["physics_changed_by_profile"] = {
        f"{r.group}/{r.kind}": round(float(r.flipped), 4) for r in flips.itertuples()
    }
    if (rows["group"] == "office").any():
        for world, entry in office.in_play_accuracy(rows).items():
            out["office"][world]["in_play"] = entry
        out["office_afforded_share_in_physics"] = {
            f"{r.world}/{r.kind}": round(float(r.afforded_share), 4)
            for r in traversability(rows).itertuples()
        }
    out["ablation_accuracy"] = {
        r.profile: round(float(r.accuracy), 4) for r in ablation.itertuples()
    }
    if shift is not None:
        out["range_noise_flipped_share"] = {
            r.action: round(float(r.flipped_share), 4) for r in shift.itertuples()
        }
    return out


def replays(results: list[PlacementResult], indices, rows: pd.DataFrame) -> bool:
    """Whether re-run placements gave the experiment's predictions and outcomes exactly."""
    for result, i in zip(results, indices, strict=True):
        mine = rows[(rows["world"] == "reality") & (rows["placement"] == i) & (rows["repeat"] == 0)]
        if not np.array_equal(mine["decision"].to_numpy(), result.decisions):
            return False
        if not np.array_equal(mine["truth"].to_numpy(), result.truth):
            return False
    return True


def decision_shift(
    params: Params, model_set: ModelSet, placements: list[Placement], profile: RealityParams
):
    """Why a perturbation costs accuracy: per placement, the same scene scanned clean and
    through ``profile``; per action, the mean decision value of each, the share of
    placements whose predicted class flipped, and the features that moved the decision
    most (mean of weight x change of the scaled feature over the placements).

    Returns (per-action table, top-3 features per action table).
    """
    from traversa.perception.features import feature_index_table

    names = feature_index_table(params.scanner, params.features)
    clean, noisy = [], []
    world = World(params.world, params.robot)
    try:
        for i, placement in enumerate(placements):
            rng = np.random.default_rng(
                np.random.SeedSequence(params.sim_to_real.seed, spawn_key=(1000, i))
            )
            world.reset(list(placement.objects))
            image = scanner.scan(world, params.scanner)
            clean.append(compute_features(image, params.scanner, params.features))
            image = reality.scan(world, params.scanner, profile, rng)
            noisy.append(compute_features(image, params.scanner, params.features))
    finally:
        world.close()
    clean, noisy = np.stack(clean), np.stack(noisy)
    summary_rows, top_rows = [], []
    for m in model_set.models:
        a = np.broadcast_to(m.decision(clean[:, m.feature_indices]), (len(clean),))
        b = np.broadcast_to(m.decision(noisy[:, m.feature_indices]), (len(noisy),))
        summary_rows.append(
            {
                "action": m.name,
                "features": len(m.feature_indices),
                "mean_decision_clean": float(a.mean()),
                "mean_decision_perturbed": float(b.mean()),
                "flipped_share": float(((a > 0) != (b > 0)).mean()),
            }
        )
        if not hasattr(m, "weights"):
            continue
        shift = (
            (m.scale(noisy[:, m.feature_indices]) - m.scale(clean[:, m.feature_indices]))
            * m.weights
        ).mean(axis=0)
        for k in np.argsort(-np.abs(shift))[:3]:
            row = names.loc[m.feature_indices[k]]
            top_rows.append(
                {
                    "action": m.name,
                    "feature": row["name"],
                    "kind": row["kind"],
                    "bin_centre_deg": row["bin_centre_deg"],
                    "grid_row": int(row["grid_row"]),
                    "grid_col": int(row["grid_col"]),
                    "mean_decision_change": float(shift[k]),
                }
            )
    return pd.DataFrame(summary_rows), pd.DataFrame(top_rows)
