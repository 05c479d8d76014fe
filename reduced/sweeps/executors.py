"""Where the batches of a sweep run: this process, local worker processes, or a dask cluster."""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import signal
import sys
import threading
import time

from .journal import HELD_LOCKS
from .results import _run_task


class WorkerDiedError(RuntimeError):
    """A worker process ended abruptly (killed, out of memory, a crash in compiled code)."""


#: s between a worker's checks that its parent is alive
PARENT_CHECK_INTERVAL = 0.5
#: prctl's option that has the kernel signal a process when its parent dies (linux/prctl.h)
_PR_SET_PDEATHSIG = 1


#: the thread pools of numerical libraries a worker limits to one thread, and the variables
#: that do it for the processes it starts: the workers are the parallelism, one a core
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


def _one_thread() -> None:
    """Limit this process's BLAS and OpenMP pools to one thread (as dask's nanny does for its workers).

    Two workers on two cores, each with a BLAS pool of two threads, would run four busy
    threads on two cores; OpenBLAS's threads spin while they wait. The film and the
    reduced kernel start no such threads (a worker runs its main thread and the parent
    watchdog), but a model of the caller's may.
    """
    import threadpoolctl  # here, not at the top: `import reduced` stays light

    os.environ.update(dict.fromkeys(THREAD_VARIABLES, "1"))
    threadpoolctl.threadpool_limits(1)


def _start_worker(parent: int) -> None:
    """Set up a local worker process: Ctrl-C is for its parent; it ends when its parent ends;
    its numerical libraries run on one thread (`_one_thread`).

    Ctrl-C reaches the whole process group; the parent saves and stops the workers. A parent
    that dies without stopping them (SIGKILL, a crash) would leave them running their queue
    for minutes: on Linux the kernel kills a worker when its parent dies (PR_SET_PDEATHSIG);
    everywhere a thread of the worker checks every `PARENT_CHECK_INTERVAL` s that its parent
    is still `parent` (an orphan is adopted by another process) and ends the worker if not.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for fd in HELD_LOCKS:  # the parent's journal lock, inherited by the fork: the parent's alone
        with contextlib.suppress(OSError):
            os.close(fd)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True, name="parent-watchdog").start()
    _one_thread()


def _watch_parent(parent: int) -> None:
    # A worker in compiled code holds the GIL for up to a batch (~0.3 s); this thread runs between.
    while os.getppid() == parent:
        time.sleep(PARENT_CHECK_INTERVAL)
    os._exit(1)


def _serial(tasks):
    for task in tasks:
        yield _run_task(task)


def _local_pool(tasks, workers: int):
    import concurrent.futures as cf
    import multiprocessing as mp

    # On Linux the workers are forked: they start at once with the package already imported,
    # and unlike spawn or forkserver they do not run the caller's __main__ again, so a
    # script without an ``if __name__ == "__main__"`` guard works. The kernel holds no
    # threads or locks, which is what makes forking safe. Elsewhere fork is unsafe or absent.
    ctx = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    pool = cf.ProcessPoolExecutor(workers, mp_context=ctx, initializer=_start_worker, initargs=(os.getpid(),))
    with pool:
        # A set, each future dropped once its batch is handed on: a finished future holds
        # its batch, and a large sweep's batches do not fit in memory together.
        futures = {pool.submit(_run_task, t) for t in tasks}
        try:
            for future in cf.as_completed(futures):
                futures.discard(future)
                try:
                    batch = future.result()
                except cf.process.BrokenProcessPool:
                    raise WorkerDiedError(
                        "a worker process ended abruptly (killed, or out of memory); the points"
                        " finished before it are kept in the store, if one was given: run the"
                        " same sweep again to resume"
                    ) from None
                del future
                yield batch
        finally:
            for future in futures:
                future.cancel()


#: a scheduler address: an optional protocol, a host and a port
_ADDRESS = re.compile(r"^([a-z]+://)?[A-Za-z0-9_.\-\[\]:]+:\d+$")


def check_address(scheduler) -> str:
    """`scheduler` if it reads as a scheduler address ("tcp://host:8786"), else a ValueError.

    Checked before a Client exists: a Client that fails to start complains again at exit.
    """
    if not isinstance(scheduler, str) or not _ADDRESS.match(scheduler):
        raise ValueError(f"scheduler={scheduler!r} must be an address like 'tcp://host:8786' or a distributed.Client")
    return scheduler


def connect(scheduler, timeout: float):
    """A dask.distributed Client for `scheduler` (an address or a Client) and whether we own it."""
    try:
        import distributed
    except ImportError:
        raise ImportError(
            "running a sweep on a dask cluster needs dask.distributed; install it with `pip install 'multiring[dask]'`"
        ) from None
    if isinstance(scheduler, distributed.Client):
        return scheduler, False
    check_address(scheduler)
    try:
        client = distributed.Client(scheduler, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise ConnectionError(f"no dask scheduler answered at {scheduler!r} within {timeout:g} s ({exc})") from None
    return client, True


def _dask(tasks, client):
    import distributed

    futures = set(client.map(_run_task, tasks, pure=False))
    try:
        for future in distributed.as_completed(futures, loop=client.loop):
            batch = future.result()
            # released: the cluster forgets a batch once it is here
            futures.discard(future)
            future.release()
            del future
            yield batch
    finally:
        client.cancel(list(futures))
