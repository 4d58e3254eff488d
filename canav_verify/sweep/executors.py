"""Executors: run :func:`~canav_verify.sweep.point.run_point` over tasks, yield records as they
finish.

* ``local``: a :class:`concurrent.futures.ProcessPoolExecutor` (``forkserver`` start method
  where available, with the certification and simulation modules preloaded once, so workers
  start fast and fork from a process with no threads). Workers run single-threaded BLAS, as
  Dask's workers do: the local optimisations of the witness search round differently with
  another BLAS thread count (a witness side moved in the 4th digit), so this keeps results
  identical across executors, and 2 processes do not oversubscribe 2 cores;
* ``dask``: a ``distributed`` client on an existing scheduler (``scheduler`` address) or on a
  ``LocalCluster`` on loopback; imported lazily (optional extra ``canav-verify[dask]``).

Both yield ``(index, record)`` pairs; an infrastructure failure (a worker that died, a lost
connection) yields a record with ``status = "failed"`` and ``error.stage = "executor"``.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed

from canav_verify.errors import ArgumentError
from canav_verify.sweep.point import POINT_SCHEMA, PointTask, run_point

__all__ = ["EXECUTORS", "run_local", "run_dask", "default_workers"]

EXECUTORS = ("local", "dask")
_PRELOAD = ["canav_verify.sweep.point", "canav_verify.certificates.certify",
            "canav_verify.simulate"]


def default_workers() -> int:
    """``os.cpu_count()`` (at least 1)."""
    return max(1, os.cpu_count() or 1)


def _check_workers(workers) -> int:
    if workers is None:
        return default_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ArgumentError(f"workers: must be an integer >= 1, got {workers!r}")
    return workers


def _infra_failure(task: PointTask, exc: BaseException) -> dict:
    return {"schema": POINT_SCHEMA, "key": task.key, "values": dict(task.values),
            "status": "failed", "gains": None, "layout": None, "certificate": None,
            "simulation": None, "seconds": 0.0, "cpu_seconds": 0.0,
            "error": {"type": type(exc).__name__, "message": str(exc), "stage": "executor"}}


SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                     "MKL_NUM_THREADS": "1"}


@contextlib.contextmanager
def _single_thread_env():
    """Set :data:`SINGLE_THREAD_ENV` while worker processes (and the fork server) start."""
    old = {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}
    os.environ.update(SINGLE_THREAD_ENV)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _context():
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(_PRELOAD)
        return ctx
    return mp.get_context("spawn")


def run_local(tasks: Sequence[PointTask], *, workers: int | None = None
              ) -> Iterator[tuple[int, dict]]:
    """Run the tasks on a local process pool; yields ``(index, record)`` as points finish."""
    workers = _check_workers(workers)
    if not tasks:
        return
    pool = ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=_context())
    try:
        with _single_thread_env():  # the processes start at submit
            futures = {pool.submit(run_point, t): i for i, t in enumerate(tasks)}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                rec = fut.result()
            except Exception as exc:  # BrokenProcessPool, unpicklable result, ...
                rec = _infra_failure(tasks[i], exc)
            yield i, rec
    finally:
        # on an interrupt: drop the points not started, keep what finished
        pool.shutdown(wait=True, cancel_futures=True)


def run_dask(tasks: Sequence[PointTask], *, scheduler: str | None = None,
             workers: int | None = None) -> Iterator[tuple[int, dict]]:
    """Run the tasks on Dask distributed; yields ``(index, record)`` as points finish.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``); otherwise a ``LocalCluster`` of
        ``workers`` single-threaded worker processes on 127.0.0.1 is started and closed.
        Rows equal the local executor's when the cluster's workers run single-threaded BLAS
        (the default of Dask's nannies, ``distributed.nanny.pre-spawn-environ``).
    """
    try:
        from distributed import Client, LocalCluster, as_completed  # optional: dask extra
    except ImportError:
        raise ArgumentError("executor: 'dask' needs the optional extra: "
                            "pip install 'canav-verify[dask]' (dask and distributed)") from None
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler):
        raise ArgumentError(f"scheduler: must be an address string, got {scheduler!r}")
    workers = _check_workers(workers)
    if not tasks:
        return
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=min(workers, len(tasks)), threads_per_worker=1,
                               processes=True, host="127.0.0.1", dashboard_address=None)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout="20s")
        except OSError as exc:
            raise ArgumentError(f"scheduler: cannot connect to {scheduler!r}: {exc}") from None
    try:
        futures = [client.submit(run_point, t, key=f"canav-point-{t.key or i}-{i}", pure=False)
                   for i, t in enumerate(tasks)]
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in as_completed(futures):
                i = index[fut.key]
                try:
                    rec = fut.result()
                except Exception as exc:  # worker lost, killed task, ...
                    rec = _infra_failure(tasks[i], exc)
                yield i, rec
        finally:
            client.cancel(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
