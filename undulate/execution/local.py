"""Local worker processes that survive a worker dying.

`concurrent.futures.ProcessPoolExecutor` marks the whole pool broken when one worker dies, and
`multiprocessing.Pool` waits forever for the task of a dead worker. Drake can abort its process
on a failed internal assertion, so this pool keeps one pipe per worker and knows which shard
each worker holds: when a worker dies, the shard it was running is split into single trials
and run again, a single trial whose worker dies is recorded FAILED with the exit status, the
shard it had queued runs elsewhere, and a new worker takes its place.

Workers are started with the ``spawn`` method (no state inherited from the parent, safe with
threads and with Drake), ignore SIGINT (Ctrl-C reaches the parent, which stops them), and on
Linux die with the parent (``PR_SET_PDEATHSIG``), so killing a run leaves no orphans.
"""

from __future__ import annotations

import collections
import contextlib
import dataclasses
import multiprocessing
import os
import pickle
import signal
import sys
from collections.abc import Iterable, Iterator
from multiprocessing.connection import Connection, wait
from typing import Any

from undulate.execution.shards import ShardResult, ShardTask, failed_result, one_line, run_shard


class ExecutionError(RuntimeError):
    """The executor itself cannot work (workers that cannot start, no scheduler)."""


#: Shards queued on a worker beyond the one it runs, so it never waits for the parent.
_PREFETCH = 1
#: Worker deaths before start-up completes tolerated before giving up.
_STARTUP_DEATHS = 3
#: What a worker sends once it has started (so a death before it blames no shard).
_READY = "ready"


@dataclasses.dataclass(frozen=True)
class _Unloadable:
    """What a worker sends back for a shard it cannot unpickle (its backend is not importable)."""

    reason: str


def die_with_parent(parent_pid: int) -> None:
    """Ask Linux to SIGKILL this process when its parent dies (best effort elsewhere)."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before the request took effect
        os._exit(1)


def _worker_main(conn: Connection, parent_pid: int) -> None:
    """A worker: receive shards, run them, send results, until told to stop or orphaned."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent_pid)
    try:
        conn.send(_READY)
    except (BrokenPipeError, OSError):
        return
    while True:
        result: ShardResult | _Unloadable
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        except Exception as error:  # the shard arrived but cannot be unpickled here
            result = _Unloadable(one_line(error))
        else:
            if task is None:
                return
            result = run_shard(task)
        try:
            conn.send(result)
        except (BrokenPipeError, OSError):
            return


def death_reason(exitcode: int | None) -> str:
    """``worker died (...)`` from a process's exit code (negative: killed by that signal)."""
    if exitcode is None:
        return "worker died (exit status unknown)"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = str(-exitcode)
        return f"worker died (killed by signal {name})"
    return f"worker died (exit code {exitcode})"


#: Thread pools of numerical libraries, one thread each in a worker: a worker runs one trial
#: on one core, and N workers with N threads each would fight over the cores (Dask's nannies
#: set the same). A value the user exported is kept.
SINGLE_THREADED = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


@contextlib.contextmanager
def worker_environment() -> Iterator[None]:
    """`SINGLE_THREADED` in os.environ while a worker starts (spawn copies the environment)."""
    added = {key: value for key, value in SINGLE_THREADED.items() if key not in os.environ}
    os.environ.update(added)
    try:
        yield
    finally:
        for key in added:
            os.environ.pop(key, None)


class _Worker:
    def __init__(self, context: Any) -> None:
        self.conn, child = context.Pipe(duplex=True)
        self.process = context.Process(
            target=_worker_main, args=(child, os.getpid()), daemon=True, name="undulate-worker"
        )
        with worker_environment():
            self.process.start()
        child.close()
        self.queued: collections.deque[ShardTask] = collections.deque()  # [0] is running
        self.broken = False
        self.ready = False

    def give(self, task: ShardTask) -> bool:
        try:
            self.conn.send(task)
        except (BrokenPipeError, OSError):
            self.broken = True  # its sentinel will report the death
            return False
        except (pickle.PicklingError, TypeError, AttributeError) as error:
            raise ExecutionError(
                f"cannot send a shard to a worker process ({one_line(error)}); the backend class "
                "must be importable by its module path"
            ) from None
        self.queued.append(task)
        return True

    def stop(self, hurry: bool) -> None:
        if not hurry and not self.broken:
            try:
                self.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
            self.process.join(timeout=5.0)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(timeout=2.0)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
        self.conn.close()


