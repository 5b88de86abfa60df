"""Table I's episodes (Sec. V-C): one object ahead of the robot, on its path and within the
action's reach, and only the one action tried; one dataset per shape, made and stored by
the ordinary episode machinery (``episodes.generate``, ``dataset.load_dataset``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from traversa import engine
from traversa.config import SHAPES, ActionParams, EpisodeParams, Params
from traversa.world.scene import ObjectSpec

__all__ = [
    "GeneralizationData",
    "SingleObjectScenes",
    "generate_all",
    "load_all",
    "scene_sampler",
    "shape_params",
    "shape_seeds",
]


@dataclass(frozen=True)
class SingleObjectScenes:
    """One object of ``shape`` on the robot's path, within the action's reach.

    Per scene, in this order from the episode's generator: size (edge or diameter) uniform
    in [size_min_m, size_max_m]; yaw uniform in [0, 180) deg (for the lying cylinder the
    direction of its axis, so every angle of push is equally likely); the gap from the
    robot's front face to the object's footprint circle uniform in [gap_min_m, gap_max_m];
    the lateral offset of its centre uniform in [-lateral_max_m, +lateral_max_m].
    """

    shape: str
    size_min_m: float
    size_max_m: float
    gap_min_m: float
    gap_max_m: float
    lateral_max_m: float
    robot_front_m: float
    """Distance from the robot's centre to its front face."""

    def __call__(self, rng: np.random.Generator) -> list[ObjectSpec]:
        size = round(float(rng.uniform(self.size_min_m, self.size_max_m)), 4)
        yaw = round(float(rng.uniform(0.0, 180.0)), 2)
        gap = float(rng.uniform(self.gap_min_m, self.gap_max_m))
        lateral = float(rng.uniform(-self.lateral_max_m, self.lateral_max_m))
        spec = ObjectSpec(self.shape, size, 0.0, 0.0, yaw)
        x = self.robot_front_m + gap + spec.footprint_radius()
        return [dataclasses.replace(spec, x=round(x, 4), y=round(lateral, 4))]


def scene_sampler(params: Params, shape: str) -> SingleObjectScenes:
    g = params.generalization
    return SingleObjectScenes(
        shape=shape,
        size_min_m=g.size_min_m,
        size_max_m=g.size_max_m,
        gap_min_m=g.gap_min_m,
        gap_max_m=g.gap_max_m,
        lateral_max_m=g.lateral_max_m,
        robot_front_m=params.robot.length_m / 2,
    )


def shape_seeds(seed: int, shapes=SHAPES) -> dict[str, int]:
    """The root seed of each shape's dataset: a child of ``seed`` per shape."""
    children = np.random.SeedSequence(seed).spawn(len(shapes))
    return {s: int(c.generate_state(1)[0]) for s, c in zip(shapes, children, strict=True)}


def shape_params(params: Params, shape: str) -> Params:
    """The parameters of one shape's dataset: only the generalization action, and an
    ``episodes`` section with that shape's count, seed and folder."""
    g = params.generalization
    a = params.actions
    i = a.names.index(g.action)
    actions = ActionParams(
        headings_deg=(a.headings_deg[i],),
        names=(a.names[i],),
        duration_s=a.duration_s,
        displacement_m=a.displacement_m,
        success_fraction=a.success_fraction,
    )
    episodes = EpisodeParams(
        n_episodes=g.episodes_per_shape,
        seed=shape_seeds(g.seed)[shape],
        workers=g.workers,
        out_dir=str(Path(g.out_dir) / shape),
        chunk_size=g.chunk_size,
    )
    return dataclasses.replace(params, actions=actions, episodes=episodes)


def generate_all(
    params: Params, root: str | Path = ".", workers: int | None = None, progress: bool = True
) -> dict[str, dict]:
    """Make (or finish) every shape's dataset under ``root``; per shape its metadata."""
    from traversa.experiments.episodes import generate  # imports Bullet: only when generating

    metas = {}
    workers = workers or params.generalization.workers
    with engine.session(workers, params.engine.scheduler) as client:  # one cluster, 4 datasets
        for shape in SHAPES:
            p = shape_params(params, shape)
            metas[shape] = generate(
                p,
                out_dir=Path(root) / p.episodes.out_dir,
                workers=workers,
                progress=progress,
                sampler=scene_sampler(params, shape),
                desc=shape,
                client=client,
            )
    return metas


@dataclass(eq=False)
class GeneralizationData:
    """The four shapes' datasets, stacked: one row per episode."""

    features: np.ndarray
    """(episodes, n_features) float32."""
    labels: np.ndarray
    """(episodes,) bool: the action was afforded."""
    shape: np.ndarray
    """(episodes,) the object's shape, in blocks of ``SHAPES`` order."""
    episodes: pd.DataFrame
    """shape, episode, seed, scene (JSON) of every row."""
    action: str

    def indices(self, shape: str) -> np.ndarray:
        return np.flatnonzero(self.shape == shape)

    def afforded_share(self) -> dict[str, float]:
        return {s: float(self.labels[self.indices(s)].mean()) for s in SHAPES}


def load_all(params: Params, root: str | Path = ".") -> GeneralizationData:
    """Load and check every shape's dataset (``dataset.DatasetError`` if one is missing or
    made with other parameters)."""
    from traversa.storage.dataset import load_dataset

    features, labels, shapes, tables = [], [], [], []
    for shape in SHAPES:
        p = shape_params(params, shape)
        d = load_dataset(Path(root) / p.episodes.out_dir, p, scene_sampler(params, shape))
        features.append(d.features)
        labels.append(d.labels[:, 0])
        shapes.append(np.full(len(d.labels), shape))
        tables.append(d.episodes.assign(shape=shape)[["shape", "episode", "seed", "scene"]])
    return GeneralizationData(
        features=np.concatenate(features),
        labels=np.concatenate(labels),
        shape=np.concatenate(shapes),
        episodes=pd.concat(tables, ignore_index=True),
        action=params.generalization.action,
    )
