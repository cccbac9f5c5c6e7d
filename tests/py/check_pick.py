#!/usr/bin/env python3
"""Independent check of a picked (`align = "nearest"` or `"previous"`) group
of an `mtdata ingest` dataset against the raw yarp data.log it came from.

Usage: check_pick.py DATASET.parquet DATA_LOG GROUP POLICY TOLERANCE_S

For every step of every sequence it decides from the raw stamps which
sample is nearest the step (ties to the earlier) or the latest at or before
it, checks that sample is within the tolerance, and that the group's
columns hold that sample's first values exactly. No mtdata code is used.
"""
import sys
from decimal import Decimal

import pyarrow.parquet as pq


def stamp_ns(text):
    return int(Decimal(text) * 1_000_000_000)


def main(argv):
    if len(argv) != 6:
        sys.exit(__doc__)
    dataset, log, group, policy, tolerance_s = argv[1:]
    tolerance = stamp_ns(tolerance_s)
    samples = []
    with open(log) as f:
        for line in f:
            parts = line.split()
            if len(parts) >= 3:
                samples.append((stamp_ns(parts[1]), [float(v) for v in parts[2:]]))
    table = pq.read_table(dataset).to_pydict()
    columns = [c for c in table if c.startswith(group + ".")]
    if not columns:
        sys.exit(f"FAIL: no {group}.* columns")
    checked = 0
    largest = 0
    for row, step in enumerate(table["stamp_ns"]):
        if policy == "nearest":
            i = min(range(len(samples)), key=lambda i: abs(samples[i][0] - step))
        else:
            before = [i for i, s in enumerate(samples) if s[0] <= step]
            if not before:
                sys.exit(f"FAIL: step {step} has no sample at or before it, but is in the dataset")
            i = before[-1]
        if abs(samples[i][0] - step) > tolerance:
            sys.exit(f"FAIL: step {step}: its sample is {abs(samples[i][0] - step)} ns away, over the tolerance")
        want = samples[i][1][: len(columns)]
        got = [table[c][row] for c in columns]
        if got != want:
            sys.exit(f"FAIL: step {step} ({table['sequence'][row]}): {got}, want sample {i} {want}")
        checked += 1
        largest = max(largest, abs(samples[i][0] - step))
    print(f"ok: {checked} steps of {group} are the {policy} sample within {tolerance_s} s")
    print(f"largest_offset_ns={largest}")


if __name__ == "__main__":
    main(sys.argv)
