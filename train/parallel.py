"""Independent tasks on more than one process: local workers or a Ray cluster.

`run_tasks` maps a picklable function over tasks and yields ``(index, result)`` as each one
finishes: in the calling process (``workers=1``), in local worker processes (forkserver, as
the vector envs need: no GL state may cross a fork), or as Ray tasks (``ray="local"`` starts
a Ray runtime on this machine, on the loopback interface only; an address such as ``"auto"``
or ``"ray://head:10001"`` joins a cluster). A task whose worker dies (killed, out of memory,
its node lost) runs again on another worker and is reported through ``on_retry``; no task is
lost or counted twice. A task's own exception is raised as it is. Tasks carry everything they
depend on (an episode its seed), so results do not depend on which worker ran them. Whatever
ends the caller early, an error, a caller that stops reading, Ctrl-C or a SIGTERM to this
process, ends the running tasks too: no worker goes on with an unwanted task.

Ray is the optional ``ray`` extra (``pip install -e '.[ray]'``; ``make setup`` installs it).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from typing import Any, TypeVar

__all__ = ["MAX_ATTEMPTS", "WorkerLost", "init_ray", "run_tasks"]

T = TypeVar("T")
R = TypeVar("R")
# A task whose worker dies this many times is given up: something in the task kills them.
MAX_ATTEMPTS = 3
LOCAL_RAY = "local"
RetryHook = Callable[[list[int], str], None]


class WorkerLost(RuntimeError):
    """A task's worker died :data:`MAX_ATTEMPTS` times."""


def run_tasks(
    fn: Callable[[T], R],
    tasks: Sequence[T],
    *,
    workers: int = 1,
    ray: str | None = None,
    on_retry: RetryHook | None = None,
) -> Iterator[tuple[int, R]]:
    """Yield ``(i, fn(tasks[i]))`` for every task, in the order they finish.

    Args:
        fn: a module-level function (workers import it by name).
        tasks: picklable arguments, one call each.
        workers: local processes at once (1: in this process); with ``ray="local"``, the
            CPUs of the runtime started (default: this machine's).
        ray: None (local processes), ``"local"`` or a Ray cluster's address.
        on_retry: told ``(indices, why)`` whenever tasks run again after a worker died.

    Raises:
        ValueError: ``workers`` below 1.
        WorkerLost: a task's workers died :data:`MAX_ATTEMPTS` times.
    """
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    report = on_retry or (lambda indices, why: None)
    if ray is None and workers == 1:
        for i, task in enumerate(tasks):
            yield i, fn(task)
        return
    with _sigterm_raises():
        if ray is not None:
            yield from _on_ray(fn, tasks, ray, workers, report)
        else:
            yield from _on_processes(fn, tasks, workers, report)


