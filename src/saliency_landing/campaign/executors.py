"""Where missions run: in this process, on a pool of spawned processes, or on Dask."""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import multiprocessing
import os
import re
import shutil
import signal
import socket
import sys
import tempfile
import threading
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, ThreadPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

from ..config import check
from ..errors import ConfigError, require
from ..search.patterns import STRATEGIES
from .seeds import MAX_MISSIONS, check_seed
from .task import MissionTask, execute

#: Seconds a Dask scheduler has to accept a connection and to answer.
CONNECT_TIMEOUT_S = 3.0
#: ``PR_SET_PDEATHSIG`` of Linux's prctl(2).
_PR_SET_PDEATHSIG = 1
#: glibc's mallopt(3) parameters, and the values a mission worker on Dask gets: blocks up to
#: 32 MiB (the most glibc allows) from the heap, and 128 MiB of freed heap kept.
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_MMAP_THRESHOLD_B, _TRIM_THRESHOLD_B = 32 << 20, 128 << 20
_malloc_tuned = False

_SCHEDULER_RE = re.compile(r"^tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.\-]+):(\d{1,5})$")


class MissionExecutor(Protocol):
    """Runs mission tasks; yields ``(task, line, timing)`` (see :func:`execute`) as each one
    finishes."""

    def run(self, tasks: Sequence[MissionTask]) -> Iterator[tuple[MissionTask, dict, dict]]: ...

    def close(self, abort: bool) -> None: ...


@contextlib.contextmanager
def _single_threaded_opencv() -> Iterator[None]:
    """One OpenCV thread per mission: missions run one per core."""
    import cv2

    previous = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        yield
    finally:
        cv2.setNumThreads(previous)


def _die_with_parent(parent_pid: int) -> None:
    """End this process when ``parent_pid`` dies, even by SIGKILL: the kernel's parent-death
    signal on Linux (``prctl(PR_SET_PDEATHSIG, SIGKILL)``), else a thread polling getppid."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0:
                if os.getppid() != parent_pid:  # it died before the signal was armed
                    os._exit(1)
                return
        except (OSError, AttributeError):
            pass

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def _init_pool_worker(parent_pid: int) -> None:
    """Pool worker set-up: SIGINT ignored (the parent ends the workers), death with the
    parent, one OpenCV thread."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(parent_pid)
    import cv2

    cv2.setNumThreads(1)


def keep_freed_memory() -> bool:
    """Let glibc's malloc reuse freed frame buffers in this process instead of mapping fresh
    pages for each (mallopt(3): ``M_MMAP_THRESHOLD`` 32 MiB, ``M_TRIM_THRESHOLD`` 128 MiB);
    True if it took effect. Dask's nanny starts its workers with ``MALLOC_TRIM_THRESHOLD_``
    set, which turns off glibc's adaptive mmap threshold: every array over 128 KiB (a
    640x480 frame is 900 KiB) was then mmapped and unmapped anew, about 600 000 page faults
    in a ``quick`` mission and a third more CPU time than in the process pool. Once per
    process; a no-op off glibc."""
    global _malloc_tuned
    if _malloc_tuned:
        return True
    if not sys.platform.startswith("linux"):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # not glibc (musl has no mallopt)
        return False
    ok = bool(mallopt(_M_MMAP_THRESHOLD, _MMAP_THRESHOLD_B))
    ok = bool(mallopt(_M_TRIM_THRESHOLD, _TRIM_THRESHOLD_B)) and ok
    _malloc_tuned = ok
    return ok


def _execute_on_dask_worker(task: MissionTask) -> tuple[dict[str, Any], dict[str, Any]]:
    """:func:`execute` with one OpenCV thread and freed memory reused, as a Dask task."""
    import cv2

    cv2.setNumThreads(1)
    keep_freed_memory()
    return execute(task)


class _SerialExecutor:
    """Missions one after another in this process."""

    def run(self, tasks):
        with _single_threaded_opencv():
            for task in tasks:
                line, timing = execute(task)
                yield task, line, timing

    def close(self, abort: bool) -> None:
        pass


