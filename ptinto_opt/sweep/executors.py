"""Where a sweep's rows run: a local process pool (``--jobs``) or a Dask distributed
cluster (``--scheduler``). Both run the same function on the same tasks and hand back
``(task, row)`` as rows finish; whatever a task raises, or a worker that dies under it,
becomes an ``error`` row. Neither leaves a process or a connection behind: leaving the
``with`` block (at the end, on an error, on Ctrl-C) stops the pool or closes the client.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from ptinto_opt.errors import SweepError
from ptinto_opt.sweep.row import error_row
from ptinto_opt.sweep.tasks import Task

MAX_JOBS = 1024  # local worker processes
SCHEDULER_TIMEOUT_S = 30.0  # [s] a scheduler that does not answer within it is an error
DIED = "the worker process running it died (killed, out of memory or a crash)"
RunFn = Callable[[Task], dict]


PARENT_POLL_S = 0.5  # [s] how often a worker looks whether the sweep is still there


def _start_worker(parent: int) -> None:
    """Set up a worker of the sweep whose process id is ``parent``.

    Workers leave Ctrl-C to the sweep, which stops them. A sweep killed outright (SIGKILL)
    cannot stop them, and an idle worker waits for tasks on a pipe it holds both ends of,
    so each one watches its parent and exits when it is gone; then the resource tracker,
    whose pipe only the sweep and its workers hold, ends too.

    Args:
        parent: the process id of the sweep (passed in, so that a sweep that died before
            this ran is noticed too).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_without_parent, args=(parent,), daemon=True,
                     name="ptinto-parent-watch").start()


def _exit_without_parent(parent: int) -> None:
    """Exit this process at once (whatever its main thread is doing) when its parent is no
    longer ``parent``: an orphan is adopted by another process."""
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


class LocalPool:
    """``jobs`` worker processes (spawned: each starts clean and builds the optimiser's
    problems before its first optimised run).

    At most ``jobs`` tasks are given out at once, so when a worker dies the tasks it may
    have been running are known; those are then run one at a time in a fresh process, and
    the one whose process dies again is an ``error`` row.
    """

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs
        self._pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> LocalPool:
        return self

    def __exit__(self, kind, exc, tb) -> None:
        self._stop(abort=kind is not None)

    def _start(self, workers: int) -> ProcessPoolExecutor:
        self._stop(abort=False)
        self._pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                         initializer=_start_worker,
                                         initargs=(os.getpid(),))
        return self._pool

    def _stop(self, abort: bool) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if abort:  # running tasks may take minutes: end their processes
            procs = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                proc.terminate()
            for proc in procs:
                proc.join()
        else:
            pool.shutdown(wait=True)

    def run(self, fn: RunFn, tasks: Sequence[Task]) -> Iterator[tuple[Task, dict]]:
        pending: deque[Task] = deque(tasks)
        while pending:
            suspects = yield from self._batch(fn, pending, self.jobs)
            if suspects:
                yield from self._isolate(fn, suspects)

    def _batch(self, fn: RunFn, pending: deque[Task], jobs: int):
        """Run ``pending`` (consumed) with ``jobs`` processes until done or a worker dies;
        the tasks given out when it died (the rest stays in ``pending``)."""
        jobs = min(jobs, len(pending))
        pool = self._start(jobs)
        running: dict[Future, Task] = {}
        while pending or running:
            while pending and len(running) < jobs:
                task = pending.popleft()
                running[pool.submit(fn, task)] = task
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            lost = []
            for fut in done:
                task = running.pop(fut)
                exc = fut.exception()
                if isinstance(exc, BrokenProcessPool):
                    lost.append(task)
                else:
                    yield task, (fut.result() if exc is None else error_row(task, exc))
            if lost:  # every task still given out failed with it
                self._stop(abort=True)
                return lost + list(running.values())
        return []

    def _isolate(self, fn: RunFn, suspects: list[Task]):
        """Each suspect alone in a fresh process: one that dies again is an error row."""
        for task in suspects:
            again = yield from self._batch(fn, deque([task]), 1)
            if again:
                yield task, error_row(task, DIED)


def _quiet_distributed() -> dict[str, int]:
    """Silence Dask's loggers (their lines on a lost connection, tracebacks included, would
    break the one-line rule; the sweep says what happened); their levels before."""
    names = ["distributed", *(n for n in logging.root.manager.loggerDict
                              if n.startswith("distributed."))]
    levels = {n: logging.getLogger(n).level for n in names}
    for n in names:
        logging.getLogger(n).setLevel(logging.CRITICAL + 1)
    return levels


