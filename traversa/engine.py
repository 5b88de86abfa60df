"""The one way traversa runs independent tasks in parallel: dask.distributed.

A loop hands :func:`run` a ``setup`` (called once per worker process, e.g. to make its
Bullet world), a task function ``fn(state, task)`` and its tasks. The tasks run on a
``LocalCluster`` of ``workers`` processes, or on an existing scheduler (``engine.scheduler``
in params.yaml, ``--scheduler`` on the command line), and their results come back to this
process in task order, never in completion order, so what the caller writes is the same
bytes whatever the number of workers or the machines. With one worker and no scheduler the
tasks run here, in this process, without a cluster.

A worker process that dies loses only the task it was running: the scheduler gives the
task to another worker (``retries`` also re-runs a task that raised).
"""

from __future__ import annotations

import atexit
import itertools
import logging
import sys
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import Any

from traversa import blas
from traversa.config import is_scheduler_address
from traversa.errors import TraversaError

#: Re-runs of a task that raised before its error reaches the caller.
RETRIES = 2
#: Seconds to wait for a given scheduler before calling it unreachable.
CONNECT_TIMEOUT_S = 10
#: The local workers' dask settings. A nanny starts its worker with the environment of
#: ``distributed.nanny.pre-spawn-environ``, whose default sets MALLOC_TRIM_THRESHOLD_:
#: any explicit value turns off glibc's dynamic mmap threshold, so every array over
#: 128 KB is mapped and faulted in afresh, and an episode took 127 ms instead of 92 ms
#: (one process, the same episodes, measured side by side: docs/cluster.md). Only the BLAS
#: threads are set. The statistical profiler (a stack sample every 10 ms) is off too.
_WORKER_CONFIG = {
    "distributed.nanny.pre-spawn-environ": {
        "OMP_NUM_THREADS": 1,
        "MKL_NUM_THREADS": 1,
        "OPENBLAS_NUM_THREADS": 1,
    },
    "distributed.worker.profile.enabled": False,
}


class EngineError(TraversaError):
    """A scheduler address that is malformed or cannot be reached."""


def check_address(address: str) -> str:
    """``address`` if it reads as ``tcp://HOST:PORT`` (or ``tls://``), else an EngineError."""
    if not is_scheduler_address(address):
        raise EngineError(f"scheduler address {address!r}: expected tcp://HOST:PORT")
    return address


# -- the worker side ----------------------------------------------------------------------

#: The state ``setup`` made in this worker process, under the key of its run.
_state: dict[str, Any] = {}


def _close_states() -> None:
    """Close the states held (a Bullet client left to the interpreter's teardown prints
    an error as the worker exits)."""
    while _state:
        closing = getattr(_state.popitem()[1], "close", None)
        if closing is not None:
            closing()


atexit.register(_close_states)


def _state_of(key: str, setup: Callable, setup_args: tuple):
    """This process's state for the run ``key``, made on its first task; a previous run's
    state is closed (one Bullet client per worker, not one per run ever seen)."""
    if key not in _state:
        _close_states()
        blas.one_thread()  # the worker's whole life: its cores are the cluster's
        _state[key] = setup(*setup_args)
    return _state[key]


def _call(key: str, setup: Callable, setup_args: tuple, fn: Callable, task):
    return fn(_state_of(key, setup, setup_args), task)


# -- the client side ----------------------------------------------------------------------


@contextmanager
def _quiet_logs():
    """dask's INFO lines (cluster start, worker restarts) stay out of the notebooks."""
    names = ("distributed", "distributed.nanny", "distributed.scheduler", "distributed.worker")
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.ERROR)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels, strict=True):
            lg.setLevel(level)


