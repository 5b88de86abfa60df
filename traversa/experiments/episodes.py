"""Episodes of the learning phase: a random scene, one scan, then every action tried
from the same initial state, with the physics deciding each outcome.

Seeds come from one root seed through ``numpy.random.SeedSequence``; each episode stores
its own 64-bit seed, from which its scene, scan noise and outcomes replay exactly.
"""

from __future__ import annotations

import contextlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from traversa import engine
from traversa.config import Params, RobotParams, SceneParams
from traversa.perception import features as feature_module
from traversa.perception import scanner
from traversa.world.robot import make_actions
from traversa.world.scene import ObjectSpec, SceneError, place_apart, scene_to_dict
from traversa.world.sim import World

#: Draws allowed per object before the whole scene is drawn again.
_PLACEMENT_TRIES = 200


def episode_seeds(root_seed: int, n: int) -> np.ndarray:
    """The 64-bit seed of each of ``n`` episodes, spawned from the root seed."""
    children = np.random.SeedSequence(root_seed).spawn(n)
    return np.array([c.generate_state(1, dtype=np.uint64)[0] for c in children], dtype=np.uint64)


def sample_object(rng: np.random.Generator, scenes: SceneParams) -> ObjectSpec:
    """One object: shape, size and yaw uniform; position uniform over the frontal band's
    area (radius drawn as the square root of a uniform in r^2)."""
    shape = scenes.shapes[rng.integers(len(scenes.shapes))]
    size = rng.uniform(scenes.size_min_m, scenes.size_max_m)
    r2 = rng.uniform(scenes.distance_min_m**2, scenes.distance_max_m**2)
    bearing = math.radians(rng.uniform(-scenes.bearing_deg, scenes.bearing_deg))
    yaw = rng.uniform(0.0, 180.0)
    r = math.sqrt(r2)
    return ObjectSpec(
        shape=str(shape),
        size=round(float(size), 4),
        x=round(r * math.cos(bearing), 4),
        y=round(r * math.sin(bearing), 4),
        yaw_deg=round(float(yaw), 2),
    )


def sample_scene(
    rng: np.random.Generator, scenes: SceneParams, robot: RobotParams
) -> list[ObjectSpec]:
    """``n_objects`` objects in the robot's frontal band, not overlapping each other or the
    robot (footprint circles kept ``gap_m`` apart)."""
    while True:
        placed = place_apart(
            lambda: sample_object(rng, scenes),
            scenes.n_objects,
            scenes.gap_m,
            robot,
            _PLACEMENT_TRIES,
        )
        if placed is not None:
            return placed


@dataclass
class EpisodeResult:
    """One labeled episode."""

    seed: int
    objects: list[ObjectSpec]
    range_image: np.ndarray
    features: np.ndarray
    success: np.ndarray
    """(actions,) bool: the action was not forced to stop."""
    progress_m: np.ndarray
    n_touched: np.ndarray
    max_object_shift_m: np.ndarray
    steps: np.ndarray
    outcomes: list = field(default_factory=list, repr=False)
    """The full ``ActionOutcome`` of every action (trajectories when recorded)."""

    @classmethod
    def of(cls, seed: int, objects, image, features, outcomes) -> EpisodeResult:
        """The stored summary of each action's ``ActionOutcome``, beside the scan."""
        return cls(
            seed=int(seed),
            objects=objects,
            range_image=image,
            features=features,
            success=np.array([o.success for o in outcomes]),
            progress_m=np.array([o.progress_m for o in outcomes], dtype=np.float32),
            n_touched=np.array([len(o.touched) for o in outcomes], dtype=np.int16),
            max_object_shift_m=np.array(
                [o.object_shift_m.max() if len(o.object_shift_m) else 0.0 for o in outcomes],
                dtype=np.float32,
            ),
            steps=np.array([o.steps for o in outcomes], dtype=np.int32),
            outcomes=outcomes,
        )


class EpisodeRunner:
    """Runs episodes in one reusable world (one Bullet client per runner).

    Scenes come from :func:`sample_scene` with ``params.scenes``, or from ``sampler``: a
    frozen dataclass called as ``sampler(rng) -> list[ObjectSpec]`` (picklable, so worker
    processes get it; its fields identify the dataset, see ``dataset.fingerprint``).
    """

    def __init__(self, params: Params, sampler=None):
        self.params = params
        self.sampler = sampler
        self.actions = make_actions(params.actions)
        self.world = World(params.world, params.robot)
        self._fresh: list[ObjectSpec] | None = None

    def sample(self, rng: np.random.Generator) -> list[ObjectSpec]:
        """The scene of an episode, drawn from its generator."""
        if self.sampler is None:
            return sample_scene(rng, self.params.scenes, self.params.robot)
        return self.sampler(rng)

    def refuse_overlaps(self, objects: list[ObjectSpec], where: str) -> None:
        """A SceneError naming the first pair of a given scene that interpenetrates (the
        sampler never draws one; a hand-written scene may)."""
        problems = self.world.overlaps(objects)
        if problems:
            more = f" (and {len(problems) - 1} more overlaps)" if len(problems) > 1 else ""
            raise SceneError(f"{where}: {problems[0]}; no such scene can exist{more}")

    def perceive(self, objects: list[ObjectSpec], rng: np.random.Generator):
        """Build the scene and return its range image and features."""
        p = self.params
        self.world.reset(objects)
        self._fresh = objects
        image = scanner.scan(self.world, p.scanner, rng=rng)
        vector = feature_module.compute_features(image, p.scanner, p.features)
        return image, vector

    def try_actions(self, objects: list[ObjectSpec], record_every: int = 0):
        """Run every action from the same initial state, rebuilt from scratch each time
        (a world just built for the scan, which steps nothing, is already that state)."""
        outcomes = []
        for action in self.actions:
            if self._fresh is not objects:
                self.world.reset(objects)
            self._fresh = None
            outcomes.append(
                self.world.run_action(action, self.params.actions.success_fraction, record_every)
            )
        return outcomes

    def run(self, seed: int, record_every: int = 0) -> EpisodeResult:
        """The episode of this seed: its scene, scan, features and every action's outcome."""
        rng = np.random.default_rng(int(seed))
        objects = self.sample(rng)
        image, vector = self.perceive(objects, rng)
        outcomes = self.try_actions(objects, record_every)
        return EpisodeResult.of(seed, objects, image, vector, outcomes)

    def run_chunk(self, seeds) -> list[EpisodeResult]:
        """The episodes of one stored chunk, one per seed (a walk runner, see
        ``experience.WalkRunner``, makes a chunk of one walk instead)."""
        return [self.run(int(s)) for s in seeds]

    def close(self) -> None:
        self.world.close()


