"""One executor for independent tasks: in-process, a local Dask cluster, or an existing one.

``studylib run`` maps a batch's notebooks through it, and a study's own sweeps (seeds, sizes, a
grid) use the same call, so one scheduler address moves a whole study to a cluster::

    from studylib import parallel
    scores = parallel.map(train_one, seeds, desc="seeds")   # results in input order

Where the tasks run:

- ``jobs=1`` runs them here, one after another, with no cluster started.
- ``jobs=N`` (default: ``os.cpu_count()``) starts a ``dask.distributed.LocalCluster`` of ``N``
  single-threaded worker processes (``OMP/MKL/OPENBLAS_NUM_THREADS=1``; torch, when a task has
  imported it, is set to one thread too) for the duration of the call, and stops it afterwards.
- ``scheduler="tcp://host:8786"`` sends them to an existing cluster instead. Its workers must
  import this same checkout (a shared file system, or the same commit installed) and see the
  same output folders, and should run one thread each if results are to match a local run.

Both can come from the environment: ``STUDYLIB_SCHEDULER`` (an address) and ``STUDYLIB_JOBS``
(a count). ``studylib run`` sets them for the notebooks it starts: with ``--jobs 1`` a notebook's
sweeps run in-process; otherwise they go to the batch's own cluster (the local one it started,
or the ``--scheduler`` one). A task that only waits on other tasks (a notebook whose sweeps run on
the same cluster) calls :func:`long_running` first, so it does not hold a worker's only thread.

Functions travel by cloudpickle: functions defined in a notebook work; functions of ``studylib``
are imported by the workers. A task can send progress to the caller with :func:`report`.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import threading
import uuid
import warnings
from typing import Any, Callable, Iterable, Iterator

from . import progress

ENV_SCHEDULER = "STUDYLIB_SCHEDULER"
ENV_JOBS = "STUDYLIB_JOBS"
# Dask's nanny starts every worker with MALLOC_TRIM_THRESHOLD_=65536 (its config key
# distributed.nanny.pre-spawn-environ), so that glibc hands freed memory back to the system at once.
# Training frees and reallocates its activation buffers at every mini-batch, and each batch then
# pays page faults for memory it had a moment before: on this machine a DeLaN epoch ran 3.9x
# slower, an LSTM update 2.4x and a BiGAN epoch 3.3x (benchmarks/results/malloc_trim.md). The
# clusters started here keep glibc's default (its own dynamic threshold), and a process that
# inherited Dask's value does not pass it on (:func:`glibc_trim_default`).
MALLOC_TRIM = "MALLOC_TRIM_THRESHOLD_"
ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
CONNECT_TIMEOUT_S = 10

_task = threading.local()  # inside a task: where report() sends to, and whether it is on a worker
# (progress bars learn the latter from _call, through progress.silenced: progress imports nothing here)


def default_jobs() -> int:
    """``STUDYLIB_JOBS`` if set, else the number of cores."""
    env = os.environ.get(ENV_JOBS, "").strip()
    return max(1, int(env)) if env else (os.cpu_count() or 1)


class SchedulerUnreachable(OSError):
    """The scheduler address is malformed, or nothing answers there in time."""


class Executor:
    """Runs tasks in-process (``client is None``) or through a ``dask.distributed.Client``."""

    def __init__(self, client=None, jobs: int = 1):
        self.client = client
        self.jobs = jobs

    @property
    def address(self) -> str | None:
        """The scheduler's address (to hand to subprocesses), or None when in-process."""
        return self.client.scheduler.address if self.client is not None else None

    def map(self, fn: Callable, items: Iterable, desc: str | None = None, limit: int | None = None,
            on_done: Callable[[int, Any], None] | None = None,
            on_report: Callable[[int, dict], None] | None = None) -> list:
        """``[fn(x) for x in items]``, in input order; the first task error is raised.

        ``limit`` caps how many tasks are submitted at once (default: all); ``on_done(i, result)``
        runs here as each task finishes; ``on_report(i, info)`` receives a task's :func:`report`
        calls; ``desc`` draws a progress bar of finished tasks.
        """
        items = list(items)
        bar = progress.tqdm(total=len(items), desc=desc) if desc is not None else None

        def done(i, result):
            if bar is not None:
                bar.update(1)
            if on_done is not None:
                on_done(i, result)

        try:
            if self.client is None:
                return self._map_here(fn, items, done, on_report)
            return self._map_dask(fn, items, limit or len(items) or 1, done, on_report)
        finally:
            if bar is not None:
                bar.close()

    @staticmethod
    def _map_here(fn, items, done, on_report) -> list:
        results = []
        for i, item in enumerate(items):
            sink = (lambda info, i=i: on_report(i, info)) if on_report else None
            results.append(_call(fn, item, sink, on_worker=False))
            done(i, results[-1])
        return results

    def _map_dask(self, fn, items, limit, done, on_report) -> list:
        from distributed import as_completed

        token = uuid.uuid4().hex[:8]
        name = getattr(fn, "__name__", "task")
        topic = f"studylib-{token}" if on_report else None
        if topic:  # reports arrive on the client's event-loop thread
            self.client.subscribe_topic(topic, lambda event: on_report(event[1]["i"], event[1]["info"]))
        results: list = [None] * len(items)
        futures: dict = {}
        todo = iter(enumerate(items))
        running = as_completed()

        def submit_next():
            for i, item in todo:
                fut = self.client.submit(_call, fn, item, (topic, i) if topic else None,
                                         key=f"{name}-{token}-{i}", pure=False)
                futures[fut] = i
                running.add(fut)
                return

        try:
            for _ in range(min(limit, len(items))):
                submit_next()
            for fut in running:
                i = futures.pop(fut)
                results[i] = fut.result()  # re-raises the task's exception, with its traceback
                done(i, results[i])
                submit_next()
        except BaseException:  # an error or Ctrl-C: drop what has not finished
            for fut in futures:
                fut.cancel()
            raise
        finally:
            if topic:
                self.client.unsubscribe_topic(topic)
        return results


