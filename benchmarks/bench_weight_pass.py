"""ReliefF's weight pass (``relieff._accumulate``) against the same pass with numpy's gathers,
side by side in one process, alternated, on the shape of the main split (1000 ReliefF rows x
35100 features, 54000 instance-neighbour pairs, 7 actions), and whether both give the same
bits. Prints a table; asserts nothing.

    .venv/bin/python benchmarks/bench_weight_pass.py [--rounds 3] [--threads 2]
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from traversa import blas
from traversa.learning import relieff


def numpy_gathers(X, first, second, coef, n_threads: int) -> np.ndarray:
    """The weight pass with numpy's take, subtract and abs (they hold the GIL)."""
    coef_t = np.ascontiguousarray(coef.T)
    weights = np.zeros((coef.shape[1], X.shape[1]))
    size = relieff._WEIGHT_BLOCK_FEATURES

    def block_weights(start: int) -> None:
        block = np.ascontiguousarray(X[:, start : start + size])
        total = np.zeros((coef.shape[1], block.shape[1]))
        for p0 in range(0, first.size, relieff._WEIGHT_BLOCK_PAIRS):
            p1 = min(p0 + relieff._WEIGHT_BLOCK_PAIRS, first.size)
            a = np.take(block, first[p0:p1], axis=0)
            np.subtract(a, np.take(block, second[p0:p1], axis=0), out=a)
            total += coef_t[:, p0:p1] @ np.abs(a, out=a)
        weights[:, start : start + block.shape[1]] = total

    with blas.one_thread(), ThreadPoolExecutor(n_threads) as pool:
        list(pool.map(block_weights, range(0, X.shape[1], size)))
    return weights


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    X = rng.random((1000, 35100))
    first, second = rng.integers(0, 1000, size=(2, 54000))
    coef = rng.standard_normal((first.size, 7))
    relieff._accumulate(X[:, :300], first, second, coef, 1)  # numba's compile, not timed
    times = {"numpy gathers": [], "compiled": []}
    same = True
    for _ in range(args.rounds):
        t = time.perf_counter()
        want = numpy_gathers(X, first, second, coef, args.threads)
        times["numpy gathers"].append(time.perf_counter() - t)
        t = time.perf_counter()
        got = relieff._accumulate(X, first, second, coef, args.threads)
        times["compiled"].append(time.perf_counter() - t)
        same &= bool(np.array_equal(got, want))
    print(f"weight pass, 1000 x 35100, {first.size} pairs, {args.threads} threads")
    for name, ts in times.items():
        print(f"  {name:<14} " + "  ".join(f"{t:.2f} s" for t in ts))
    print(f"  same bits: {same}")


if __name__ == "__main__":
    main()
