#!/usr/bin/env python3
"""Check the schema of an `mtdata ingest` dataset made with the icub43 layout.

Usage: check_schema.py DATASET.parquet

Asserts, with pyarrow, the exact column names, order and types (sequence
Utf8, step UInt32, stamp_ns Int64, time_s Float64, command nullable Utf8, then
the 43 Float64 icub43 channels), both as Arrow types and as Parquet logical
types, the mtdata.* key-value metadata keys of the Parquet footer, and that
polars and pandas read the same number of rows.

Utf8 columns may come back from pyarrow as string, large_string or
string_view (polars writes an ARROW:schema with Utf8View); all are accepted
when the Parquet column is BYTE_ARRAY with the String logical type.
The mtdata.* keys are read from the Parquet footer (ParquetFile.metadata):
pyarrow does not copy them into read_schema().metadata for files written by
polars, whose embedded ARROW:schema carries no metadata of its own. Prints a one-line JSON
summary on success; exits 1 with a message on failure.
"""

import json
import sys

import pandas as pd
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq

ARM = [
    "shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow",
    "wrist_prosup", "wrist_pitch", "wrist_yaw", "hand_finger",
    "thumb_oppose", "thumb_proximal", "thumb_distal", "index_proximal",
    "index_distal", "middle_proximal", "middle_distal", "pinky",
]
CHANNELS = (
    ["command.verb", "command.noun"]
    + ["head." + j for j in ["neck_pitch", "neck_roll", "neck_yaw", "eyes_tilt", "eyes_version", "eyes_vergence"]]
    + ["torso." + j for j in ["torso_yaw", "torso_roll", "torso_pitch"]]
    + ["left_arm.l_" + j for j in ARM]
    + ["right_arm.r_" + j for j in ARM]
)
STRING = "string"
FIXED = [
    ("sequence", STRING),
    ("step", pa.uint32()),
    ("stamp_ns", pa.int64()),
    ("time_s", pa.float64()),
    ("command", STRING),
]
EXPECTED = FIXED + [(c, pa.float64()) for c in CHANNELS]
METADATA_KEYS = [
    "mtdata.version",
    "mtdata.layout",
    "mtdata.layout_name",
    "mtdata.rate_hz",
    "mtdata.encoder",
    "mtdata.vocab",
    "mtdata.vocab_source",
    "mtdata.sources",
]


class CheckFailed(Exception):
    pass


def fail(message):
    raise CheckFailed(message)


def type_ok(actual, want):
    if want == STRING:
        return pa.types.is_string(actual) or pa.types.is_large_string(actual) or pa.types.is_string_view(actual)
    return actual == want


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    path = argv[1]
    if len(CHANNELS) != 43 or len(EXPECTED) != 48:
        fail("internal: the expected icub43 column list is wrong")
    schema = pq.read_schema(path)
    names = schema.names
    want_names = [n for n, _ in EXPECTED]
    if names != want_names:
        missing = [n for n in want_names if n not in names]
        extra = [n for n in names if n not in want_names]
        first = next((i for i, (a, b) in enumerate(zip(names, want_names)) if a != b), min(len(names), len(want_names)))
        fail(f"columns differ: {len(names)} columns (want {len(want_names)}); first difference at index {first}; "
             f"missing {missing}; unexpected {extra}")
    for (name, want), field in zip(EXPECTED, schema):
        if not type_ok(field.type, want):
            fail(f"column {name}: type {field.type}, want {want}")
    if not schema.field("command").nullable:
        fail("column command must be nullable")

    parquet = pq.ParquetFile(path)
    for (name, want), i in zip(EXPECTED, range(len(EXPECTED))):
        column = parquet.schema.column(i)
        physical = column.physical_type
        logical = str(column.logical_type)
        if want == STRING:
            ok = physical == "BYTE_ARRAY" and logical == "String"
        elif want == pa.uint32():
            ok = physical == "INT32" and logical == "Int(bitWidth=32, isSigned=false)"
        elif want == pa.int64():
            ok = physical == "INT64" and logical in ("None", "Int(bitWidth=64, isSigned=true)")
        else:
            ok = physical == "DOUBLE" and logical == "None"
        if not ok:
            fail(f"column {name}: Parquet type {physical} / {logical}, want {want}")
    if parquet.schema.column(4).max_definition_level != 1:
        fail("column command must be optional (nullable) in the Parquet schema")

    meta = {k.decode(): v.decode() for k, v in (parquet.metadata.metadata or {}).items()}
    missing_keys = [k for k in METADATA_KEYS if k not in meta]
    if missing_keys:
        fail(f"metadata keys missing: {missing_keys} (present: {sorted(meta)})")
    if meta["mtdata.layout_name"] != "icub43":
        fail(f"mtdata.layout_name is {meta['mtdata.layout_name']!r}, want 'icub43'")
    try:
        json.loads(meta["mtdata.sources"])
    except ValueError as e:
        fail(f"mtdata.sources is not JSON: {e}")
    try:
        rate = float(meta["mtdata.rate_hz"])
    except ValueError:
        fail(f"mtdata.rate_hz is not a number: {meta['mtdata.rate_hz']!r}")

    table = pq.read_table(path)
    if table.schema.names != want_names:
        fail("read_table column names differ from read_schema")
    rows = table.num_rows
    for name, _ in FIXED[:4]:
        if table.column(name).null_count:
            fail(f"column {name} has {table.column(name).null_count} nulls")
    pl_frame = pl.read_parquet(path)
    pd_frame = pd.read_parquet(path)
    if pl_frame.height != rows:
        fail(f"polars reads {pl_frame.height} rows, pyarrow {rows}")
    if len(pd_frame) != rows:
        fail(f"pandas reads {len(pd_frame)} rows, pyarrow {rows}")
    if pl_frame.columns != want_names or list(pd_frame.columns) != want_names:
        fail("polars or pandas see different column names")
    print(json.dumps({"rows": rows, "columns": len(names), "rate_hz": rate,
                      "metadata_keys": sorted(meta), "polars_rows": pl_frame.height,
                      "pandas_rows": len(pd_frame)}, sort_keys=True))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except CheckFailed as e:
        print(f"check_schema FAILED: {e}", file=sys.stderr)
        sys.exit(1)