@contextmanager
def connect(workers: int, scheduler: str | None = None):
    """A dask Client: on ``scheduler`` if given, else on a new LocalCluster of ``workers``
    single-threaded processes (closed on exit)."""
    import dask
    from distributed import Client, LocalCluster

    with _quiet_logs():
        if scheduler is not None:
            check_address(scheduler)
            try:
                c = Client(scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
            except OSError:  # TimeoutError included
                raise EngineError(
                    f"scheduler {scheduler}: cannot connect (no answer within "
                    f"{CONNECT_TIMEOUT_S} s)"
                ) from None
            try:
                yield c
            finally:
                c.close()
            return
        with dask.config.set(_WORKER_CONFIG):
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                # no dashboard; the scheduler's health routes on a free port, not 8787
                scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
                silence_logs=logging.CRITICAL,
                worker_dashboard_address=None,
            )
        c = Client(cluster, set_as_default=False)
        try:
            yield c
        finally:
            c.close()
            cluster.close()


@contextmanager
def session(workers: int, scheduler: str | None = None):
    """One client for several loops (a cluster started once, not per loop), or None where
    :func:`run` would run in this process (one worker, no scheduler)."""
    if workers == 1 and scheduler is None:
        yield None
        return
    with connect(workers, scheduler) as c:
        yield c


def run(
    setup: Callable,
    setup_args: tuple,
    fn: Callable,
    tasks: Iterable,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    desc: str | None = None,
    unit: str = "task",
    weight: Callable[[Any], int] | None = None,
    total: int | None = None,
    initial: int = 0,
    client=None,
) -> Iterator:
    """``fn(setup(*setup_args), task)`` for each task, yielded in task order.

    ``weight(result)`` is how far a result moves the progress bar (default 1; the bar's
    ``total`` defaults to the number of tasks). ``client`` reuses an open dask Client (see
    :func:`connect`) instead of starting one. The generator must be consumed or closed:
    closing it (Ctrl-C, an error in the caller) cancels the tasks not yet returned.
    """
    from tqdm import tqdm

    tasks = list(tasks)
    weight = weight or (lambda _: 1)
    bar = tqdm(
        total=len(tasks) if total is None else total,
        initial=initial,
        desc=desc,
        unit=unit,
        disable=not progress,
        file=sys.stderr,
    )
    try:
        if not tasks:
            return
        if client is None and scheduler is None and (workers == 1 or len(tasks) == 1):
            yield from _run_here(setup, setup_args, fn, tasks, bar, weight)
        elif client is None:
            n = min(workers, len(tasks))
            with connect(n, scheduler) as c:
                yield from _run_on(c, setup, setup_args, fn, tasks, bar, weight)
        else:
            yield from _run_on(client, setup, setup_args, fn, tasks, bar, weight)
    finally:
        bar.close()


def _run_here(setup, setup_args, fn, tasks, bar, weight) -> Iterator:
    """In this process: the state made once, BLAS on one thread (restored afterwards)."""
    with blas.one_thread():
        state = setup(*setup_args)
        try:
            for task in tasks:
                result = fn(state, task)
                bar.update(weight(result))
                yield result
        finally:
            closing = getattr(state, "close", None)
            if closing is not None:
                closing()


_runs = itertools.count()


def _run_on(c, setup, setup_args, fn, tasks, bar, weight) -> Iterator:
    """On the cluster: every task submitted at once (each worker makes its state on its
    first task), the bar fed as tasks complete, results yielded in task order."""
    import uuid

    from distributed import as_completed

    key = f"{uuid.uuid4().hex}-{next(_runs)}"
    with _quiet_logs():
        [args] = c.scatter([setup_args], broadcast=True, hash=False)
    futures = [
        c.submit(_call, key, setup, args, fn, task, pure=False, retries=RETRIES) for task in tasks
    ]
    order = {f.key: i for i, f in enumerate(futures)}
    ready: dict[int, Any] = {}
    following = 0
    try:
        for future, result in as_completed(futures, loop=c.loop, with_results=True):
            index = order[future.key]
            futures[index] = None  # the worker may forget it
            ready[index] = result
            bar.update(weight(result))
            while following in ready:
                yield ready.pop(following)
                following += 1
    finally:
        pending = [f for f in futures if f is not None]
        if pending:
            c.cancel(pending)