def run_local(tasks: Iterable[ShardTask], workers: int) -> Iterator[ShardResult]:
    """Run shards on `workers` local processes; yield each result as it arrives.

    Closing the generator (or an exception such as KeyboardInterrupt inside it) stops the
    workers at once; the shards they were running are simply not reported.
    """
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    pending = collections.deque(tasks)
    if not pending:
        return
    context = multiprocessing.get_context("spawn")
    size = min(workers, len(pending))
    pool = [_Worker(context) for _ in range(size)]
    startup_deaths = 0
    finished = False
    try:
        while pending or any(w.queued for w in pool):
            _assign(pool, pending)
            by_conn = {w.conn: w for w in pool}
            by_sentinel = {w.process.sentinel: w for w in pool}
            dead: dict[_Worker, None] = {}
            for ready in wait([*by_conn, *by_sentinel]):
                worker = by_conn.get(ready)  # type: ignore[call-overload]
                if worker is None:
                    dead[by_sentinel[ready]] = None  # type: ignore[index]
                    continue
                try:
                    result = worker.conn.recv()
                except (EOFError, OSError):
                    dead[worker] = None
                    continue
                received = _received(worker, result)
                if received is not None:
                    yield received
            for worker in dead:
                started = worker.ready
                yield from _bury(worker, pool, pending)
                if not started:
                    startup_deaths += 1
                    if startup_deaths > _STARTUP_DEATHS:
                        raise ExecutionError(
                            "worker processes exit while starting "
                            f"({death_reason(worker.process.exitcode)}); a script that runs "
                            'undulate needs `if __name__ == "__main__":` around its work'
                        )
                if pending and len(pool) < size:
                    pool.append(_Worker(context))
        finished = True
    finally:
        for worker in pool:
            worker.stop(hurry=not finished)


def _assign(pool: list[_Worker], pending: collections.deque[ShardTask]) -> None:
    """Give every idle worker a shard, then queue one more each while work is plentiful."""
    for depth in range(1 + _PREFETCH):
        for worker in pool:
            if not pending:
                return
            if worker.broken or len(worker.queued) > depth:
                continue
            if depth > 0 and len(pending) <= len(pool):
                return  # the last shards go to idle workers only, for an even finish
            task = pending.popleft()
            if not worker.give(task):
                pending.appendleft(task)


def _received(worker: _Worker, message: Any) -> ShardResult | None:
    """The result a worker's message reports (None for its start-up message)."""
    if isinstance(message, str):
        worker.ready = True
        return None
    task = worker.queued.popleft()
    if isinstance(message, _Unloadable):
        return failed_result(task, f"worker cannot load the shard: {message.reason}")
    result: ShardResult = message
    return result


def _bury(
    worker: _Worker, pool: list[_Worker], pending: collections.deque[ShardTask]
) -> list[ShardResult]:
    """Account for a dead worker's shards; returns the results to report.

    Results it sent before dying count; the shard it was running (if it had started at all)
    is split or failed; the shards queued behind it go back to the pending queue.
    """
    results = []
    while worker.queued:
        try:
            if not worker.conn.poll():
                break
            message = worker.conn.recv()
        except (EOFError, OSError):
            break
        received = _received(worker, message)
        if received is not None:
            results.append(received)
    worker.process.join()
    reason = death_reason(worker.process.exitcode)
    culprit = worker.queued.popleft() if worker.queued and worker.ready else None
    pending.extendleft(reversed(worker.queued))  # queued behind the culprit, never started
    worker.queued.clear()
    worker.conn.close()
    pool.remove(worker)
    if culprit is not None:
        if len(culprit.trials) > 1:
            pending.extendleft(reversed(culprit.split()))
        else:
            results.append(failed_result(culprit, reason))
    return results