class _PoolExecutor:
    """Missions on ``workers`` spawned processes, about two tasks a worker in flight."""

    def __init__(self, workers: int):
        self.workers = workers
        self._pool = ProcessPoolExecutor(
            max_workers=workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_init_pool_worker,
            initargs=(os.getpid(),),
        )

    def run(self, tasks):
        # Few tasks in flight: cancelling on Ctrl-C is then instant.
        pending: dict[Any, MissionTask] = {}
        queue = list(reversed(tasks))
        try:
            while queue or pending:
                while queue and len(pending) < 2 * self.workers:
                    task = queue.pop()
                    pending[self._pool.submit(execute, task)] = task
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    task = pending.pop(future)
                    try:
                        line, timing = future.result()
                    except BrokenProcessPool:
                        raise RuntimeError(
                            "a worker process died while running missions (out of memory, or a "
                            "crash in native code); finished missions are saved: run again to "
                            "resume, with --workers 1 to see which mission it is"
                        ) from None
                    yield task, line, timing
        finally:
            for future in pending:
                future.cancel()

    def close(self, abort: bool) -> None:
        if abort:
            # concurrent.futures offers no terminate() before Python 3.14.
            processes = list((getattr(self._pool, "_processes", None) or {}).values())
            self._pool.shutdown(wait=False, cancel_futures=True)
            for process in processes:
                process.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)


class _DaskExecutor:
    """Missions on a Dask cluster: a new ``LocalCluster`` (``"local"``) or one at an address."""

    def __init__(self, scheduler: str, workers: int):
        distributed = require("distributed", "dask")
        self._distributed = distributed
        self._cluster = None
        self._scratch: str | None = None
        if scheduler == "local":
            self._client = self._local_client(workers)
        else:
            probe_scheduler(scheduler)
            try:
                self._client = distributed.Client(
                    scheduler, timeout=f"{CONNECT_TIMEOUT_S:g}s", set_as_default=False
                )
            except (OSError, TimeoutError) as exc:
                raise ConfigError(f"scheduler = {scheduler!r}: cannot connect ({exc})") from None

    def _local_client(self, workers: int) -> Any:
        """A client of a new ``LocalCluster``: no dashboard, scratch space in a temporary folder."""
        import dask

        distributed = self._distributed
        self._scratch = tempfile.mkdtemp(prefix="saliency-landing-dask-")
        try:
            with dask.config.set({"temporary-directory": self._scratch}):
                self._cluster = distributed.LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                    # No dashboard; its health routes on any free port, not 8787.
                    scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
                    local_directory=self._scratch,
                )
            return distributed.Client(self._cluster, set_as_default=False)
        except BaseException:
            if self._cluster is not None:
                self._cluster.close()
            shutil.rmtree(self._scratch, ignore_errors=True)
            raise

    def run(self, tasks):
        futures = [self._client.submit(_execute_on_dask_worker, t, pure=False) for t in tasks]
        task_of = {f.key: t for f, t in zip(futures, tasks, strict=True)}
        try:
            for future in self._distributed.as_completed(futures, loop=self._client.loop):
                try:
                    line, timing = future.result()
                except Exception as exc:
                    raise RuntimeError(
                        f"the Dask cluster failed to run mission {task_of[future.key].index} "
                        f"({type(exc).__name__}: {exc}); finished missions are saved: run again "
                        "to resume"
                    ) from exc
                yield task_of[future.key], line, timing
        finally:
            self._client.cancel([f for f in futures if not f.done()])

    def close(self, abort: bool) -> None:
        try:
            self._client.close()
            if self._cluster is not None:
                self._cluster.close()
        finally:
            if self._scratch is not None:
                shutil.rmtree(self._scratch, ignore_errors=True)


