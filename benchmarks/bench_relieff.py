"""Benchmark of traversa's ReliefF against skrebate's, on synthetic data shaped like the paper's
(1000 samples x 35100 features, 7 actions). Each case runs in a fresh process so its peak RSS
is its own. Prints a table; asserts nothing.

    .venv/bin/python benchmarks/bench_relieff.py [--features 35100] [--skrebate-features 1000]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np

N_PLANTED_PER_ACTION = 3


def make_data(n_samples: int, n_features: int, n_actions: int, seed: int):
    """Gaussian features; each action's success depends on a few planted features, 5% flipped."""
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((n_samples, n_features))
    Y = np.empty((n_samples, n_actions), dtype=int)
    for action in range(n_actions):
        planted = rng.choice(min(n_features, 1000), N_PLANTED_PER_ACTION, replace=False)
        score = X[:, planted].sum(axis=1) + rng.uniform(-1.5, 1.5)  # success rate varies
        flip = rng.random(n_samples) < 0.05
        Y[:, action] = (score > 0) ^ flip
    return X, Y


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: kB


def current_rss_mb() -> float:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * resource.getpagesize() / 2**20


def measure(case: str, args: argparse.Namespace) -> dict:
    """One benchmark case, run inside a child process."""
    from traversa.learning.relieff import (
        ReliefF,
        pairwise_manhattan,
        range_normalize,
        relieff_weights_from_distances,
    )

    if case == "subset":
        from skrebate import ReliefF as SkrebateReliefF

        X, Y = make_data(args.samples, args.skrebate_features, 1, args.seed)
        y = Y[:, 0]
        t = time.perf_counter()
        ours = ReliefF(n_neighbors=args.neighbors).fit(X, y).feature_importances_
        ours_s = time.perf_counter() - t
        t = time.perf_counter()
        theirs = (
            SkrebateReliefF(
                n_neighbors=args.neighbors, n_features_to_select=10, categorical_features=[]
            )
            .fit(X.copy(), y)
            .feature_importances_
        )
        theirs_s = time.perf_counter() - t
        return {
            "ours_s": ours_s,
            "skrebate_s": theirs_s,
            "max_abs_diff": float(np.abs(ours - theirs).max()),
            "same_top10": bool(np.array_equal(np.argsort(-ours)[:10], np.argsort(-theirs)[:10])),
        }

    X, Y = make_data(args.samples, args.features, args.actions, args.seed)
    data_rss = current_rss_mb()
    result: dict = {"data_rss_mb": data_rss}
    t = time.perf_counter()
    if case == "one":
        ReliefF(n_neighbors=args.neighbors).fit(X, Y[:, 0])
    elif case == "all":
        X_norm = range_normalize(X)
        result["normalize_s"] = time.perf_counter() - t
        t_dist = time.perf_counter()
        distances = pairwise_manhattan(X_norm)
        result["distances_s"] = time.perf_counter() - t_dist
        t_weights = time.perf_counter()
        weights = relieff_weights_from_distances(X_norm, distances, Y, args.neighbors)
        result["weights_s"] = time.perf_counter() - t_weights
        result["shape"] = list(weights.shape)
    elif case == "separate":
        distances = pairwise_manhattan(range_normalize(X))
        for action in range(args.actions):
            ReliefF(n_neighbors=args.neighbors).fit(X, Y[:, action], distances=distances)
    result["seconds"] = time.perf_counter() - t
    result["peak_rss_mb"] = peak_rss_mb()
    return result


def run_child(case: str, argv: list[str]) -> dict:
    out = subprocess.run(
        [sys.executable, __file__, *argv, "--case", case],
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--features", type=int, default=35100)
    parser.add_argument("--skrebate-features", type=int, default=1000)
    parser.add_argument("--actions", type=int, default=7)
    parser.add_argument("--neighbors", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-separate", action="store_true", help="skip the 7 separate fits")
    parser.add_argument("--case", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.case:
        print(json.dumps(measure(args.case, args)))
        return

    argv = [a for a in sys.argv[1:]]
    n, m, p, k = args.samples, args.skrebate_features, args.features, args.neighbors
    print(f"ReliefF, k={k}, synthetic Gaussian data, seed {args.seed}; one process per row")
    rows = []
    sub = run_child("subset", argv)
    rows.append(("skrebate 0.8.4 ReliefF", f"{n} x {m}", 1, sub["skrebate_s"], None))
    rows.append(("traversa ReliefF", f"{n} x {m}", 1, sub["ours_s"], None))
    one = run_child("one", argv)
    rows.append(("traversa ReliefF.fit", f"{n} x {p}", 1, one["seconds"], one["peak_rss_mb"]))
    all_ = run_child("all", argv)
    rows.append(
        (
            "traversa relieff_weights (shared)",
            f"{n} x {p}",
            args.actions,
            all_["seconds"],
            all_["peak_rss_mb"],
        )
    )
    if not args.no_separate:
        sep = run_child("separate", argv)
        rows.append(
            (
                "traversa 7 fits, distances= shared",
                f"{n} x {p}",
                args.actions,
                sep["seconds"],
                sep["peak_rss_mb"],
            )
        )

    print(f"{'case':36} {'data':>12} {'actions':>7} {'seconds':>9} {'peak RSS MB':>12}")
    for name, shape, actions, seconds, rss in rows:
        rss_text = f"{rss:12.0f}" if rss is not None else f"{'-':>12}"
        print(f"{name:36} {shape:>12} {actions:7d} {seconds:9.2f} {rss_text}")
    print(
        f"\nOn {n} x {m}: skrebate / traversa = {sub['skrebate_s'] / sub['ours_s']:.0f}x; "
        f"max |weight difference| = {sub['max_abs_diff']:.1e}; "
        f"same top 10: {sub['same_top10']}"
    )
    print(
        f"skrebate on {n} x {p}, extrapolated linearly in features: "
        f"{sub['skrebate_s'] * p / m:.0f} s per action"
    )
    print(
        f"Shared path breakdown: normalize {all_['normalize_s']:.2f} s, distances "
        f"{all_['distances_s']:.2f} s, weights for {args.actions} actions "
        f"{all_['weights_s']:.2f} s; RSS of the data alone {all_['data_rss_mb']:.0f} MB"
    )


if __name__ == "__main__":
    main()
