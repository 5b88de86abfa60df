"""Notebook 06's recording: a few reality-profile placements of the sim-to-real experiment
run again with trajectories and written to one rerun recording."""

from __future__ import annotations

from traversa.config import Params
from traversa.experiments.sim_to_real import (
    Placement,
    PlacementResult,
    placement_rng,
    points_in_world,
    run_placement,
)
from traversa.learning.models import ModelSet
from traversa.storage import placement_views
from traversa.world.robot import make_actions
from traversa.world.sim import World


def record_reality(
    path, params: Params, model_set: ModelSet, placements: list[Placement], indices
) -> list[PlacementResult]:
    """Re-run the reality-profile placements ``indices`` (first draw, same generator as in
    ``run_experiment``, so the same scan, predictions and outcomes) with trajectories,
    and write them to one rerun recording."""
    actions = make_actions(params.actions)
    results, clouds = [], []
    world = World(params.world, params.robot)
    try:
        for i in indices:
            rng = placement_rng(params.sim_to_real.seed, "reality", i, 0)
            result = run_placement(
                world, params, model_set, placements[i], params.reality, rng, record_every=8
            )
            results.append(result)
            clouds.append(points_in_world(result, params, world))
    finally:
        world.close()
    placement_views.record_placements(
        path,
        results,
        clouds,
        actions,
        params.robot,
        max_range_m=params.scanner.max_range_m,
        ids=list(indices),
    )
    return results
