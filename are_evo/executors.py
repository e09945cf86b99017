"""Where evaluations run: one interface over :mod:`concurrent.futures`.

An :class:`Executor` submits a call and gives a :class:`~concurrent.futures.Future`,
waits for the first of several futures to finish, and reads a future's result, turning
the death of the worker that ran it into :class:`WorkerLost` (the evaluation is lost,
not failed: the driver runs it again). Implementations:

* :class:`SerialExecutor` (``serial``): in this process, one call at a time; with a
  seed, a run is exactly reproducible.
* :class:`ProcessExecutor` (``process``): a pool of worker processes, one per core by
  default; a worker that dies breaks the pool, which is replaced.
* :class:`RayExecutor` (``ray``): tasks on a Ray cluster, or on a local Ray it starts
  (the optional extra ``[ray]``); a Ray object reference gives a concurrent future.

:class:`Dispatcher` is the loop evolution and training share on top of an executor:
calls in flight under keys, results taken as they finish, lost workers retried;
:func:`signals_as_interrupts` lets SIGTERM and SIGHUP stop a driver as Ctrl-C does.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import threading
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from multiprocessing.connection import Connection
from typing import TYPE_CHECKING, Any, Generic, TypeVar

if TYPE_CHECKING:
    from _typeshed import SupportsRichComparison

_log = logging.getLogger(__name__)

__all__ = ["EXECUTORS", "EXECUTOR_TEXTS", "Dispatcher", "Executor", "ProcessExecutor",
           "RayExecutor", "SerialExecutor", "WorkerLost", "executor_name", "make_executor",
           "signals_as_interrupts"]

Key = TypeVar("Key", bound="SupportsRichComparison")

EXECUTORS = ("serial", "process", "ray")
"""The executors' names, for :func:`make_executor`."""
EXECUTOR_TEXTS = {"process": "a pool of worker processes", "serial": "in process",
                  "ray": "a Ray cluster (pip install 'are-toolkit[ray]')"}
"""What each executor of :data:`EXECUTORS` is, in a few words; ``process`` (the drivers'
default) first."""
MAX_WORKERS_PER_CORE = 4
"""Worker processes per core above which a process executor warns: each simulates on its
own, so more only shares the cores (and memory) among more processes."""


class WorkerLost(Exception):
    """The worker running a call died before it answered."""


class Executor(ABC):
    """Runs calls concurrently on ``workers`` workers.

    Use it as a context manager: leaving the block closes it, abandoning the calls in
    flight when the block ends with an exception (Ctrl-C included).
    """

    workers: int

    @abstractmethod
    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        """Start ``fn(*args, **kwargs)`` on a worker; its future."""

    def wait_first(self, futures: Iterable[Future]) -> set[Future]:
        """Block until at least one of ``futures`` is finished; the finished ones."""
        done, _ = wait(list(futures), return_when=FIRST_COMPLETED)
        return done

    def result(self, future: Future) -> Any:
        """A finished future's value.

        Raises:
            WorkerLost: the worker died while it ran the call.
            Exception: whatever the call raised.
        """
        return future.result()

    def close(self, *, abandon: bool = False) -> None:  # noqa: B027 (nothing to close here)
        """Release the workers.

        Args:
            abandon: stop at once, dropping the calls in flight (else wait for them).
        """

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, kind: type | None, *_: object) -> None:
        self.close(abandon=kind is not None)


class SerialExecutor(Executor):
    """Each call runs in this process, at once, when it is submitted."""

    workers = 1

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:  # the caller reads it from the future
            future.set_exception(exc)
        return future


