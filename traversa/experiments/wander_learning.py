"""What a wandering robot learns from, and how: the states it labelled with every action
(the simulator's privilege) or with the one action it executed (a real robot's lot).

No controller here: ``traversa.experiments.learning_while_wandering`` wanders and hands
the states over. ``LabelledStates`` holds every action's outcome of each state and is
learned from by the deployed models' protocol (``experience.learn_with_experience``);
``Outcomes`` holds, per state, only the executed action and whether it succeeded, and
``learn_one_outcome`` learns each action from the states it was executed in, so no other
outcome exists to be read.
"""

from __future__ import annotations

import dataclasses
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from traversa import blas
from traversa.config import Params
from traversa.experiments.experience import learn_with_experience
from traversa.learning.models import ModelSet
from traversa.learning.relieff import n_threads
from traversa.learning.training import Split, run_on_split, split_indices

__all__ = ["LabelledStates", "Outcomes", "learn_one_outcome", "learn_privileged", "walks_like"]


@dataclass(frozen=True)
class LabelledStates:
    """States met while wandering, each with every action's outcome (whole wanders of
    ``steps`` states, in order): the walks' layout that ``learn_with_experience`` reads."""

    features: np.ndarray
    """(n, n_features) float32."""
    labels: np.ndarray
    """(n, n_actions) bool: True where the action succeeded from the state."""
    actions: tuple[str, ...]

    @classmethod
    def empty(cls, n_features: int, actions) -> LabelledStates:
        return cls(
            np.zeros((0, n_features), np.float32), np.zeros((0, len(actions)), bool), tuple(actions)
        )

    def __add__(self, other: LabelledStates) -> LabelledStates:
        if self.actions != other.actions:
            raise ValueError(f"actions differ: {self.actions} vs {other.actions}")
        return LabelledStates(
            np.concatenate([self.features, other.features]),
            np.concatenate([self.labels, other.labels]),
            self.actions,
        )


@dataclass(frozen=True)
class Outcomes:
    """States met while wandering, each with the one action executed from it and whether
    it succeeded: nothing else was run from the state, so nothing else is held."""

    features: np.ndarray
    """(n, n_features) float32: the state's full scan, as the robot perceived it."""
    action: np.ndarray
    """(n,) int: the index of the executed action among the seven."""
    success: np.ndarray
    """(n,) bool: the executed action's outcome."""

    @classmethod
    def empty(cls, n_features: int) -> Outcomes:
        return cls(np.zeros((0, n_features), np.float32), np.zeros(0, np.int64), np.zeros(0, bool))

    def __len__(self) -> int:
        return int(self.action.size)

    def __add__(self, other: Outcomes) -> Outcomes:
        return Outcomes(
            np.concatenate([self.features, other.features]),
            np.concatenate([self.action, other.action]),
            np.concatenate([self.success, other.success]),
        )


def walks_like(walks, n_walks: int, steps: int, walk_steps: int) -> LabelledStates:
    """The first ``steps`` states of each of the first ``n_walks`` random walks (an
    ``experience`` dataset of walks of ``walk_steps``): today's random walks, every action
    tried, cut to the privileged rounds' wanders, for the same counts beside them."""
    if steps > walk_steps or n_walks * walk_steps > len(walks.features):
        raise ValueError(
            f"{n_walks} walks of {steps} states: the experience has "
            f"{len(walks.features) // walk_steps} of {walk_steps}"
        )
    rows = (np.arange(n_walks)[:, None] * walk_steps + np.arange(steps)).ravel()
    return LabelledStates(walks.features[rows], walks.labels[rows], tuple(walks.actions))


def _with_walks(params: Params, steps: int) -> Params:
    """``params`` whose walks are ``steps`` long: ``combined_split`` holds out whole wanders."""
    return dataclasses.replace(
        params, experience=dataclasses.replace(params.experience, steps_per_room=steps)
    )


def learn_privileged(episodes, states: LabelledStates, params: Params) -> ModelSet:
    """The deployed models' protocol (``learn_with_experience``) on the episodes and the
    labelled states of the rounds so far (whole wanders held out for its test)."""
    lw = params.learning_while_wandering
    result = learn_with_experience(episodes, states, _with_walks(params, lw.steps_per_room))
    return result.model_set(episodes.meta["headings_deg"])


def one_outcome_split(episodes_split: Split, rows: np.ndarray, n_episodes: int, seed) -> Split:
    """One action's split: the episodes' (as the paper's models'), and the states the
    action was executed in shared at random between the ReliefF and the selection part."""
    order = np.random.default_rng(seed).permutation(rows) + n_episodes
    half = order.size // 2
    return Split(
        relief=np.concatenate([episodes_split.relief, order[:half]]),
        select=np.concatenate([episodes_split.select, order[half:]]),
        test=episodes_split.test,
    )


def learn_one_outcome(
    episodes, outcomes: Outcomes, weights: np.ndarray, params: Params
) -> ModelSet:
    """Per action, the protocol's threshold search and linear SVM on the episodes and the
    states it was executed in, the features ranked by the episodes' ReliefF ``weights``
    ((n_actions, n_features), the paper's models'): ReliefF's one distance matrix needs
    every action's label of each state, and a state has only one. Scored on the episodes'
    test part; at most ``experience.max_features`` features tried."""
    lp, names = params.learning, list(episodes.actions)
    counts = tuple(m for m in lp.candidate_counts if m <= params.experience.max_features)
    lp = dataclasses.replace(lp, candidate_counts=counts)
    n_episodes = len(episodes.features)
    split = split_indices(n_episodes, lp.split_seed, lp.n_test, lp.n_relief)
    features = np.concatenate([episodes.features, outcomes.features])
    seeds = np.random.SeedSequence(lp.split_seed, spawn_key=(2,)).spawn(len(names))

    def learn(a: int):
        rows = np.flatnonzero(outcomes.action == a)
        labels = np.zeros(len(features), dtype=bool)
        labels[:n_episodes] = episodes.labels[:, a]
        labels[n_episodes + rows] = outcomes.success[rows]  # the rows the split reads
        part = one_outcome_split(split, rows, n_episodes, seeds[a])
        result = run_on_split(
            features, labels[:, None], [names[a]], lp, part, lp.split_seed, weights[a : a + 1]
        )
        return result.actions[0].model

    with blas.one_thread(), ThreadPoolExecutor(n_threads(-1)) as pool:
        found = list(pool.map(learn, range(len(names))))
    headings = episodes.meta["headings_deg"]
    models = tuple(
        dataclasses.replace(m, heading_deg=float(h)) for m, h in zip(found, headings, strict=True)
    )
    return ModelSet(models=models, n_features=features.shape[1])
