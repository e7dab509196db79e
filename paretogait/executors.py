"""Executors that dispatch evaluations: all of them ``concurrent.futures.Executor``s.

* ``process`` (default): a local process pool, one worker per core
  (``spawn`` start method, so that workers never inherit the runner's open
  HDF5 file or its progress-bar thread);
* ``thread``: a thread pool (for plugins that release the GIL, and tests);
* ``serial``: runs each evaluation in the calling process, in order;
* ``dask``: the executor of a ``dask.distributed.Client`` connected to the
  scheduler named by ``[executor] address`` (install the ``distributed``
  extra).  The scheduler and its workers run code in this process: results
  come back pickled (see ``docs/study_files.md``); name only a scheduler you
  trust.

Process-pool workers end with the runner: on Linux each worker asks the
kernel for ``SIGKILL`` when its parent dies (``PR_SET_PDEATHSIG``), and on
every platform a watchdog thread in the worker exits it once its parent
process is gone.  The multiprocessing resource tracker then sees its last
writer close and ends too.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor, ThreadPoolExecutor
from contextlib import contextmanager
from typing import Any

from paretogait.config import ExecutorSection
from paretogait.errors import ConfigError

__all__ = ["SerialExecutor", "default_workers", "make_executor", "pool_size"]


class SerialExecutor(Executor):
    """Runs every submitted call at once, in the calling thread."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        fut: Future = Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - delivered through the future, as a pool would
            fut.set_exception(exc)
        return fut


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


_PR_SET_PDEATHSIG = 1
#: Seconds between two looks of a worker's watchdog at its parent.
_WATCHDOG_PERIOD = 0.5


def _die_with_parent(parent_pid: int) -> None:
    """End this process when ``parent_pid`` (the runner) dies.

    Linux: ``prctl(PR_SET_PDEATHSIG, SIGKILL)``, which the kernel honours even
    while the worker is busy in C code (IPOPT holds the GIL).  Everywhere: a
    daemon thread that exits the process once the parent is gone (its pid no
    longer our parent's).  A parent that died before this ran is caught by
    the first look.
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the watchdog remains
            pass
    if os.getppid() != parent_pid:
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(_WATCHDOG_PERIOD)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="paretogait-parent-watchdog", daemon=True).start()


def _single_threaded_worker(parent_pid: int | None = None) -> None:
    """Process-pool initializer: one BLAS/OpenMP thread per worker; dies with the runner.

    The pool already runs one worker per core; letting each worker's linear
    algebra (MUMPS, OpenBLAS) spawn threads as well oversubscribes the cores
    (measured: a third of the CPU time went to the kernel in a 2-worker walking
    study).  A value the user set in the environment is kept.
    """
    for var in _THREAD_VARS:
        os.environ.setdefault(var, "1")
    if parent_pid is not None:
        _die_with_parent(parent_pid)


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def pool_size(section: ExecutorSection) -> int:
    """Workers a local executor of ``section`` runs (1 for ``serial``)."""
    if section.kind == "serial":
        return 1
    return section.workers or default_workers()


@contextmanager
def make_executor(section: ExecutorSection) -> Iterator[tuple[Executor, int]]:
    """Yield ``(executor, n_workers)`` for an ``[executor]`` section; shut it down after."""
    workers = pool_size(section)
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
                                 initializer=_single_threaded_worker,
                                 initargs=(os.getpid(),)) as ex:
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
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise ConfigError(
            f"executor.address: cannot reach the Dask scheduler at {section.address!r}: {exc}"
        ) from None
    try:
        n = len(client.scheduler_info().get("workers", {})) or workers
        yield client.get_executor(pure=False), n
    finally:
        client.close()
