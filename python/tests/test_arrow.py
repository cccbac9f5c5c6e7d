"""The Arrow hand-off does not copy: every reader sees the table's own buffers."""

import duckdb
import polars as pl
import pyarrow as pa

import mtdata


def data_address(table: pa.Table, column: str) -> int:
    chunk = table.column(column).chunk(0)
    return chunk.buffers()[1].address


def test_pyarrow_and_polars_read_the_same_buffers(fixture_session):
    t = mtdata.ingest(fixture_session, command="grasp the ball")
    first, second = pa.table(t), pa.table(t)
    channels = [c for c in first.column_names if "." in c]
    assert len(channels) == 43
    for column in channels + ["stamp_ns", "time_s", "step"]:
        assert data_address(first, column) == data_address(second, column), column
    # polars imports the same stream; its Arrow view points at the same memory.
    frame = pl.DataFrame(t)
    back = frame.to_arrow()
    assert data_address(back, "head.neck_pitch") == data_address(first, "head.neck_pitch")
    assert frame.shape == (433, 48)


def test_duckdb_queries_the_table(fixture_session):
    t = mtdata.ingest(fixture_session, command="grasp the ball")
    rows = duckdb.sql("select sequence, count(*) from t group by sequence order by sequence").fetchall()
    assert rows == [("icubsim-csl-bgm-testss021#1", 39), ("icubsim-csl-bgm-testss021#2", 394)]
