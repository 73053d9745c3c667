"""A child process that runs shards for a Dask worker, so a crashing backend kills only the child.

When a Dask worker process dies, the scheduler blames every task the worker held, not only the
one that killed it, and restarts the worker. Running each shard in a child of the worker
instead keeps the Dask worker alive and the blame exact: the task notices its child's death,
splits the shard to find the trial that crashed, records that trial FAILED with the exit
status, and starts a new child. The child is a plain subprocess (``python -m
undulate.execution.sandbox``), because a Dask worker is a daemonic process and may not start
multiprocessing children; shards travel to it with cloudpickle over a socket pair.
"""

from __future__ import annotations

import collections
import os
import signal
import socket
import subprocess
import sys
import threading
from multiprocessing.connection import Connection

from undulate.execution.local import SINGLE_THREADED, death_reason, die_with_parent
from undulate.execution.shards import ShardResult, ShardTask, failed_result, one_line, run_shard

_READY = b"ready"


class Sandbox:
    """One child process at a time that runs shards for this thread."""

    def __init__(self) -> None:
        self._process: subprocess.Popen[bytes] | None = None
        self._conn: Connection | None = None

    def _start(self) -> Connection:
        import cloudpickle

        ours, theirs = socket.socketpair()
        try:
            self._process = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "undulate.execution.sandbox",
                    str(theirs.fileno()),
                    str(os.getpid()),
                ],
                pass_fds=(theirs.fileno(),),
                stdin=subprocess.DEVNULL,
                env={**SINGLE_THREADED, **os.environ},
            )
        finally:
            theirs.close()
        conn = Connection(ours.detach())
        conn.send_bytes(cloudpickle.dumps(list(sys.path)))  # import what this process imports
        if conn.recv_bytes() != _READY:
            raise RuntimeError("the shard sandbox did not start")
        self._conn = conn
        return conn

    def _buried(self) -> str:
        """Forget the dead child; the reason it died, from its exit status."""
        assert self._process is not None and self._conn is not None
        self._conn.close()
        reason = death_reason(self._process.wait())  # negative: the signal that killed it
        self._process = self._conn = None
        return reason

    def run(self, task: ShardTask) -> list[ShardResult]:
        """Run a shard in the child; a death splits the shard and fails only the crashing trial."""
        import cloudpickle

        results = []
        pending = collections.deque([task])
        while pending:
            current = pending.popleft()
            conn = self._conn or self._start()
            try:
                conn.send_bytes(cloudpickle.dumps(current))
                reply = cloudpickle.loads(conn.recv_bytes())
            except (EOFError, OSError):
                reason = self._buried()
                if len(current.trials) > 1:
                    pending.extendleft(reversed(current.split()))
                else:
                    results.append(failed_result(current, reason))
                continue
            if isinstance(reply, str):  # the child could not unpickle the shard
                results.append(failed_result(current, f"worker cannot load the shard: {reply}"))
            else:
                results.append(reply)
        return results


_SANDBOXES = threading.local()


def run_shard_in_sandbox(task: ShardTask) -> list[ShardResult]:
    """What a Dask task runs: the shard in this thread's sandbox child."""
    sandbox = getattr(_SANDBOXES, "sandbox", None)
    if sandbox is None:
        sandbox = _SANDBOXES.sandbox = Sandbox()
    return sandbox.run(task)


def _serve(fd: int, parent_pid: int) -> None:
    """The child: receive shards, run them, send the results back, until the socket closes."""
    import cloudpickle

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent_pid)
    conn = Connection(fd)
    sys.path[:] = cloudpickle.loads(conn.recv_bytes())
    conn.send_bytes(_READY)
    while True:
        try:
            message = conn.recv_bytes()
        except (EOFError, OSError):
            return
        try:
            task = cloudpickle.loads(message)
        except Exception as error:  # the backend's module is not importable here
            conn.send_bytes(cloudpickle.dumps(one_line(error)))
            continue
        conn.send_bytes(cloudpickle.dumps(run_shard(task)))


if __name__ == "__main__":
    _serve(int(sys.argv[1]), int(sys.argv[2]))
