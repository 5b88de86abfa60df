"""The robot's own experience: walks through training rooms, every state met labeled by
trying every action from it (a deviation from the paper, see README "Deviations").

The paper's episodes start at rest with every object apart from the robot. A wandering
robot is mostly elsewhere: pressed against the box that just stopped it, beside a ball it
pushed, next to a wall. Models learned from the episodes alone afford forward in most of
those contact states and the robot pushes on against the box (notebook 04,
``benchmarks/diagnose_stuck.py``). Here the robot wanders training rooms, drawn like the
room of Sec. V-B but from their own seed (never the rooms it is evaluated in), and at every
state of its walk it scans, then tries each action from that very state (Bullet's
saveState/restoreState) and records what the physics made of it: the same kind of labeled
episode as the paper's, from the states a wandering robot actually meets.

A walk is one stored chunk of the ordinary dataset machinery (``episodes.generate``,
``dataset.load_dataset``): ``RoomWalks`` stands in for the scene sampler, so the dataset's
fingerprint names the walks, resuming keeps finished walks, and each walk runs in its own
world from its own seed (the same bytes whatever the number of workers).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from traversa.config import ExperienceParams, Params, RoomParams
from traversa.control.priorities import default_priorities
from traversa.experiments.episodes import EpisodeResult, episode_seeds
from traversa.fingerprints import fingerprint
from traversa.learning.models import ModelSet, load_models, params_fingerprint
from traversa.learning.training import (
    ProtocolResult,
    Split,
    balanced_accuracy,
    confusion,
    run_on_split,
    split_indices,
)
from traversa.perception import features as feature_module
from traversa.perception import scanner
from traversa.storage.dataset import fingerprint as dataset_fingerprint
from traversa.storage.dataset import load_dataset
from traversa.world.robot import make_actions
from traversa.world.room import objects_at, sample_room
from traversa.world.scene import ObjectSpec
from traversa.world.sim import World

__all__ = [
    "POLICIES",
    "RoomWalks",
    "WalkRunner",
    "accuracy_table",
    "combined_split",
    "experience_params",
    "learn_with_experience",
    "load_experienced_models",
    "label_actions",
    "load_walks",
    "models_fingerprint",
    "observe_state",
    "test_parts",
    "training_rooms",
    "walks_of",
]

#: How the walking robot chooses its next move. ``random``: any action, uniformly (it
#: bumps into everything, as an infant robot would); ``mixed``: half the time the first
#: action in priority order that its look-ahead saw succeed (it travels as the wandering
#: robot does), else a random one.
POLICIES = ("random", "mixed")


@dataclass(frozen=True)
class RoomWalks:
    """Identifies an experience dataset (its fields enter the dataset's fingerprint) and
    makes its runner: ``steps`` states per walk, one training room per walk."""

    room: RoomParams
    steps: int
    policy: str

    def make_runner(self, params: Params) -> WalkRunner:
        return WalkRunner(params, self)


def experience_params(params: Params) -> Params:
    """The parameters the experience dataset is generated with: an ``episodes`` section
    holding its count (rooms x steps), root seed, folder and one walk per chunk."""
    e = params.experience
    episodes = dataclasses.replace(
        params.episodes,
        n_episodes=e.n_rooms * e.steps_per_room,
        seed=e.seed,
        workers=e.workers,
        out_dir=e.out_dir,
        chunk_size=e.steps_per_room,
    )
    return dataclasses.replace(params, episodes=episodes)


def walks_of(params: Params) -> RoomWalks:
    e: ExperienceParams = params.experience
    return RoomWalks(room=params.room, steps=e.steps_per_room, policy=e.policy)


def models_fingerprint(params: Params) -> str:
    """Hash of what makes the experienced models: the episodes' and learning parameters
    (``models.params_fingerprint``), the walks' dataset and how the walks are split."""
    e = params.experience
    return fingerprint(
        {
            "models": params_fingerprint(params),
            "walks": dataset_fingerprint(experience_params(params), walks_of(params)),
            "test_share": e.test_share,
            "max_features": e.max_features,
        }
    )


def load_walks(params: Params, root: str | Path = "."):
    """The experience dataset of ``params`` (a ``dataset.Dataset``), checked; its folder
    is ``experience.out_dir`` under ``root``."""
    return load_dataset(
        Path(root) / params.experience.out_dir, experience_params(params), walks_of(params)
    )


def load_experienced_models(params: Params, root: str | Path = ".") -> ModelSet:
    """The models learned from the episodes and the walks, checked against ``params``."""
    path = Path(root) / params.experience.models_path
    return load_models(path, params, models_fingerprint(params))


def _in_robot_frame(objects: list[ObjectSpec], pose) -> list[ObjectSpec]:
    """Object footprints as the robot at ``pose`` sees them (x ahead, y to the left)."""
    x0, y0, yaw0 = pose
    c, s = math.cos(yaw0), math.sin(yaw0)
    return [
        dataclasses.replace(
            o,
            x=round(c * (o.x - x0) + s * (o.y - y0), 4),
            y=round(-s * (o.x - x0) + c * (o.y - y0), 4),
            yaw_deg=round((o.yaw_deg - math.degrees(yaw0)) % 180.0, 2),
        )
        for o in objects
    ]


def label_actions(world: World, actions, success_fraction: float) -> list:
    """Every action's outcome from the world's current state, each run from the same
    snapshot (Bullet's saveState/restoreState); the world is left in that state."""
    state, clock = world.save_state(), world.time_s
    outcomes = []
    try:
        for action in actions:
            world.restore_state(state, clock)
            outcomes.append(world.run_action(action, success_fraction))
        world.restore_state(state, clock)
    finally:
        world.remove_state(state)
    return outcomes


def observe_state(world: World, params: Params, actions, rng: np.random.Generator) -> tuple:
    """The current state scanned in full, its features, and every action's outcome from it
    (``label_actions``): (image, features, outcomes). A walk's state, and a privileged
    wandering robot's."""
    image = scanner.scan(world, params.scanner, rng=rng)
    vector = feature_module.compute_features(image, params.scanner, params.features)
    return image, vector, label_actions(world, actions, params.actions.success_fraction)


def walk_room(walk_seed: int, room: RoomParams, params: Params):
    """The training room of the walk of ``walk_seed`` and the seed of its moves."""
    layout_seed, moves_seed = np.random.SeedSequence(int(walk_seed)).spawn(2)
    return sample_room(layout_seed, room, params.robot), moves_seed


def training_rooms(params: Params) -> list:
    """The ``experience.n_rooms`` training rooms the walks run in (each walk's first seed,
    as ``episodes.generate`` hands the chunks out), never the rooms of ``wandering``."""
    e = params.experience
    seeds = episode_seeds(e.seed, e.n_rooms * e.steps_per_room)[:: e.steps_per_room]
    return [walk_room(s, params.room, params)[0] for s in seeds]


class WalkRunner:
    """Runs walks in one reusable world. A chunk of ``steps`` seeds is one walk: its room
    and its moves come from the chunk's first seed; each row's seed is that walk seed."""

    def __init__(self, params: Params, walks: RoomWalks):
        if walks.policy not in POLICIES:
            raise ValueError(f"experience.policy: unknown {walks.policy!r}; known: {POLICIES}")
        self.params = params
        self.walks = walks
        self.actions = make_actions(params.actions)
        order = default_priorities(self.actions)
        self._priority = [next(i for i, a in enumerate(self.actions) if a.name == n) for n in order]
        self.world = World(params.world, params.robot)

    def _next_move(self, outcomes, rng: np.random.Generator) -> int:
        if self.walks.policy == "mixed" and rng.random() < 0.5:
            for i in self._priority:
                if outcomes[i].success:
                    return i
        return int(rng.integers(len(self.actions)))

    def run_chunk(self, seeds) -> list[EpisodeResult]:
        """One walk of ``len(seeds)`` states (``walks.steps``) in the room of ``seeds[0]``."""
        p, walk_seed = self.params, int(seeds[0])
        room, moves_seed = walk_room(walk_seed, self.walks.room, p)
        rng = np.random.default_rng(moves_seed)
        world = self.world
        world.reset(room.objects, room.walls)
        results = []
        for _ in range(len(seeds)):
            pose = world.robot_pose()
            seen = _in_robot_frame(objects_at(room.objects, world.object_states()), pose)
            image, vector, outcomes = observe_state(world, p, self.actions, rng)
            results.append(EpisodeResult.of(walk_seed, seen, image, vector, outcomes))
            world.run_action(
                self.actions[self._next_move(outcomes, rng)], p.actions.success_fraction
            )
        return results

    def close(self) -> None:
        self.world.close()


# -- learning from the episodes and the walks together ---------------------------------


def combined_split(n_episodes: int, n_states: int, params: Params) -> Split:
    """The protocol's split of the episodes and the walks' states stacked (episodes first).

    The episodes are split exactly as the paper's models' (``learning.split_seed``), so
    both model sets are tested on the same 1000 episodes. Whole walks (``test_share`` of
    them) are held out for the test, as a walk's neighbouring states are alike; the other
    walks' states are shared at random between the ReliefF and the selection part.
    """
    lp, e = params.learning, params.experience
    episodes = split_indices(n_episodes, lp.split_seed, lp.n_test, lp.n_relief)
    steps = e.steps_per_room
    if n_states % steps:
        raise ValueError(f"{n_states} walk states are not whole walks of {steps} steps")
    n_walks = n_states // steps
    rng = np.random.default_rng(np.random.SeedSequence(lp.split_seed, spawn_key=(1,)))
    walks = rng.permutation(n_walks)
    n_test = min(max(1, round(e.test_share * n_walks)), n_walks - 1)
    rows = np.arange(n_states).reshape(n_walks, steps)
    test = rows[np.sort(walks[:n_test])].ravel()
    train = rng.permutation(rows[walks[n_test:]].ravel())
    half = train.size // 2
    offset = n_episodes
    return Split(
        relief=np.concatenate([episodes.relief, train[:half] + offset]),
        select=np.concatenate([episodes.select, train[half:] + offset]),
        test=np.concatenate([episodes.test, test + offset]),
    )


def learn_with_experience(episodes, walks, params: Params) -> ProtocolResult:
    """The paper's protocol (ReliefF, threshold search, linear SVM per action) on the
    episodes and the walks' states together, split by ``combined_split``; the search tries
    at most ``experience.max_features`` features."""
    if list(episodes.actions) != list(walks.actions):
        raise ValueError(f"actions differ: {episodes.actions} vs {walks.actions}")
    features = np.concatenate([episodes.features, walks.features])
    labels = np.concatenate([episodes.labels, walks.labels])
    split = combined_split(len(episodes.features), len(walks.features), params)
    lp = params.learning
    counts = tuple(m for m in lp.candidate_counts if m <= params.experience.max_features)
    lp = dataclasses.replace(lp, candidate_counts=counts)
    return run_on_split(features, labels, episodes.actions, lp, split, lp.split_seed)


def test_parts(split: Split, n_episodes: int) -> dict[str, np.ndarray]:
    """Row indices (into the walks' states) of the held-out walk states, and (into the
    episodes) of the held-out episodes: what each model set is scored on."""
    test = np.asarray(split.test)
    return {
        "episodes": np.sort(test[test < n_episodes]),
        "walks": np.sort(test[test >= n_episodes] - n_episodes),
    }


def held_out_parts(episodes, walks, held_out: dict[str, np.ndarray]) -> dict:
    """The held-out rows (``test_parts``) of the episodes and of the walks, as
    ``accuracy_table``'s parts: name -> (features, labels). Copies, so that the full
    datasets can be freed once the rows are taken."""
    return {
        "episodes": (
            episodes.features[held_out["episodes"]],
            episodes.labels[held_out["episodes"]],
        ),
        "walks": (walks.features[held_out["walks"]], walks.labels[held_out["walks"]]),
    }


def accuracy_table(model_sets: dict, parts: dict) -> pd.DataFrame:
    """Accuracy and balanced accuracy of each model set on each held-out part, per action.

    ``model_sets``: name -> ``ModelSet``; ``parts``: name -> (features, labels)."""
    rows = []
    for set_name, model_set in model_sets.items():
        for part, (features, labels) in parts.items():
            predicted = model_set.decisions(features) > 0
            for j, action in enumerate(model_set.names):
                counts = confusion(labels[:, j], predicted[:, j])
                rows.append(
                    {
                        "models": set_name,
                        "part": part,
                        "action": action,
                        "n": int(labels.shape[0]),
                        "afforded_share": float(labels[:, j].mean()),
                        "accuracy": float((labels[:, j] == predicted[:, j]).mean()),
                        "balanced_accuracy": balanced_accuracy(counts),
                    }
                )
    return pd.DataFrame(rows)


def experience_metrics(params: Params, walks, held_out: dict, learned: dict, accuracy) -> dict:
    """The content of ``reports/metrics/experience.json`` (notebook 04): the walks, the
    features each model set kept and each model set's accuracy on each held-out part
    (``accuracy``: ``accuracy_table``)."""
    e = params.experience
    return {
        "walks": {
            **{k: getattr(e, k) for k in ("n_rooms", "steps_per_room", "policy", "seed")},
            "states": int(len(walks.features)),
            "afforded_share": {
                a: round(float(s), 4)
                for a, s in zip(walks.actions, walks.labels.mean(axis=0), strict=True)
            },
            "held_out_states": int(held_out["walks"].size),
        },
        "features_selected": {
            name: {m.name: int(m.feature_indices.size) for m in model_set.models}
            for name, model_set in learned.items()
        },
        "accuracy": {
            f"{models_name}_on_{part}": {
                "mean": round(float(g["accuracy"].mean()), 4),
                "min": round(float(g["accuracy"].min()), 4),
                "max": round(float(g["accuracy"].max()), 4),
                "balanced_mean": round(float(g["balanced_accuracy"].mean()), 4),
                "per_action": {r.action: round(float(r.accuracy), 4) for r in g.itertuples()},
            }
            for (models_name, part), g in accuracy.groupby(["models", "part"], sort=False)
        },
    }


def accuracy_view(accuracy: pd.DataFrame) -> pd.DataFrame:
    """Notebook 04's table of the experience: per held-out part and model set, the mean,
    lowest and highest accuracy over the actions and the mean balanced accuracy (%)."""
    g = accuracy.groupby(["part", "models"], sort=False)
    return (
        pd.DataFrame(
            {
                "accuracy_mean_%": 100 * g["accuracy"].mean(),
                "accuracy_min_%": 100 * g["accuracy"].min(),
                "accuracy_max_%": 100 * g["accuracy"].max(),
                "balanced_accuracy_mean_%": 100 * g["balanced_accuracy"].mean(),
            }
        )
        .round(1)
        .reset_index()
    )


def search_plateau(curves: pd.DataFrame, cap: int, tolerance: float = 0.005) -> pd.DataFrame:
    """Per action of a threshold search (``load_protocol``'s curves): the best selection
    accuracy, the fewest features within ``tolerance`` of it, and whether that is reached
    at half the cap or less (the curve flat well before the cap) or only beyond."""
    rows = []
    for action, c in curves.groupby("action", sort=False):
        best = float(c["selection_accuracy"].max())
        enough = int(c.loc[c["selection_accuracy"] >= best - tolerance, "m"].min())
        rows.append(
            {
                "action": action,
                "best_selection_accuracy_%": round(100 * best, 1),
                "features_within_half_a_point_of_best": enough,
                "cap": int(cap),
                "flat_before_half_the_cap": bool(enough <= cap / 2),
            }
        )
    return pd.DataFrame(rows)
