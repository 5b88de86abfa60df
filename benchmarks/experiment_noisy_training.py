"""Side experiment (not in the pipeline; prints, asserts nothing): do models trained on
noisy scans survive the reality profile of notebook 06?

The pipeline's models learn from noiseless scans, and under the reality profile's range
noise they answer one class per action. Here two datasets of ``--episodes`` episodes are
made, one noiseless and one with ``scanner.noise_std_m = --noise``; each gets the
protocol at a third per part and is scored on notebook 06's Fig. 6 placements, in the
training world (with that dataset's scanner) and in the reality profile.

    .venv/bin/python benchmarks/experiment_noisy_training.py --episodes 1500 --noise 0.005

Session 2 measured (4 min 11 s): noiseless: test accuracy 93.8-97.0%, Fig. 6 placements
96.5% in the training world, 54.1% in the reality profile; 5 mm noise: test accuracy
87.8-95.2%, 96.5% in its training world, 92.1% in the reality profile.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from _thirds import generate_and_learn  # benchmarks/: the script's own folder

from traversa import sim_to_real
from traversa.config import load_params


def learn_and_transfer(params, out: Path, label: str) -> None:
    data, result = generate_and_learn(params, out, workers=params.episodes.workers)
    accuracy = result.summary()["test_accuracy"]
    model_set = result.model_set(data.meta["headings_deg"])
    rows = sim_to_real.run_experiment(params, model_set, sim_to_real.fig6_placements(params))
    table = sim_to_real.accuracy_table(rows)
    overall = table[(table["action"] == "all") & (table["kind"] == "all")]
    worlds = {r.world: r.accuracy for r in overall.itertuples()}
    print(
        f"{label}: test accuracy {accuracy.min():.1%}-{accuracy.max():.1%}; Fig. 6 placements:"
        f" training world {worlds['training']:.1%}, reality profile {worlds['reality']:.1%}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=1500)
    parser.add_argument("--noise", type=float, default=0.005)
    parser.add_argument("--out", default="/tmp/traversa_noisy_training")
    args = parser.parse_args()
    params = load_params("params.yaml")
    params = dataclasses.replace(
        params, episodes=dataclasses.replace(params.episodes, n_episodes=args.episodes)
    )
    out = Path(args.out)
    learn_and_transfer(params, out / "noiseless", "noiseless scans")
    noisy = dataclasses.replace(
        params, scanner=dataclasses.replace(params.scanner, noise_std_m=args.noise)
    )
    learn_and_transfer(noisy, out / "noisy", f"scans with {args.noise} m noise")


if __name__ == "__main__":
    main()
