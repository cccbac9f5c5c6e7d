"""A local Ray reads synthetic sessions; the union equals `mtdata ingest`, row for row."""

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import mtdata
from conftest import run_cli

ray = pytest.importorskip("ray", reason="install the test requirements (ray[data])")
import mtdata.ray  # noqa: E402


def plain(table: pa.Table) -> pa.Table:
    """String views as plain strings (pyarrow cannot sort views)."""
    fields = [
        pa.field(f.name, pa.string()) if pa.types.is_string_view(f.type) else f
        for f in table.schema
    ]
    return table.cast(pa.schema(fields))


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.mark.parametrize("per_task", [None, 1])
def test_ray_reads_every_session_like_the_cli(local_ray, synth_sessions, tmp_path, per_task):
    ds = mtdata.ray.read_sessions(synth_sessions, per_task=per_task)
    out = tmp_path / "ray"
    ds.write_parquet(str(out))
    cli = tmp_path / "cli.parquet"
    run_cli("ingest", *synth_sessions, "-o", cli)
    want = plain(pq.read_table(cli))
    # The union of Ray's files, read as one dataset, in the CLI's order.
    got = plain(pq.read_table(out)).cast(want.schema)
    key = [("sequence", "ascending"), ("step", "ascending")]
    assert got.num_rows == want.num_rows
    assert got.sort_by(key).equals(want.sort_by(key))
    assert len(set(want.column("sequence").to_pylist())) >= 24
    # mtdata reads Ray's folder as one dataset, with the footer kept.
    whole = mtdata.read_dataset(out)
    assert sorted(whole.sequences) == sorted(set(want.column("sequence").to_pylist()))
    assert whole.metadata["rate_hz"] == 10.0
    assert whole.metadata["command_columns"] == ["command.verb", "command.noun"]
    # Ray keeps one block's footer per file: the recordings are listed only
    # when every sequence's is.
    sources = whole.metadata.get("sources")
    assert sources is None or len(sources) == len(synth_sessions)
    again = tmp_path / "again.parquet"
    whole.write(again)
    assert plain(pq.read_table(again)).sort_by(key).equals(want.sort_by(key))
