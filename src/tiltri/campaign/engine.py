"""The engine that campaigns, tunings and contests run through: :func:`parallel_map` on local
worker processes, which never outlive the process that started them, or on a Dask distributed
cluster."""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, Iterator

from ..errors import ScenarioError

__all__ = ["parallel_map"]

_PR_SET_PDEATHSIG = 1  # linux/prctl.h
_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}


def _die_with(parent: int, pdeathsig: bool = True) -> None:
    """Make this process exit when ``parent`` (the pid of its parent) exits.

    On Linux the kernel sends SIGKILL at the parent's death (``prctl(PR_SET_PDEATHSIG)``; strictly,
    when the parent's thread that started this process ends: here the one that runs the
    campaign and waits for its pool); the parent may have died before that took effect, so the
    parent pid is checked after it. A thread that watches the parent pid is the fallback
    everywhere: an orphan is re-parented, and its parent pid changes.
    """
    if pdeathsig and sys.platform.startswith("linux"):
        import ctypes

        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.2)
        os._exit(1)

    threading.Thread(target=watch, name="tiltri-parent-watch", daemon=True).start()


def _worker_init(parent: int) -> None:
    """Start of each local worker: die with the driver, and leave Ctrl-C to it.

    A terminal sends SIGINT to the whole process group; the driver stops the workers itself,
    so a worker ignores SIGINT (and prints no traceback), and SIGTERM simply ends it (a
    handler the driver installed is not the worker's). It was started with both blocked (see
    :func:`_local_map`) so that neither reaches it before this.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)
    _die_with(parent)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Stop a pool now: queued chunks are dropped, running ones killed (they are not on disk,
    so the next run does them again)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())  # the executor's own processes
    manager = getattr(pool, "_executor_manager_thread", None)  # shutdown() drops the executor's reference
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        p.kill()
    for p in procs:
        p.join(timeout=5)
    # Before Python 3.12 the interpreter's exit hook wakes every pool's manager thread through a
    # pipe it does not check is open; once the killed workers have ended the manager (which closes
    # that pipe), the hook would print "Bad file descriptor" at exit. Wait for the manager (taken
    # before shutdown(), which forgets it) and take its pipe off the hook's list.
    import concurrent.futures.process as _cfp

    if manager is not None:
        manager.join(timeout=5)
        getattr(_cfp, "_threads_wakeups", {}).pop(manager, None)


def parallel_map(fn, shared: Any, tasks: list[tuple[int, Any]], workers: int | None = None,
                 scheduler: str | None = None, key: str = "tiltri") -> Iterator[tuple[int, Any]]:
    """The campaign engine: ``fn(shared, task)`` for every ``(k, task)`` of ``tasks``, on local worker
    processes (``workers``, default one per CPU) or on the Dask cluster at ``scheduler``; yields
    ``(k, result)`` in order of completion. ``shared`` goes to every worker once (Dask: scattered).
    Local workers never outlive the calling process; closing the generator (an interrupt, a failed
    task) stops them at once. Campaigns, tunings and contests all run through it."""
    if scheduler:
        return _dask_map(fn, shared, tasks, scheduler, key)
    return _local_map(fn, shared, tasks, workers or os.cpu_count() or 1)


def _local_map(fn, shared: Any, todo: list[tuple[int, Any]], workers: int) -> Iterator[tuple[int, Any]]:
    if workers == 1:
        for k, task in todo:
            yield k, fn(shared, task)
        return
    # workers are children of this process (fork on Linux, spawn elsewhere), so that they can
    # watch it; they start with SIGINT and SIGTERM blocked, until their initializer has run
    context = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_worker_init,
                               initargs=(os.getpid(),))
    try:
        masked = hasattr(signal, "pthread_sigmask")
        if masked:
            old = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
        try:
            futures = {pool.submit(fn, shared, task): k for k, task in todo}  # starts the workers
        finally:
            if masked:
                signal.pthread_sigmask(signal.SIG_SETMASK, old)
        for fut in as_completed(futures):
            yield futures[fut], fut.result()
    except BaseException:  # Ctrl-C, SIGTERM, a failed task, or the consumer closing this generator
        _stop_pool(pool)
        raise
    pool.shutdown()


#: how long to wait for a Dask scheduler to answer before giving up [s]
SCHEDULER_TIMEOUT_S = 5


def _dask_map(fn, shared: Any, todo: list[tuple[int, Any]], scheduler: str, key: str) -> Iterator[tuple[int, Any]]:
    from distributed import Client, as_completed as dask_completed

    try:
        client = Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S}s")
    except (OSError, TimeoutError, ValueError) as exc:  # nothing listens there, or not a scheduler address
        raise ScenarioError("tiltri", "--scheduler", scheduler,
                            f"no Dask scheduler answered within {SCHEDULER_TIMEOUT_S} s ({exc})") from None
    with client:
        shared_f = client.scatter(shared, broadcast=True)
        futures = [client.submit(fn, shared_f, task, key=f"{key}-{k}", pure=False) for k, task in todo]
        index = {f.key: k for f, (k, _) in zip(futures, todo, strict=True)}
        for fut in dask_completed(futures):
            yield index[fut.key], fut.result()