@contextmanager
def _sigterm_raises() -> Iterator[None]:
    """Within, a SIGTERM to this process raises SystemExit (exit status 143) in its main
    thread, so that the cleanups run and stop the workers, instead of ending it at once."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def leave(signum: int, frame: object) -> None:
        sys.exit(128 + signum)

    previous = signal.signal(signal.SIGTERM, leave)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous if previous is not None else signal.SIG_DFL)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """End a pool's worker processes now, their running tasks with them (what Python 3.14's
    ``ProcessPoolExecutor.terminate_workers`` does)."""
    terminate = getattr(pool, "terminate_workers", None)
    if terminate is not None:
        terminate()
        return
    for process in list((pool._processes or {}).values()):
        process.terminate()


def _counted(attempts: dict[int, int], lost: list[int]) -> None:
    for i in lost:
        attempts[i] = attempts.get(i, 1) + 1
        if attempts[i] > MAX_ATTEMPTS:
            raise WorkerLost(f"task {i}: its worker died {MAX_ATTEMPTS} times")


def _on_processes(
    fn: Callable[[T], R], tasks: Sequence[T], workers: int, report: RetryHook
) -> Iterator[tuple[int, R]]:
    """Local worker processes; a pool a worker of which died is replaced and its unfinished
    tasks resubmitted (Python cannot say which task's worker it was)."""
    context = multiprocessing.get_context("forkserver")
    pending = dict(enumerate(tasks))
    attempts: dict[int, int] = {}
    while pending:
        pool = ProcessPoolExecutor(min(workers, len(pending)), mp_context=context)
        try:
            futures = {pool.submit(fn, task): i for i, task in pending.items()}
            running = set(futures)
            while running:
                done, running = wait(running, return_when=FIRST_COMPLETED)
                for future in done:
                    if isinstance(future.exception(), BrokenProcessPool):
                        continue
                    i = futures[future]
                    del pending[i]
                    yield i, future.result()
        except BaseException:  # an error, a caller that stops early, Ctrl-C or SIGTERM
            _stop_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        if pending:
            lost = sorted(pending)
            _counted(attempts, lost)
            report(lost, "a worker process died")


def init_ray(address: str, num_cpus: int | None = None) -> None:
    """Connect to Ray once: start a runtime on the loopback interface for ``"local"``, else
    join the cluster at ``address``.

    Raises:
        ImportError: Ray is not installed (the ``ray`` extra).
        ConnectionError: no cluster at ``address``.
    """
    if address == LOCAL_RAY:
        # Ray binds to loopback where it is not told to reach other machines (it reads the
        # switch once, at its import); its workers run at nice 15 unless told otherwise,
        # behind every other process of a shared machine: here they run like local workers.
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
        os.environ.setdefault("RAY_worker_niceness", "0")
    try:
        import ray
    except ImportError:
        raise ImportError(
            "--ray needs Ray: pip install -e '.[ray]' (make setup installs it)"
        ) from None
    if ray.is_initialized():
        return
    # The workers must find this package and pick the same GL backend as this process.
    env = {k: os.environ[k] for k in ("MUJOCO_GL", "PYOPENGL_PLATFORM") if k in os.environ}
    kwargs: dict[str, Any] = {
        "runtime_env": {"env_vars": env},
        "include_dashboard": False,
        "log_to_driver": False,
        "configure_logging": False,
    }
    if address == LOCAL_RAY:
        kwargs |= {"num_cpus": num_cpus or os.cpu_count(), "object_store_memory": 200 * 2**20}
        ray.init(**kwargs)
    else:
        try:
            ray.init(address=address, **kwargs)
        except ConnectionError as exc:
            raise ConnectionError(
                f"--ray {address}: no Ray cluster found there ({exc}); start one "
                "(`ray start --head`), or give --ray alone for a runtime on this machine"
            ) from None


def _on_ray(
    fn: Callable[[T], R], tasks: Sequence[T], address: str, workers: int, report: RetryHook
) -> Iterator[tuple[int, R]]:
    """One Ray task per task, retried by us (not by Ray) where its worker died, so that every
    retry is reported."""
    import ray
    from ray import exceptions

    init_ray(address, workers if workers > 1 else None)
    died = tuple(
        getattr(exceptions, name)
        for name in ("WorkerCrashedError", "OutOfMemoryError", "NodeDiedError", "ActorDiedError")
        if hasattr(exceptions, name)
    )
    remote = ray.remote(num_cpus=1, max_retries=0)(fn)
    refs = {remote.remote(task): i for i, task in enumerate(tasks)}
    attempts: dict[int, int] = {}
    try:
        while refs:
            done, _ = ray.wait(list(refs), num_returns=1)
            i = refs.pop(done[0])
            try:
                result = ray.get(done[0])
            except died as exc:
                _counted(attempts, [i])
                report([i], f"its Ray worker died ({type(exc).__name__})")
                refs[remote.remote(tasks[i])] = i
                continue
            yield i, result
    finally:  # on an error (or a caller that stops early) the others stop too
        for ref in refs:
            ray.cancel(ref)
