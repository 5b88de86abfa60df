"""How much of a label the scene decides, measured apart from the perception.

Two measurements put the learned models' accuracy in context. ``label_stability`` replays
episodes with every object nudged by a few millimetres: the share of labels that flip
says how chaotic the physics is, an error floor no perception can beat. ``scene_classifier``
learns the labels from the true object list (shape, size, pose) instead of the range
image: a learner that sees everything a perfect perception could, on the same training
episodes, so it tells how hard the labelling function itself is to learn from 2000
examples.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from contextlib import closing
from dataclasses import replace

import numpy as np
import pandas as pd

from traversa import engine
from traversa.config import SHAPES, Params
from traversa.experiments.episodes import EpisodeRunner
from traversa.world.scene import ObjectSpec, scene_from_dict


def scenes_of(scene_json: Sequence[str]) -> list[list[ObjectSpec]]:
    """The object lists of a dataset's ``episodes.scene`` column."""
    return [scene_from_dict(json.loads(s)) for s in scene_json]


def jittered(
    objects: Sequence[ObjectSpec], rng: np.random.Generator, shift_m: float, yaw_deg: float
) -> list[ObjectSpec]:
    """Every object moved by up to ``shift_m`` in x and y and turned by up to ``yaw_deg``
    (uniform). Shifts below half the scenes' gap keep objects from overlapping."""
    out = []
    for o in objects:
        dx, dy = rng.uniform(-shift_m, shift_m, size=2)
        out.append(
            replace(
                o,
                x=o.x + float(dx),
                y=o.y + float(dy),
                yaw_deg=o.yaw_deg + float(rng.uniform(-yaw_deg, yaw_deg)),
            )
        )
    return out


#: Jittered scenes replayed per engine task: about a second of physics each, many tasks
#: per worker so the workers finish together.
REPLAY_CHUNK = 10


def _replay_chunk(runner: EpisodeRunner, chunk) -> list[list[bool]]:
    return [[o.success for o in runner.try_actions(objs)] for objs in chunk]


def label_stability(
    params: Params,
    scenes: Sequence[Sequence[ObjectSpec]],
    labels: np.ndarray,
    rng: np.random.Generator,
    shift_m: float,
    yaw_deg: float,
    workers: int | None = None,
    client=None,
) -> pd.DataFrame:
    """Per action, the share of episodes whose outcome flips when the scene is jittered.

    ``labels`` (episodes, actions) are the stored outcomes of the unjittered scenes; a
    replay with ``shift_m = yaw_deg = 0`` flips nothing (the physics is deterministic).
    Every jittered scene is drawn here first, from ``rng`` in scene order, so the draws
    are those of one sequential loop; the replays, each of a scene rebuilt from scratch,
    then go to the engine in chunks on ``workers`` processes (default
    ``episodes.workers``; ``engine.scheduler``, or ``client``): the same flips whatever
    the number of workers.
    """
    labels = np.asarray(labels, dtype=bool)
    if labels.shape[0] != len(scenes):
        raise ValueError(f"{len(scenes)} scenes but {labels.shape[0]} label rows")
    if 2 * math.hypot(shift_m, shift_m) >= params.scenes.gap_m and shift_m > 0:
        raise ValueError(
            f"shift_m {shift_m} could make objects overlap (gap {params.scenes.gap_m})"
        )
    moved = [jittered(objs, rng, shift_m, yaw_deg) for objs in scenes]
    chunks = [moved[i : i + REPLAY_CHUNK] for i in range(0, len(moved), REPLAY_CHUNK)]
    with closing(
        engine.run(
            EpisodeRunner,
            (params,),
            _replay_chunk,
            chunks,
            workers=params.episodes.workers if workers is None else workers,
            scheduler=params.engine.scheduler,
            progress=False,
            client=client,
        )
    ) as results:
        rows = [row for chunk in results for row in chunk]
    replayed = np.array(rows, dtype=bool).reshape(labels.shape)
    flips = replayed != labels
    names = params.actions.names
    return pd.DataFrame(
        {
            "action": list(names),
            "episodes": labels.shape[0],
            "flip_rate": flips.mean(axis=0),
            "afforded_share": labels.mean(axis=0),
        }
    )


def scene_descriptor(objects: Sequence[ObjectSpec], heading_deg: float) -> np.ndarray:
    """A fixed-length description of a scene in the frame of an action's heading.

    Per object: x and y along and across the heading, size, the doubled yaw relative to
    the heading as cos/sin (a lying cylinder's axis has no sign), and its shape one-hot;
    objects sorted by how close they are to the robot's path.
    """
    h = math.radians(heading_deg)
    rows = []
    for o in objects:
        along = math.cos(h) * o.x + math.sin(h) * o.y
        across = -math.sin(h) * o.x + math.cos(h) * o.y
        rel = math.radians(o.yaw_deg) - h
        rows.append(
            [along, across, o.size, math.cos(2 * rel), math.sin(2 * rel)]
            + [float(o.shape == s) for s in SHAPES]
        )
    rows.sort(key=lambda r: (abs(r[1]), r[0]))
    return np.asarray(rows, dtype=np.float64).ravel()


def scene_classifier(
    scenes: Sequence[Sequence[ObjectSpec]],
    labels: np.ndarray,
    headings_deg: Sequence[float],
    action_names: Sequence[str],
    train: np.ndarray,
    test: np.ndarray,
    seed: int,
) -> pd.DataFrame:
    """Per action, test accuracy of gradient-boosted trees on the true scenes.

    Trained on the same ``train`` episodes as the range-image models, scored on the same
    ``test`` episodes. Scenes must all hold the same number of objects.
    """
    from sklearn.ensemble import HistGradientBoostingClassifier

    labels = np.asarray(labels, dtype=bool)
    rows = []
    for a, (name, heading) in enumerate(zip(action_names, headings_deg, strict=True)):
        X = np.stack([scene_descriptor(objs, heading) for objs in scenes])
        y = labels[:, a]
        model = HistGradientBoostingClassifier(max_iter=400, learning_rate=0.05, random_state=seed)
        model.fit(X[train], y[train])
        rows.append(
            {"action": name, "scene_accuracy": float(np.mean(model.predict(X[test]) == y[test]))}
        )
    return pd.DataFrame(rows)


def hardness(stability: pd.DataFrame, ceiling: pd.DataFrame, summary: pd.DataFrame) -> pd.DataFrame:
    """``reports/tables/label_noise.csv``: per action, the label's stability under small
    moves (``label_stability``), the scene classifier's ceiling (``scene_classifier``) and
    the learned model's test and balanced accuracy (``summary``), side by side, so a model
    is read against how learnable its label is. Only actions in all three are kept."""
    accuracy = summary[["action", "test_accuracy", "balanced_accuracy"]]
    return stability.merge(ceiling, on="action").merge(accuracy, on="action")