def probe_scheduler(scheduler: str, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    """:class:`ConfigError` within about ``2 * timeout_s`` unless a Dask scheduler answers at
    ``tcp://HOST:PORT``: a TCP connection, then Dask's ``identity`` request."""
    host, port = scheduler_address(scheduler) or ("", 0)
    try:
        socket.create_connection((host.strip("[]"), port), timeout=timeout_s).close()
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ConfigError(f"scheduler = {scheduler!r}: cannot connect ({reason})") from None
    from distributed.comm import connect

    async def identity() -> Any:
        comm = await asyncio.wait_for(connect(scheduler, timeout=timeout_s), timeout_s + 1)
        try:
            await asyncio.wait_for(comm.write({"op": "identity"}), timeout_s)
            return await asyncio.wait_for(comm.read(), timeout_s)
        finally:
            comm.abort()

    with ThreadPoolExecutor(1) as pool:  # its own event loop, whatever runs here
        future = pool.submit(asyncio.run, identity())
        try:
            reply = future.result(timeout=3 * timeout_s)
        except Exception as exc:  # a silent or foreign service: timeout, bad frames, ...
            reply = exc
    if not (isinstance(reply, dict) and reply.get("type") == "Scheduler"):
        what = type(reply).__name__ if isinstance(reply, Exception) else "not a scheduler"
        raise ConfigError(
            f"scheduler = {scheduler!r}: a service listens there, but no Dask scheduler "
            f"answers ({what})"
        )


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def scheduler_address(scheduler: str) -> tuple[str, int] | None:
    """``(host, port)`` of a ``tcp://HOST:PORT`` Dask scheduler (an IPv6 host in brackets
    stays bracketed), ``None`` for ``"local"``; :class:`ConfigError` for anything else."""
    if scheduler == "local":
        return None
    match = _SCHEDULER_RE.match(scheduler) if isinstance(scheduler, str) else None
    check(
        match is not None and 1 <= int(match.group(2)) <= 65535,
        "scheduler",
        scheduler,
        "must be 'local' or tcp://HOST:PORT",
    )
    return match.group(1), int(match.group(2))


def check_options(
    *,
    missions: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    search: str | None = None,
    seed: int | None = None,
) -> None:
    """Validate campaign options, raising :class:`ConfigError` naming the bad value."""
    if missions is not None:
        check(isinstance(missions, int) and missions >= 1, "missions", missions, "must be >= 1")
        check(missions <= MAX_MISSIONS, "missions", missions, f"must be <= {MAX_MISSIONS}")
    if seed is not None:
        check_seed(seed)
    if workers is not None:
        check(isinstance(workers, int) and workers >= 1, "workers", workers, "must be >= 1")
    if scheduler is not None:
        scheduler_address(scheduler)
    if search is not None:
        check(
            search in STRATEGIES,
            "search",
            search,
            "must be one of " + ", ".join(repr(s) for s in STRATEGIES),
        )


@contextlib.contextmanager
def open_executor(workers: int | None = None, scheduler: str | None = None) -> Iterator[Any]:
    """An executor for mission tasks, closed (workers ended) on leaving the block.

    - ``scheduler=None``: ``workers == 1`` runs missions in this process; more use a pool of
      ``workers`` spawned processes (default: the cores available).
    - ``scheduler="local"``: a Dask ``LocalCluster`` of ``workers`` single-threaded worker
      processes, no dashboard, scratch space in a temporary folder removed afterwards.
    - ``scheduler="tcp://HOST:PORT"``: an existing Dask cluster (``workers`` is ignored); the
      workers need saliency-landing installed.
    """
    check_options(workers=workers, scheduler=scheduler)
    n = workers if workers is not None else default_workers()
    if scheduler is not None:
        executor: Any = _DaskExecutor(scheduler, n)
    elif n == 1:
        executor = _SerialExecutor()
    else:
        executor = _PoolExecutor(n)
    abort = True
    try:
        yield executor
        abort = False
    finally:
        executor.close(abort)


@contextlib.contextmanager
def executor_for(
    executor: MissionExecutor | None, workers: int | None, scheduler: str | None
) -> Iterator[Any]:
    """``executor`` itself (left open), or a new one from :func:`open_executor`."""
    if executor is not None:
        yield executor
    else:
        with open_executor(workers, scheduler) as ex:
            yield ex
