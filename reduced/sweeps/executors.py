"""Where the batches of a sweep run: this process, local worker processes, or a dask cluster."""

from __future__ import annotations

import re
import signal
import sys

from .results import _run_task


class WorkerDiedError(RuntimeError):
    """A worker process ended abruptly (killed, out of memory, a crash in compiled code)."""


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group; the parent saves and stops the workers.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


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
    with cf.ProcessPoolExecutor(workers, mp_context=ctx, initializer=_ignore_sigint) as pool:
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
