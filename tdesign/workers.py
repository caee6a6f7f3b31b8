"""Local worker processes that never outlive the process that started them.

Sweeps and optimisations evaluate designs on a :class:`ProcessPoolExecutor` of
``forkserver`` processes. A worker set up by :func:`worker_init` dies with its parent:

* ``PR_SET_PDEATHSIG`` (Linux) kills it the moment its parent process (the fork
  server) goes away, whatever the cause, ``kill -9`` included;
* a watcher thread waits on the sentinel of the process that created the pool (the
  main process) and ends the worker as soon as that process is gone, on every
  platform.

The parent handles Ctrl-C and SIGTERM; each worker ignores SIGINT and uses one kernel
thread (the processes share the cores).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import multiprocessing
import os
import signal
import threading
from concurrent.futures import ProcessPoolExecutor
from multiprocessing.connection import wait as wait_for

__all__ = ["process_pool", "stop_pool", "worker_init"]

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """Ask the kernel to SIGKILL this process when its parent exits (Linux only)."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


def _watch(sentinel: int) -> None:  # pragma: no cover - runs in the worker processes
    wait_for([sentinel])
    os._exit(1)


def worker_init() -> None:  # pragma: no cover - runs in the worker processes
    """Set up a worker: die with the parent, ignore Ctrl-C, one kernel thread."""
    _die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from tdesign.kernels import limit_threads

    limit_threads(1)
    parent = multiprocessing.parent_process()
    sentinel = getattr(parent, "sentinel", None)
    if isinstance(sentinel, int):
        threading.Thread(target=_watch, args=(sentinel,), daemon=True, name="tdesign-parent-watch").start()


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` forkserver processes set up by :func:`worker_init`."""
    context = multiprocessing.get_context("forkserver")
    return ProcessPoolExecutor(workers, mp_context=context, initializer=worker_init)


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Stop a pool now: terminate its processes rather than finish the running tasks."""
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        if process.is_alive():
            process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
