"""studylib.parallel: in-process with jobs=1, a LocalCluster of one-thread workers otherwise, or an
existing cluster by address (argument or STUDYLIB_SCHEDULER); results in input order."""

import os
import socket
import threading
import time

import pytest

from studylib import parallel


def _square(x):
    parallel.report(seen=x)
    return x * x


def _where(_):
    return os.getpid(), threading.get_ident(), os.environ.get("OMP_NUM_THREADS")


def _fail_on_three(x):
    if x == 3:
        raise ValueError("three is not allowed")
    return x


def _no_cluster(*args, **kwargs):
    raise AssertionError("jobs=1 must not start a cluster")


def test_one_job_runs_here_without_a_cluster(monkeypatch):
    import distributed

    monkeypatch.setattr(distributed, "LocalCluster", _no_cluster)
    monkeypatch.setattr(distributed, "Client", _no_cluster)
    monkeypatch.delenv(parallel.ENV_SCHEDULER, raising=False)
    reports = []
    with parallel.executor(jobs=1) as ex:
        assert ex.address is None
        assert ex.map(_square, [3, 1, 2], on_report=lambda i, info: reports.append((i, info))) == [9, 1, 4]
    assert reports == [(0, {"seen": 3}), (1, {"seen": 1}), (2, {"seen": 2})]
    assert parallel.map(_where, [0], jobs=1) == [(os.getpid(), threading.get_ident(), os.environ.get("OMP_NUM_THREADS"))]
    parallel.long_running()  # outside a task: nothing to give back


def test_jobs_from_the_environment(monkeypatch):
    monkeypatch.setenv(parallel.ENV_JOBS, "1")
    assert parallel.default_jobs() == 1
    monkeypatch.delenv(parallel.ENV_JOBS)
    assert parallel.default_jobs() == (os.cpu_count() or 1)
    with pytest.raises(ValueError):
        with parallel.executor(jobs=0):
            pass


def test_local_cluster_of_single_threaded_workers_keeps_the_order(monkeypatch):
    monkeypatch.delenv(parallel.ENV_SCHEDULER, raising=False)
    reports, done = [], []
    items = list(range(7))
    with parallel.executor(jobs=2) as ex:
        assert ex.address.startswith("tcp://127.0.0.1:") and ex.jobs == 2
        assert list(ex.client.nthreads().values()) == [1, 1], "two workers of one thread each"
        got = ex.map(_square, items, limit=2, on_done=lambda i, r: done.append(i),
                     on_report=lambda i, info: reports.append((i, info["seen"])))
        where = ex.map(_where, range(4))
        workers = set(ex.client.run(os.getpid).values())
        for _ in range(100):  # reports travel through the scheduler, beside the results
            if len(reports) == len(items):
                break
            time.sleep(0.05)
    assert got == [x * x for x in items]
    assert sorted(done) == items
    assert sorted(reports) == [(i, i) for i in items]
    assert {pid for pid, _, _ in where} <= workers and os.getpid() not in workers
    assert {omp for _, _, omp in where} == {"1"}, "workers run numerical libraries on one thread"


def _trim(_):
    return os.environ.get(parallel.MALLOC_TRIM)


def test_local_workers_keep_glibcs_memory_trimming_and_a_dask_value_is_not_passed_on(monkeypatch):
    """Dask's nanny would start each worker with MALLOC_TRIM_THRESHOLD_=65536, which makes a training
    epoch several times slower (benchmarks/results/malloc_trim.md): our workers run without it,
    also when this process inherited it from a Dask worker (a notebook task); a user's own value
    is kept."""
    import dask
    import distributed  # noqa: F401  (loads the nanny's configuration)

    dasks = dask.config.get(f"distributed.nanny.pre-spawn-environ.{parallel.MALLOC_TRIM}")
    assert dasks is not None, "Dask no longer sets the variable: this test and the guard can go"
    monkeypatch.delenv(parallel.ENV_SCHEDULER, raising=False)
    for inherited, seen in ((None, None), (str(dasks), None), ("1048576", "1048576")):
        if inherited is None:
            monkeypatch.delenv(parallel.MALLOC_TRIM, raising=False)
        else:
            monkeypatch.setenv(parallel.MALLOC_TRIM, inherited)
        with parallel.executor(jobs=2) as ex:
            assert set(ex.map(_trim, range(2))) == {seen}, inherited
        assert os.environ.get(parallel.MALLOC_TRIM) == inherited  # restored after the cluster
        assert dask.config.get(f"distributed.nanny.pre-spawn-environ.{parallel.MALLOC_TRIM}") == dasks


def test_a_task_error_is_raised(monkeypatch):
    monkeypatch.delenv(parallel.ENV_SCHEDULER, raising=False)
    with pytest.raises(ValueError, match="three is not allowed"):
        parallel.map(_fail_on_three, range(5), jobs=1)
    with pytest.raises(ValueError, match="three is not allowed"):
        parallel.map(_fail_on_three, range(5), jobs=2)


def test_an_existing_cluster_by_address_or_environment(monkeypatch):
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        (worker_pid,) = client.run(os.getpid).values()
        assert {p for p, _, _ in parallel.map(_where, range(3), scheduler=cluster.scheduler_address)} == {worker_pid}
        monkeypatch.setenv(parallel.ENV_SCHEDULER, cluster.scheduler_address)
        with parallel.executor() as ex:  # jobs: the cluster's threads
            assert ex.address == cluster.scheduler_address and ex.jobs == 1
            assert {p for p, _, _ in ex.map(_where, range(3))} == {worker_pid}


def test_unreachable_scheduler(monkeypatch):
    with socket.socket() as s:  # a port with nothing listening
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(parallel.SchedulerUnreachable, match="no Dask scheduler"):
        with parallel.executor(scheduler=f"tcp://127.0.0.1:{port}", connect_timeout=1):
            pass
    with pytest.raises(parallel.SchedulerUnreachable):
        with parallel.executor(scheduler="not-a-protocol://nowhere", connect_timeout=1):
            pass


def _draw_bar(n):
    from studylib.progress import tqdm

    for _ in tqdm(range(n), desc="inner bar", mininterval=0):
        pass
    return n


def test_progress_bars_are_off_inside_a_worker_task_only(capsys):
    # on a worker (the flag _call sets there) the task's own bar would reach the worker's stderr,
    # i.e. the terminal of `studylib run`, not the notebook's log: it must stay silent
    assert parallel._call(_draw_bar, 3, None, on_worker=True) == 3
    assert "inner bar" not in capsys.readouterr().err
    # the same task in-process draws its bar as usual
    assert parallel._call(_draw_bar, 3, None, on_worker=False) == 3
    assert "inner bar" in capsys.readouterr().err
