"""Ray Data over mtdata: many recordings, one task each, on a laptop or a cluster.

    import ray, mtdata.ray
    ray.init()                      # or ray.init(address="ray://head:10001")
    ds = mtdata.ray.read_sessions(paths, command="grasp the ball")
    ds.write_parquet("out/")        # files mtdata.read_dataset, polars and DuckDB read

Each recording (a session folder or a ROS bag) is one block, read by
``mtdata.read_session``; a read task yields its recordings' blocks one at a
time, so memory is bounded by a recording, not by the collection. Rows are
in the dataset schema of ``mtdata ingest``. Recordings are grouped into
about four tasks per CPU (``per_task`` overrides it): a Ray task costs tens
of milliseconds, more than reading a short session.
"""

from __future__ import annotations

import math
import os
from typing import Any, Sequence

import pyarrow as pa
import ray.data
from ray.data.block import BlockMetadata
from ray.data.datasource import Datasource, ReadTask

from . import read_session

__all__ = ["SessionDatasource", "read_sessions"]


class SessionDatasource(Datasource):
    """Read tasks of ``per_task`` recordings; one block per recording."""

    def __init__(self, paths: Sequence[str | os.PathLike[str]], per_task: int = 1, **settings: Any):
        super().__init__()
        self._paths = [os.fspath(p) for p in paths]
        self._per_task = max(1, per_task)
        self._settings = settings

    def groups(self) -> list[list[str]]:
        n = self._per_task
        return [self._paths[i : i + n] for i in range(0, len(self._paths), n)]

    def estimate_inmemory_data_size(self) -> int | None:
        return None

    def get_read_tasks(self, parallelism: int, per_task_row_limit: int | None = None, data_context=None):
        settings = self._settings

        def task(paths: list[str]):
            def read():
                for path in paths:
                    yield pa.table(read_session(path, **settings))

            return read

        return [
            ReadTask(
                task(group),
                BlockMetadata(num_rows=None, size_bytes=None, input_files=group, exec_stats=None),
                per_task_row_limit=per_task_row_limit,
            )
            for group in self.groups()
        ]

    def get_name(self) -> str:
        return "MtdataSessions"


def read_sessions(
    paths: Sequence[str | os.PathLike[str]], *, per_task: int | None = None, **settings: Any
) -> "ray.data.Dataset":
    """Recordings to a Ray dataset: one block per recording.

    ``settings`` are ``mtdata.read_session``'s keywords (``command``,
    ``layout``, ``rate_hz``, ...). Sequence ids come from the recordings'
    names, so give the sessions distinct names, as for ``mtdata ingest``.
    ``per_task`` recordings share a read task; the default makes about four
    tasks per CPU of the cluster (``per_task=1``: a task per recording).
    """
    paths = list(paths)
    if not paths:
        raise ValueError("read_sessions needs at least one path")
    if per_task is None:
        cpus = int(ray.cluster_resources().get("CPU", 1)) if ray.is_initialized() else 1
        per_task = math.ceil(len(paths) / (4 * max(1, cpus)))
    source = SessionDatasource(paths, per_task=per_task, **settings)
    return ray.data.read_datasource(source, override_num_blocks=len(source.groups()))
