"""Where the wandering robot's stops come from: at every state of a run, each action is
also tried in Bullet from that state (saveState/restoreState), and every stop is sorted by
what the physics would have allowed. Prints the stops per run by kind and the dead ends
(states where no action of the seven succeeds): how often the robot enters one and how
many steps it stays. Asserts nothing.

    .venv/bin/python benchmarks/wander_dead_ends.py [--rooms 20] [--first 0]
        [--controller affordance] [--margin M]

The tries restore the state they start from, but Bullet's restoreState drifts after
contacts (docs/performance.md), so the runs are like the pipeline's, not the same.
"""

from __future__ import annotations

import collections
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from wander_rooms import room_arguments, room_params


class TruthObserver:
    """Before each action, every action's outcome from the current state; after it, the
    executed one's."""

    def __init__(self, actions, success_fraction: float):
        self.actions, self.success_fraction, self.rows = actions, success_fraction, []

    def before_action(self, world, step, decision) -> None:
        state, clock = world.save_state(), world.time_s
        truth = []
        for action in self.actions:
            truth.append(bool(world.run_action(action, self.success_fraction).success))
            world.restore_state(state, clock)
        world.remove_state(state)
        self.rows.append({"truth": truth, "random_turn": decision.random_turn})

    def after_action(self, world, step, decision, outcome) -> None:
        self.rows[-1]["stop"] = (not outcome.success) and bool(outcome.touched)


def _run(task) -> list[dict]:
    from traversa import blas
    from traversa.experiments import experience, wandering
    from traversa.learning import models
    from traversa.world.robot import make_actions

    index, n_rooms, name, margin = task
    params = room_params(n_rooms, margin)
    learned = {
        "experienced": experience.load_experienced_models(params),
        "scenes_only": models.load_models(params.learning.models_path, params),
    }
    room, run_seed = wandering.rooms(params)[index]
    observer = TruthObserver(make_actions(params.actions), params.actions.success_fraction)
    with blas.one_thread():
        wandering.run_room(params, learned, room, run_seed, name, observer=observer)
    return observer.rows


def main() -> None:
    args = room_arguments(__doc__.splitlines()[0]).parse_args()
    end = args.first + args.rooms
    tasks = [(i, end, args.controller, args.margin) for i in range(args.first, end)]
    with ProcessPoolExecutor(args.workers) as pool:
        runs = list(pool.map(_run, tasks))
    kinds, lengths, entries = collections.Counter(), [], 0
    for rows in runs:
        for r in rows:
            if r["stop"]:
                dead = not any(r["truth"])
                turn = "random turn" if r["random_turn"] else "afforded action"
                kinds[f"{turn}, {'dead end' if dead else 'a way out'}"] += 1
        i = 0
        while i < len(rows):
            if any(rows[i]["truth"]):
                i += 1
                continue
            j = i
            while j < len(rows) and not any(rows[j]["truth"]):
                j += 1
            entries += 1
            lengths.append(j - i)
            i = j
    n = len(runs)
    print(f"{args.controller}, rooms {args.first}-{end - 1}: stops per run by kind")
    for kind, count in sorted(kinds.items()):
        print(f"  {kind:<30} {count / n:6.2f}")
    mean = np.mean(lengths) if lengths else float("nan")
    longest = max(lengths) if lengths else 0
    print(f"dead ends per run {entries / n:.2f}, steps in one: mean {mean:.2f}, longest {longest}")


if __name__ == "__main__":
    main()
