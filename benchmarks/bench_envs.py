"""Time the Gymnasium environments' reset and step at the committed parameters (the
issue's target: one step <= 0.2 s). Prints a table; no assertion.

    .venv/bin/python benchmarks/bench_envs.py [--steps 20]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium
import numpy as np

import traversa.envs  # noqa: F401  (registers the environments)
from traversa.config import load_params

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=20)
    args = parser.parse_args()
    params = load_params(ROOT / "params.yaml")
    print(f"{'env':<20} {'call':<6} {'median ms':>10} {'p95 ms':>8} {'max ms':>8}")
    for env_id in ("traversa/Scene-v0", "traversa/Room-v0"):
        env = gymnasium.make(env_id, params=params)
        resets, steps = [], []
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        for i in range(args.steps):
            if env_id == "traversa/Scene-v0" or i == 0:
                t0 = time.perf_counter()
                env.reset(seed=i)
                resets.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            _, _, terminated, truncated, _ = env.step(int(rng.integers(7)))
            steps.append(time.perf_counter() - t0)
            if truncated:
                env.reset()
        env.close()
        for name, times in (("reset", resets), ("step", steps)):
            ms = 1000 * np.array(times)
            print(
                f"{env_id:<20} {name:<6} {np.median(ms):>10.1f} "
                f"{np.percentile(ms, 95):>8.1f} {ms.max():>8.1f}"
            )


if __name__ == "__main__":
    main()