def _start_worker(driver: Connection) -> None:
    """Set a worker process up: it leaves Ctrl-C (sent to the whole terminal's process
    group) to the driver, and ends when the driver's end of ``driver`` closes, however
    the driver ended (a pool's workers would otherwise wait for work forever after a
    kill -9 of the driver)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_with, args=(driver,), daemon=True).start()


def _exit_with(driver: Connection) -> None:
    try:
        driver.recv_bytes()  # nothing is ever sent: returns at the driver's end
    except (EOFError, OSError):
        pass
    os._exit(1)


class ProcessExecutor(Executor):
    """A pool of worker processes, replaced when one dies.

    Workers are forked from a clean server process that has imported the evaluation
    code once (``forkserver``), so a new pool starts in a fraction of a second and shares
    nothing with the driver (its database connection, its threads).

    Args:
        workers: the number of processes (default: one per core; more than
            :data:`MAX_WORKERS_PER_CORE` per core is logged as a warning).

    Raises:
        ValueError: fewer than one worker.
    """

    def __init__(self, workers: int | None = None) -> None:
        cores = os.cpu_count() or 1
        self.workers = cores if workers is None else workers
        if self.workers < 1:
            raise ValueError(f"workers must be at least 1, got {self.workers}")
        if self.workers > MAX_WORKERS_PER_CORE * cores:
            _log.warning("%d worker processes on %d cores: more than %d per core only "
                         "shares the cores among more processes", self.workers, cores,
                         MAX_WORKERS_PER_CORE)
        self._pool: ProcessPoolExecutor | None = None
        self._lifeline: Connection | None = None  # the driver's end; workers hold the other
        self._owner: dict[Future, ProcessPoolExecutor] = {}

    def _current(self) -> ProcessPoolExecutor:
        if self._pool is None:
            context = multiprocessing.get_context("forkserver")
            context.set_forkserver_preload(["are_evo.evolution._evaluation"])
            workers_end, self._lifeline = context.Pipe(duplex=False)
            self._pool = ProcessPoolExecutor(self.workers, mp_context=context,
                                             initializer=_start_worker,
                                             initargs=(workers_end,))
        return self._pool

    def _drop(self, *, wait: bool) -> None:
        """Shut the current pool down and cut its workers' lifeline."""
        if self._pool is not None:
            self._pool.shutdown(wait=wait, cancel_futures=True)
        if self._lifeline is not None:
            self._lifeline.close()
        self._pool = self._lifeline = None

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        pool = self._current()
        try:
            future = pool.submit(fn, *args, **kwargs)
        except BrokenProcessPool:  # it broke before any of its lost results was read
            self._drop(wait=False)
            pool = self._current()
            future = pool.submit(fn, *args, **kwargs)
        self._owner[future] = pool
        return future

    def result(self, future: Future) -> Any:
        pool = self._owner.pop(future, None)
        try:
            return future.result()
        except BrokenProcessPool as exc:
            if pool is not None and pool is self._pool:  # the first loss from this pool
                self._drop(wait=False)
            raise WorkerLost(f"a worker process died ({exc})") from None

    def pids(self) -> list[int]:
        """The process ids of the current pool's workers (started as calls come)."""
        processes = getattr(self._pool, "_processes", None) or {}
        return sorted(processes)

    def close(self, *, abandon: bool = False) -> None:
        if self._pool is None:
            return
        # Python 3.11 has no ProcessPoolExecutor.terminate_workers(): stop them by hand
        processes = list((getattr(self._pool, "_processes", None) or {}).values())
        self._drop(wait=not abandon)
        if abandon:
            for process in processes:
                process.terminate()
            for process in processes:
                process.join()
        self._owner.clear()