@contextlib.contextmanager
def glibc_trim_default() -> Iterator[None]:
    """For the block: Dask's nannies set no ``MALLOC_TRIM_THRESHOLD_`` for the workers they start,
    and if this process inherited Dask's value (it runs on such a worker, e.g. a notebook
    task), the variable is removed from its environment, so that the processes it starts (a
    notebook's kernel, a cluster's workers) keep glibc's default. A value that differs from
    Dask's (the user's own) is left alone. The environment is restored afterwards."""
    import dask
    import distributed  # noqa: F401  (its import loads the nanny's configuration read below)

    key = f"distributed.nanny.pre-spawn-environ.{MALLOC_TRIM}"
    dasks, inherited = dask.config.get(key, None), os.environ.get(MALLOC_TRIM)
    drop = dasks is not None and inherited == str(dasks)
    if drop:
        del os.environ[MALLOC_TRIM]
    try:
        with dask.config.set({key: None}):
            yield
    finally:
        if drop:
            os.environ[MALLOC_TRIM] = inherited


@contextlib.contextmanager
def executor(jobs: int | None = None, scheduler: str | None = None,
             connect_timeout: float | None = None) -> Iterator[Executor]:
    """An :class:`Executor` for the duration of the block (a local cluster is stopped after).

    ``scheduler`` (default ``$STUDYLIB_SCHEDULER``) connects to an existing cluster, where
    ``jobs`` (default: the cluster's threads) is how many tasks :meth:`Executor.map` runs at once
    for the runner; otherwise ``jobs`` (default :func:`default_jobs`) worker processes are
    started, or none when it is 1.
    An unreachable scheduler raises :class:`SchedulerUnreachable` within ``connect_timeout``
    seconds (default ``CONNECT_TIMEOUT_S``).
    """
    scheduler = scheduler or os.environ.get(ENV_SCHEDULER) or None
    if jobs is None and scheduler is None:
        jobs = default_jobs()
    if jobs is not None and jobs < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs}")
    if scheduler is None and jobs == 1:
        yield Executor(None, 1)
        return
    from distributed import Client, LocalCluster

    with contextlib.ExitStack() as stack:
        if scheduler is None:
            stack.enter_context(glibc_trim_default())  # entered first: it outlives the cluster
            with warnings.catch_warnings():  # its HTTP port taken by another cluster: it moves on
                warnings.filterwarnings("ignore", message="Port .* is already in use")
                cluster = stack.enter_context(LocalCluster(
                    n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None,
                    env=dict(ONE_THREAD), silence_logs=logging.ERROR))
            client = stack.enter_context(Client(cluster))
        else:
            try:
                client = stack.enter_context(Client(scheduler, timeout=connect_timeout or CONNECT_TIMEOUT_S))
            except (OSError, ValueError, TypeError) as exc:  # TimeoutError is an OSError
                raise SchedulerUnreachable(f"no Dask scheduler at {scheduler!r}: {exc}") from exc
            jobs = jobs or sum(client.nthreads().values()) or 1
        yield Executor(client, jobs)


def map(fn: Callable, items: Iterable, jobs: int | None = None, scheduler: str | None = None,
        desc: str | None = None) -> list:
    """``[fn(x) for x in items]`` through :func:`executor` (see the module docstring)."""
    with executor(jobs, scheduler) as ex:
        return ex.map(fn, items, desc=desc)


def report(**info) -> None:
    """From inside a task: send ``info`` to the caller's ``on_report`` (no-op elsewhere)."""
    sink = getattr(_task, "sink", None)
    if sink is None:
        return
    if callable(sink):
        sink(info)
    else:
        from distributed import get_worker

        topic, i = sink
        get_worker().log_event(topic, {"i": i, "info": info})


def long_running() -> None:
    """From inside a task that mostly waits (e.g. on a subprocess or on other tasks): give the
    worker's thread back, so tasks it starts on the same cluster can run. No-op in-process."""
    if getattr(_task, "on_worker", False):
        from distributed import secede

        secede()


def _call(fn, item, sink, on_worker: bool = True):
    """Run one task (on a worker: with torch on one thread and progress bars off) with the
    reporting sink set."""
    if on_worker and "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)
    previous = getattr(_task, "sink", None), getattr(_task, "on_worker", False)
    _task.sink, _task.on_worker = sink, on_worker
    try:
        with progress.silenced(on_worker):
            return fn(item)
    finally:
        _task.sink, _task.on_worker = previous


__all__ = ["ENV_JOBS", "ENV_SCHEDULER", "MALLOC_TRIM", "Executor", "SchedulerUnreachable", "default_jobs", "executor",
           "glibc_trim_default", "long_running", "map", "report"]
