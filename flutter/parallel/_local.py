"""The local Dask cluster of a study: worker processes deaf to Ctrl-C, stopped at once on an interrupt.

A terminal sends Ctrl-C (SIGINT) to every process of its foreground group: the study and the
worker processes of its :class:`distributed.LocalCluster`. Workers that receive it die each with
a traceback, and an orderly ``close()`` waits for their running tasks (seconds). Here the
worker processes are born with SIGINT blocked, so only the study sees it; when the study leaves
its cluster by an exception (``KeyboardInterrupt`` or another) it kills the worker processes,
closes its client and stops the cluster's event loop where it is, with Dask's messages about
that teardown held back: the study stops in well under a second, with nothing printed by Dask,
and no process of the cluster left.

How the workers come to block SIGINT: Dask starts them (``spawn``: fork, then exec) from threads
of the cluster's event loop, and a process inherits the signal mask of the thread that forks it,
through ``exec``. The cluster runs on an event loop of its own whose thread is started with
SIGINT blocked (that thread only: the main thread keeps receiving Ctrl-C, during start-up too),
and every thread that thread starts inherits the mask. Python's multiprocessing unblocks SIGINT
in the thread that starts its resource tracker; the tracker is therefore started beforehand,
from the calling thread.

While the tasks run, the study itself does not let Python raise ``KeyboardInterrupt`` wherever
the main thread is (inside Dask it can be swallowed by a ``__del__``, or leave a traceback
logged): :func:`sigint_deferred` notes the Ctrl-C and the runner raises it between two results.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import multiprocessing
import multiprocessing.connection
import signal
import threading
import time

__all__ = ["LocalStudyCluster", "sigint_deferred", "quiet_logs"]

log = logging.getLogger("flutter.parallel")

#: loggers held back while a cluster is torn down after an interrupt (their messages are about the teardown)
_QUIET = ("distributed", "tornado", "asyncio")

#: the name multiprocessing gives Dask's worker processes (distributed.nanny.WorkerProcess)
_WORKER_NAME = "Dask Worker process"


@contextlib.contextmanager
def _sigint_blocked():
    """Block SIGINT in the calling thread only (threads and processes started inside inherit it)."""
    if not hasattr(signal, "pthread_sigmask"):  # Windows: no signal masks
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


class _Noted:
    """The SIGINT handler of :func:`sigint_deferred`: counts the signals, raises nothing."""

    def __init__(self):
        self.count = 0

    def __call__(self, signum, frame):
        self.count += 1

    def check(self):
        """Raise ``KeyboardInterrupt`` if a Ctrl-C has been noted."""
        if self.count:
            raise KeyboardInterrupt


@contextlib.contextmanager
def sigint_deferred():
    """Note a Ctrl-C arriving inside the block and raise ``KeyboardInterrupt`` at a point of the caller's choosing.

    Python raises ``KeyboardInterrupt`` wherever the main thread happens to be, and where it
    lands inside Dask it is lost or half-handled: in a ``__del__`` (``Exception ignored``; the
    study runs on), or in ``distributed.utils.sync`` before its future exists (a traceback
    logged by tornado). Inside this block a Ctrl-C is only counted; the interrupt is raised
    by ``check()`` of the object yielded, where the caller polls it, or at the end of the
    block. Nested blocks share the outer one's count. Only Python's own SIGINT handler is
    replaced, in the main thread; an ignored SIGINT or another handler is left as it is
    (``check()`` then never raises).

    Yields
    ------
    object with a ``check()`` method

    Examples
    --------
    >>> with sigint_deferred() as interrupt:
    ...     x = 1 + 1
    ...     interrupt.check()
    >>> x
    2
    """
    if threading.current_thread() is not threading.main_thread():
        yield _Noted()
        return
    current = signal.getsignal(signal.SIGINT)
    if isinstance(current, _Noted):  # inside another block: its count
        yield current
        return
    if current is not signal.default_int_handler:
        yield _Noted()
        return
    noted = _Noted()
    signal.signal(signal.SIGINT, noted)
    try:
        yield noted
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    noted.check()


@contextlib.contextmanager
def quiet_logs():
    """Hold back the messages of Dask (and of tornado and asyncio under it) inside the block."""
    loggers = [logging.getLogger(name) for name in _QUIET]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


class _EventLoop:
    """An asyncio event loop (with its tornado ``IOLoop``, as Dask wants) in a thread that blocks SIGINT."""

    def __init__(self):
        self._ready = threading.Event()
        self._grace = 5.0
        self._thread = threading.Thread(target=self._run, name="flutter.parallel event loop", daemon=True)
        with _sigint_blocked():
            self._thread.start()
        self._ready.wait()

    def _run(self):
        from tornado.ioloop import IOLoop

        loop = self.asyncio_loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)

        async def current():
            return IOLoop.current()

        self.ioloop = loop.run_until_complete(current())
        self._ready.set()
        try:
            loop.run_forever()
            # as asyncio.run ends: the tasks left are cancelled and given some time to end
            tasks = asyncio.all_tasks(loop)
            for task in tasks:
                task.cancel()
            if tasks:
                loop.run_until_complete(asyncio.wait(tasks, timeout=self._grace))
            loop.run_until_complete(loop.shutdown_asyncgens())
        finally:
            self.ioloop.close()

    def stop(self, grace=5.0, quiet=False):
        """Stop the loop: its tasks are cancelled and given ``grace`` seconds to end.

        ``quiet`` drops what those tasks report from now on (errors of a cancelled start-up,
        tasks destroyed while pending) instead of logging it.
        """
        self._grace = grace
        if quiet:
            self.asyncio_loop.set_exception_handler(lambda loop, context: None)
        with contextlib.suppress(RuntimeError):  # already closed
            self.asyncio_loop.call_soon_threadsafe(self.asyncio_loop.stop)
        self._thread.join(grace + 1.0)


class LocalStudyCluster:
    """A :class:`distributed.LocalCluster` of worker processes and its client, as a context manager.

    ``with LocalStudyCluster(n) as client:`` starts ``n`` single-threaded worker processes
    that do not receive the terminal's Ctrl-C. Leaving the block normally closes the cluster
    in Dask's orderly way; leaving it by an exception (``KeyboardInterrupt`` included) kills
    the worker processes at once (their running tasks are lost; the results already received
    are the caller's) and stops the cluster without a word from Dask.

    Parameters
    ----------
    n_workers : int
    """

    def __init__(self, n_workers):
        self.n_workers = n_workers
        self.cluster = self.client = self._loop = None
        self._known = set()

    def __enter__(self):
        from multiprocessing import resource_tracker

        from distributed import Client, LocalCluster

        try:
            resource_tracker.ensure_running()  # before the loop's thread: starting the tracker unblocks SIGINT
            self._known = {p.pid for p in multiprocessing.active_children()}
            self._loop = _EventLoop()
            log.info("starting a local Dask cluster of %d worker processes", self.n_workers)
            # no dashboard; the scheduler's HTTP server (health, metrics) on a free port, not on 8787
            # (taken when another cluster runs: Dask then warns on stderr)
            self.cluster = LocalCluster(n_workers=self.n_workers, threads_per_worker=1, processes=True,
                                        dashboard_address=None, scheduler_kwargs={"dashboard_address": ":0"},
                                        silence_logs=logging.WARNING, loop=self._loop.ioloop)
            self.client = Client(self.cluster, set_as_default=False)
        except BaseException:
            self._stop_now()
            raise
        return self.client

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            self._stop_now()
            return False
        try:  # the orderly way (a Ctrl-C meanwhile takes the quick one)
            self.client.close()
            self.cluster.close()
            self._loop.stop()
        except BaseException:
            self._stop_now()
            raise
        return False

    def _workers(self):
        """The live worker processes of this cluster (children of this process started since ``__enter__``)."""
        return [p for p in multiprocessing.active_children()
                if p.pid not in self._known and p.name.startswith(_WORKER_NAME)]

    def _kill_workers(self, timeout):
        """SIGKILL every worker process (nothing printed, nothing waited for) until none is left."""
        left, deadline = self._workers(), time.monotonic() + timeout
        while left and time.monotonic() < deadline:
            for proc in left:
                proc.kill()
            # dead once its sentinel is ready (Dask's thread watching each process reaps it)
            multiprocessing.connection.wait([p.sentinel for p in left], timeout=0.5)
            left = self._workers()
        return left

    def _stop_now(self):
        """Kill the workers, close the client and the cluster, stop the event loop; Dask's logs held back.

        When the cluster runs, the workers go first: they are killed before anything tells them
        to cancel their tasks (which they would log), and their nannies are told to close
        gracefully beforehand, so none restarts its worker. While the cluster starts (no
        cluster object yet, so no nannies to tell), the event loop is stopped first: no nanny
        can then start or restart a worker, and the workers already started are killed.
        """
        times, t0 = [], time.perf_counter()
        with sigint_deferred(), quiet_logs():
            if self.cluster is None and self._loop is not None:
                self._loop.stop(grace=1.0, quiet=True)
                times.append(("loop", time.perf_counter()))
            if self.cluster is not None:
                for nanny in list(self.cluster.workers.values()):
                    nanny.close_gracefully(reason="study interrupted")
            self._kill_workers(timeout=5)
            times.append(("workers", time.perf_counter()))
            for name, part in (("client", self.client), ("cluster", self.cluster)):
                if part is not None:
                    with contextlib.suppress(Exception):
                        part.close(timeout=1)
                    times.append((name, time.perf_counter()))
            if self.cluster is not None:
                self._loop.stop(grace=1.0, quiet=True)
                times.append(("loop", time.perf_counter()))
            left = self._kill_workers(timeout=3)  # any worker a nanny was starting meanwhile
        steps = ", ".join(f"{name} {t - prev:.2f} s" for (name, t), prev in zip(times, [t0] + [t for _, t in times]))
        log.info("local Dask cluster stopped in %.2f s (%s)%s", time.perf_counter() - t0, steps,
                 f"; {len(left)} worker processes still alive" if left else "")