def _call(fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Any:
    """What a Ray task runs: any picklable function by reference, with its arguments."""
    return fn(*args, **kwargs)


class RayExecutor(Executor):
    """Tasks on Ray, one CPU each; Ray does not retry them (the driver does).

    Args:
        workers: evaluations in flight at once (default: the cluster's CPUs); for a
            local Ray started here, also its CPU count.
        address: the cluster to join (``ray.init(address=...)``, e.g. ``auto`` or
            ``HOST:6379``); None: start a new local Ray, shut down again by :meth:`close`.

    Raises:
        ValueError: Ray is not installed, or fewer than one worker.
    """

    def __init__(self, workers: int | None = None, address: str | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ValueError("the ray executor needs Ray: pip install "
                             "'are-toolkit[ray]'") from None
        if workers is not None and workers < 1:
            raise ValueError(f"workers must be at least 1, got {workers}")
        self._ray = ray
        self._own = not ray.is_initialized()
        if self._own:
            local = address is None
            ray.init(address="local" if local else address,
                     num_cpus=workers if local else None, include_dashboard=False,
                     log_to_driver=False, configure_logging=False)
        self.workers = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._task = ray.remote(num_cpus=1, max_retries=0)(_call)
        self._refs: dict[Future, Any] = {}
        exceptions = ray.exceptions
        self._lost = (exceptions.WorkerCrashedError, exceptions.NodeDiedError,
                      exceptions.LocalRayletDiedError, exceptions.ObjectLostError)

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        ref = self._task.remote(fn, *args, **kwargs)
        future = ref.future()
        self._refs[future] = ref
        return future

    def result(self, future: Future) -> Any:
        self._refs.pop(future, None)
        try:
            return future.result()
        except self._lost as exc:
            raise WorkerLost(f"a Ray worker died ({type(exc).__name__})") from None

    def close(self, *, abandon: bool = False) -> None:
        if abandon:
            for ref in self._refs.values():
                self._ray.cancel(ref, force=True)
        self._refs.clear()
        if self._own and self._ray.is_initialized():
            self._ray.shutdown()


def executor_name(executor: Executor) -> str:
    """The name :func:`make_executor` knows an executor by (else its class name)."""
    names = {SerialExecutor: "serial", ProcessExecutor: "process", RayExecutor: "ray"}
    return names.get(type(executor), type(executor).__name__)


def make_executor(name: str, workers: int | None = None, address: str | None = None
                  ) -> Executor:
    """An executor by name.

    Args:
        name: ``serial``, ``process`` or ``ray``.
        workers: worker count (``process``: default one per core; ``ray``: default the
            cluster's CPUs; ignored by ``serial``).
        address: the Ray cluster to join (``ray`` only; default: start a local Ray).

    Raises:
        ValueError: an unknown name, a bad worker count, an address for another
            executor, or Ray not installed.
    """
    if address is not None and name != "ray":
        raise ValueError(f"an address is for the ray executor, not {name!r}")
    if name == "serial":
        return SerialExecutor()
    if name == "process":
        return ProcessExecutor(workers)
    if name == "ray":
        return RayExecutor(workers, address)
    raise ValueError(f"unknown executor {name!r}; expected one of {', '.join(EXECUTORS)}")


@contextlib.contextmanager
def signals_as_interrupts(received: list[int]) -> Iterator[None]:
    """While the block runs, SIGTERM and SIGHUP take Ctrl-C's path: a
    ``KeyboardInterrupt``, so that a driver stops as after Ctrl-C (what it finished is
    saved, and it says so); the previous handlers come back after the block. Off the
    main thread (where Python takes no signal handler) the block runs as it is.

    Args:
        received: each signal taken is appended to it (a command's exit status then
            says which: 128 + the signal).
    """
    def interrupt(signum: int, _frame: object) -> None:
        received.append(signum)
        raise KeyboardInterrupt

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, interrupt) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def opened_executor(executor: Executor | str, workers: int | None = None,
                    address: str | None = None) -> contextlib.AbstractContextManager[Executor]:
    """What a driver evaluates on: ``executor`` itself, left open on exit, or for a name
    :func:`make_executor`'s (with ``workers`` and ``address``), closed on exit.

    Raises:
        ValueError: what :func:`make_executor` refuses.
    """
    if isinstance(executor, Executor):
        return contextlib.nullcontext(executor)
    return make_executor(executor, workers, address)


class Dispatcher(Generic[Key]):
    """Calls in flight on an executor, each under a key; the shared loop of evolution
    (:func:`are_evo.evolution._run.drive`) and training (:func:`are_evo.downstream.train`).

    :meth:`finished` waits for the first calls to finish and gives their results. A call
    whose worker died is submitted again, up to ``max_attempts`` times in all; after
    that, or when the call raised, its result is ``failed(error)``: one evaluation
    fails, the run goes on.

    Args:
        executor: where the calls run.
        failed: the result to record for a call that never answered, from the error text.
        max_attempts: submissions of one call lost to dead workers before it fails.
    """

    def __init__(self, executor: Executor, failed: Callable[[str], Any], *,
                 max_attempts: int = 3) -> None:
        if max_attempts < 1:
            raise ValueError(f"max_attempts must be at least 1, got {max_attempts}")
        self.executor = executor
        self._failed, self._max_attempts = failed, max_attempts
        self._running: dict[Future, tuple[Key, Callable[[], Future], int]] = {}

    def __len__(self) -> int:
        return len(self._running)

    @property
    def idle(self) -> int:
        """Workers without a call in flight."""
        return max(0, self.executor.workers - len(self._running))

    def submit(self, key: Key, fn: Callable[..., Any], /, *args: Any,
               **kwargs: Any) -> None:
        """Start ``fn(*args, **kwargs)`` under ``key`` (keys must be unique and sortable)."""
        self._start(key, lambda: self.executor.submit(fn, *args, **kwargs), 1)

    def _start(self, key: Key, start: Callable[[], Future], attempt: int) -> None:
        self._running[start()] = (key, start, attempt)

    def finished(self) -> list[tuple[Key, Any]]:
        """Wait until at least one call has an answer; (key, result) of the calls that
        finished, in key order (a resubmitted call gives nothing until it answers).

        Raises:
            RuntimeError: nothing is in flight.
        """
        if not self._running:
            raise RuntimeError("no call in flight: submit one before waiting")
        done: list[tuple[Key, Any]] = []
        while not done and self._running:
            ready = self.executor.wait_first(self._running)
            for future in sorted(ready, key=lambda f: self._running[f][0]):
                key, start, attempt = self._running.pop(future)
                try:
                    result = self.executor.result(future)
                except WorkerLost as exc:
                    if attempt < self._max_attempts:
                        _log.info("call %s: %s; submitted again", key, exc)
                        self._start(key, start, attempt + 1)
                        continue
                    result = self._failed(f"its worker died {attempt} times ({exc})")
                    _log.info("call %s failed: its worker died %d times", key, attempt)
                except Exception as exc:  # a call that raised: this one failed
                    result = self._failed(f"{type(exc).__name__}: {exc}")
                    _log.info("call %s failed: %s: %s", key, type(exc).__name__, exc)
                done.append((key, result))
        return done
