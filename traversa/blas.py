"""BLAS on one thread, wherever traversa runs its own parallelism or times itself."""

from __future__ import annotations

from threadpoolctl import threadpool_limits


def one_thread():
    """A context (or, not exited, a setting for the process's life) with BLAS on one thread.

    traversa parallelises with processes (episodes, walks) and threads (ReliefF) of its
    own, and OpenBLAS's threads only oversubscribe this 2-core machine: the ray caster's
    small float32 cone-test products waited for the other core (150 episodes, 2 workers:
    10 s instead of 15-17 s; 7.8 ms instead of 0.12 ms for 7,300 rays under load). The
    values are the same either way: OpenBLAS splits a product's outputs, not its sums.
    """
    return threadpool_limits(limits=1, user_api="blas")