def make_runner(params: Params, sampler=None):
    """The runner of a dataset: ``sampler.make_runner(params)`` if the sampler makes its
    own (a room walk), else an ``EpisodeRunner`` over the sampler's (or params') scenes."""
    if sampler is not None and hasattr(sampler, "make_runner"):
        return sampler.make_runner(params)
    return EpisodeRunner(params, sampler)


# -- the parallel generation of a dataset ---------------------------------------------


def _chunk_arrays(runner, task: tuple[int, np.ndarray, np.ndarray]) -> tuple[int, dict]:
    """Run one chunk of episodes (on a worker); its index and the arrays of its file, which
    the caller writes (workers need no shared file system)."""
    from traversa.storage import dataset

    index, episode_ids, seeds = task
    results = runner.run_chunk(seeds)
    vectors = np.stack([r.features for r in results])
    distances, counts = dataset.pack_features(
        vectors, runner.params.scanner, runner.params.features
    )
    arrays = {
        "episode": np.asarray(episode_ids, dtype=np.int64),
        "seed": np.asarray(seeds, dtype=np.uint64),
        "scene_json": np.array([json.dumps(scene_to_dict(r.objects)) for r in results]),
        "distance_features": distances,
        "histogram_features": counts,
        "success": np.stack([r.success for r in results]),
        "progress_m": np.stack([r.progress_m for r in results]),
        "n_touched": np.stack([r.n_touched for r in results]),
        "max_object_shift_m": np.stack([r.max_object_shift_m for r in results]),
        "steps": np.stack([r.steps for r in results]),
    }
    return index, arrays


def generate(
    params: Params,
    out_dir: str | Path | None = None,
    workers: int | None = None,
    progress: bool = True,
    sampler=None,
    desc: str = "episodes",
    client=None,
) -> dict:
    """Make (or finish) the dataset of ``params.episodes``; returns its metadata.

    Chunks already on disk from an interrupted run with the same parameters are kept;
    the result is the same bytes whatever the number of workers, or the scheduler
    (``params.engine.scheduler``; ``client``, an open dask Client, is used instead if
    given). ``sampler`` replaces the scenes of ``params.scenes`` (see :class:`EpisodeRunner`);
    ``desc`` labels the progress bar.
    """
    from traversa.storage import dataset

    ep = params.episodes
    out = Path(out_dir if out_dir is not None else ep.out_dir)
    workers = workers or ep.workers
    partial = out / "partial"
    stamp = partial / "fingerprint.txt"
    fp = dataset.fingerprint(params, sampler)
    if partial.exists() and stamp.exists() and stamp.read_text().strip() != fp:
        raise dataset.DatasetError(
            f"{partial}: left by a run with other parameters; delete it to start afresh"
        )
    partial.mkdir(parents=True, exist_ok=True)
    dataset.atomic_write(stamp, lambda t: t.write_text(fp + "\n"))

    seeds = episode_seeds(ep.seed, ep.n_episodes)
    ids = np.arange(ep.n_episodes)
    tasks, done = [], 0
    for index, lo in enumerate(range(0, ep.n_episodes, ep.chunk_size)):
        hi = min(lo + ep.chunk_size, ep.n_episodes)
        if dataset.chunk_is_complete(dataset.chunk_path(partial, index), ids[lo:hi]):
            done += hi - lo
        else:
            tasks.append((index, ids[lo:hi], seeds[lo:hi]))

    results = engine.run(
        make_runner,
        (params, sampler),
        _chunk_arrays,
        tasks,
        workers=workers,
        scheduler=params.engine.scheduler,
        progress=progress,
        desc=desc,
        unit="episode",
        weight=lambda result: len(result[1]["episode"]),
        total=ep.n_episodes,
        initial=done,
        client=client,
    )
    with contextlib.closing(results):  # interrupted: the tasks not yet back are cancelled
        for index, arrays in results:
            dataset.save_chunk(dataset.chunk_path(partial, index), arrays)

    n_chunks = -(-ep.n_episodes // ep.chunk_size)
    chunks = [dataset.load_chunk(dataset.chunk_path(partial, i)) for i in range(n_chunks)]
    actions = make_actions(params.actions)
    meta = dataset.write_final(
        out, params, chunks, [a.name for a in actions], [a.heading_deg for a in actions], sampler
    )
    dataset.remove_partial(partial)
    return meta