class DaskCluster:
    """A client of the Dask scheduler at ``address`` (``dask scheduler`` on a machine,
    ``dask worker`` on others, or a :class:`distributed.LocalCluster`)."""

    def __init__(self, address: str, timeout_s: float = SCHEDULER_TIMEOUT_S) -> None:
        from distributed import Client  # deferred: dask

        self._levels = _quiet_distributed()
        try:
            _handshake(address, timeout_s)
            self.client = Client(address, timeout=timeout_s, set_as_default=False)
        except SweepError:
            self._restore_logging()
            raise
        except (OSError, ValueError, TypeError) as exc:  # TimeoutError is an OSError
            self._restore_logging()
            raise SweepError(f"--scheduler {address}: {_first_line(exc)}") from None
        except BaseException:
            self._restore_logging()
            raise
        self.address = address
        self._futures: list = []

    @property
    def workers(self) -> int:
        """Worker threads the scheduler has now."""
        info = self.client.scheduler_info()
        return sum(w.get("nthreads", 1) for w in info.get("workers", {}).values())

    def __enter__(self) -> DaskCluster:
        return self

    def __exit__(self, kind, exc, tb) -> None:
        try:
            if self._futures:
                self.client.cancel(self._futures)
        finally:
            try:
                self.client.close()
            finally:
                self._restore_logging()

    def _restore_logging(self) -> None:
        for name, level in self._levels.items():
            logging.getLogger(name).setLevel(level)

    def run(self, fn: RunFn, tasks: Sequence[Task]) -> Iterator[tuple[Task, dict]]:
        from distributed import as_completed  # deferred: dask

        if not tasks:
            return
        keys = [f"ptinto-sweep-{k}-{t.method}-{t.value}-{t.seed}" for k, t in enumerate(tasks)]
        keys = [f"{key}-{self.client.id}" for key in keys]
        self._futures = self.client.map(fn, list(tasks), key=keys, pure=False)
        by_key = {f.key: t for f, t in zip(self._futures, tasks, strict=True)}
        for fut in as_completed(self._futures, loop=self.client.loop):
            task = by_key[fut.key]
            if fut.status == "cancelled":
                raise SweepError(f"--scheduler {self.address}: the run of {task.method} on "
                                 f"{task.terrain_spec} was cancelled (scheduler lost?); "
                                 "rerun the sweep to resume it")
            try:
                row = fut.result()
            except Exception as exc:  # raised outside run_task: a worker that died, ...
                row = error_row(task, exc)
            fut.release()
            yield task, row


def _handshake(address: str, timeout_s: float) -> None:
    """Raise :class:`SweepError` unless a Dask scheduler at ``address`` completes the comm
    handshake within ``timeout_s``. Distributed's own connect sets no deadline on the
    handshake, so an endpoint that accepts connections but is no scheduler (the dashboard's
    HTTP port, say) would hang the client; garbage from one is an error too."""
    import asyncio

    from distributed.comm import connect  # deferred: dask

    async def shake() -> None:
        comm = await asyncio.wait_for(connect(address, timeout=timeout_s), timeout_s)
        await comm.close()

    try:
        asyncio.run(shake())
    except asyncio.TimeoutError:
        raise SweepError(f"--scheduler {address}: no Dask scheduler answered within "
                         f"{timeout_s:g} s") from None
    except (OSError, ValueError, TypeError) as exc:  # not an address, refused, closed
        raise SweepError(f"--scheduler {address}: {_first_line(exc)}") from None
    except Exception as exc:  # an answer that is no handshake
        raise SweepError(f"--scheduler {address}: what answered is no Dask scheduler "
                         f"({type(exc).__name__} reading its handshake)") from None


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return text.splitlines()[0]


def default_jobs() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def executor(jobs: int | None = None, scheduler: str | None = None,
             timeout_s: float = SCHEDULER_TIMEOUT_S) -> LocalPool | DaskCluster:
    """A local pool of ``jobs`` processes (default: :func:`default_jobs`), or a client of
    the Dask scheduler at ``scheduler``; not both."""
    if scheduler is not None:
        if jobs is not None:
            raise SweepError("give --jobs (a local pool) or --scheduler (a Dask cluster), "
                             "not both")
        if not timeout_s > 0:
            raise SweepError(f"--scheduler-timeout-s must be positive, got {timeout_s}")
        return DaskCluster(scheduler, timeout_s)
    jobs = default_jobs() if jobs is None else jobs
    if not 1 <= jobs <= MAX_JOBS:
        raise SweepError(f"--jobs must be from 1 to {MAX_JOBS}, got {jobs}")
    return LocalPool(jobs)
