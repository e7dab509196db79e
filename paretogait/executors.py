"""Executors that dispatch evaluations: all of them ``concurrent.futures.Executor``s.

* ``process`` (default): a local process pool, one worker per core
  (``spawn`` start method, so that workers never inherit the runner's open
  HDF5 file or its progress-bar thread);
* ``thread``: a thread pool (for plugins that release the GIL, and tests);
* ``serial``: runs each evaluation in the calling process, in order;
* ``dask``: the executor of a ``dask.distributed.Client`` connected to the
  scheduler named by ``[executor] address`` (install the ``distributed``
  extra).
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable
from concurrent.futures import Executor, Future, ProcessPoolExecutor, ThreadPoolExecutor
from contextlib import contextmanager
from typing import Any, Iterator

from paretogait.config import ExecutorSection
from paretogait.errors import ConfigError

__all__ = ["SerialExecutor", "make_executor", "default_workers"]


class SerialExecutor(Executor):
    """Runs every submitted call at once, in the calling thread."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        fut: Future = Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # delivered through the future, as a pool would
            fut.set_exception(exc)
        return fut


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _single_threaded_worker() -> None:
    """Process-pool initializer: one BLAS/OpenMP thread per worker.

    The pool already runs one worker per core; letting each worker's linear
    algebra (MUMPS, OpenBLAS) spawn threads as well oversubscribes the cores
    (measured: a third of the CPU time went to the kernel in a 2-worker walking
    study).  A value the user set in the environment is kept.
    """
    for var in _THREAD_VARS:
        os.environ.setdefault(var, "1")


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@contextmanager
def make_executor(section: ExecutorSection) -> Iterator[tuple[Executor, int]]:
    """Yield ``(executor, n_workers)`` for an ``[executor]`` section; shut it down after."""
    workers = section.workers or default_workers()
    if section.kind == "serial":
        yield SerialExecutor(), 1
        return
    if section.kind == "thread":
        with ThreadPoolExecutor(max_workers=workers) as ex:
            yield ex, workers
        return
    if section.kind == "process":
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                 initializer=_single_threaded_worker) as ex:
            yield ex, workers
        return
    # dask
    try:
        from distributed import Client
    except ImportError:
        raise ConfigError(
            "executor.kind = 'dask' needs dask.distributed: pip install 'paretogait[distributed]'"
        ) from None
    try:
        client = Client(section.address, timeout=f"{section.connect_timeout}s")
    except (OSError, TimeoutError) as exc:
        raise ConfigError(
            f"executor.address: cannot reach the Dask scheduler at {section.address!r}: {exc}"
        ) from None
    try:
        n = len(client.scheduler_info().get("workers", {})) or workers
        yield client.get_executor(pure=False), n
    finally:
        client.close()
