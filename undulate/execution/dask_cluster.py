"""Dask distributed: the same shards, run by the workers of a Dask cluster.

With a scheduler address the shards go to that cluster (SLURM through dask-jobqueue, or any
machines running ``dask scheduler`` / ``dask worker``: docs/scaling.md). Without one, a
`distributed.LocalCluster` of single-threaded worker processes is started on 127.0.0.1 and
stopped at the end. Workers need undulate (and the backend's module) importable. Results
come back as encoded shard files, so nothing else has to be shared between machines.

A worker that dies running a shard is Dask's to notice: the scheduler retries the task
elsewhere and, after ``distributed.scheduler.allowed-failures`` deaths, reports it as
`KilledWorker`; that shard is then split into single trials, and a single trial that still
kills its workers is recorded FAILED.
"""

from __future__ import annotations

import uuid
from collections.abc import Iterable, Iterator
from typing import Any

from undulate.execution.local import ExecutionError
from undulate.execution.shards import ShardResult, ShardTask, failed_result, one_line, run_shard

#: Worker deaths a shard may cause on a LocalCluster before it counts as the killer (Dask's
#: default of 3 would rerun a shard that aborts Drake four times before splitting it).
LOCAL_ALLOWED_FAILURES = 1


def _client(scheduler: str | None, workers: int) -> tuple[Any, Any]:
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="30s"), None
        except OSError as error:
            raise ExecutionError(
                f"cannot reach the Dask scheduler at {scheduler}: {error}"
            ) from None
    with dask.config.set({"distributed.scheduler.allowed-failures": LOCAL_ALLOWED_FAILURES}):
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        )
    return Client(cluster), cluster


def run_dask(
    tasks: Iterable[ShardTask], workers: int, scheduler: str | None
) -> Iterator[ShardResult]:
    """Run shards on a Dask cluster; yield each result as it arrives."""
    tasks = list(tasks)
    if not tasks:
        return
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    client, cluster = _client(scheduler, workers)
    run_id = uuid.uuid4().hex[:8]
    futures: dict[Any, ShardTask] = {}

    def submit(task: ShardTask) -> Any:
        future = client.submit(run_shard, task, key=f"undulate-{run_id}-{task.key}", pure=False)
        futures[future] = task
        return future

    try:
        stream = as_completed([submit(task) for task in tasks])
        for future in stream:
            task = futures.pop(future)
            try:
                result = future.result()
            except KilledWorker:
                if len(task.trials) > 1:
                    for single in task.split():
                        stream.add(submit(single))
                    continue
                result = failed_result(task, "worker died (Dask reported KilledWorker)")
            except Exception as error:  # the task could not run at all (unpicklable, import)
                result = failed_result(task, one_line(error))
            future.release()
            yield result
    finally:
        for future in futures:
            future.cancel()
        client.close()
        if cluster is not None:
            cluster.close()
