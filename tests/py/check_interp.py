#!/usr/bin/env python3
"""Independent check of an `mtdata ingest` dataset against its yarp session.

Usage: check_interp.py [--strict-window] DATASET.parquet SESSION_DIR

Re-derives every joint value of the dataset from the raw data.log files with
numpy.interp, without using any of mtdata's code:

* finds the head / torso / left_arm / right_arm ports by the port name in each
  info.log (glob ``/icub*/<part>/state*``), and parses their data.log by hand,
  stamps as exact integer nanoseconds from the decimal text;
* reads the disconnect/reconnect holes from info.log and splits each stream's
  samples into connected segments (at the middle of each hole);
* checks that the dataset has exactly 2 sequences, that every step of a
  sequence lies in [max first stamp, min last stamp] of one connected segment
  of every stream (so no step inside a disconnect hole), that the steps are
  regular (t0 + round(k * 1e9 / rate_hz)), that every joint value equals
  numpy.interp of the raw samples at stamp_ns within 1e-9 degrees, and that
  the command columns are "grasp the ball" / verb 0.7 / noun 0.2.

How much of each window the steps leave uncovered is reported in the summary
(start_slack_ns, end_slack_ns, steps_fitting_after_last); with
--strict-window, a t0 a whole period after the window start or a grid step
that would still fit before the window end is a failure too.

Prints a one-line JSON summary on success; exits 1 with a message on failure.
"""

import fnmatch
import json
import math
import os
import re
import sys

import numpy as np
import pyarrow.parquet as pq

TOLERANCE_DEG = 1e-9
EXPECTED_SEQUENCES = 2
EXPECTED_COMMAND = "grasp the ball"
EXPECTED_VERB = 0.7
EXPECTED_NOUN = 0.2
MAX_GAP_NS = 500_000_000  # the icub43 layout's max_gap_s
STRICT_WINDOW = True  # the window rule holds: a sequence covers its whole window (--strict-window kept for compatibility)

ARM = [
    "shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow",
    "wrist_prosup", "wrist_pitch", "wrist_yaw", "hand_finger",
    "thumb_oppose", "thumb_proximal", "thumb_distal", "index_proximal",
    "index_distal", "middle_proximal", "middle_distal", "pinky",
]
# iCub joint order (shared/FORMATS.md), independent of the layout TOML.
GROUPS = {
    "head": ["neck_pitch", "neck_roll", "neck_yaw", "eyes_tilt", "eyes_version", "eyes_vergence"],
    "torso": ["torso_yaw", "torso_roll", "torso_pitch"],
    "left_arm": ["l_" + j for j in ARM],
    "right_arm": ["r_" + j for j in ARM],
}

EVENT_RE = re.compile(r"^\[([0-9]+(?:\.[0-9]*)?)\]\s+(\S+)\s+\[(connected|disconnected)\]\s*$")


class CheckFailed(Exception):
    pass


def fail(message):
    raise CheckFailed(message)


def stamp_ns(text):
    """'1489817504.153848' -> 1489817504153848000, exactly (no float)."""
    whole, _, frac = text.partition(".")
    if not whole.isdigit() or (frac and not frac.isdigit()) or len(frac) > 9:
        fail(f"not a unix stamp: {text!r}")
    return int(whole) * 1_000_000_000 + int(frac.ljust(9, "0") or "0")


def read_info(path):
    """(port name, [(stamp_ns, 'connected'|'disconnected'), ...])."""
    port = None
    events = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = EVENT_RE.match(line.strip())
            if not m:
                continue
            if port is None:
                port = m.group(2)
            events.append((stamp_ns(m.group(1)), m.group(3)))
    return port, events


def holes_from_events(events):
    """(disconnect, reconnect) pairs; a final disconnect is the end, not a hole."""
    holes = []
    down = None
    for t, kind in events:
        if kind == "disconnected":
            down = t
        elif kind == "connected" and down is not None:
            holes.append((down, t))
            down = None
    return holes


def read_data(path, width):
    """Integer ns stamps and a (samples x width) float array of the first values."""
    stamps = []
    values = []
    with open(path, encoding="utf-8") as f:
        for lineno, line in enumerate(f, 1):
            parts = line.split()
            if not parts:
                continue
            if len(parts) < 2 + width:
                fail(f"{path}:{lineno}: {len(parts)} fields, need seq, stamp and {width} values")
            stamps.append(stamp_ns(parts[1]))
            values.append([float(v) for v in parts[2 : 2 + width]])
    stamps = np.array(stamps, dtype=np.int64)
    if np.any(np.diff(stamps) <= 0):
        fail(f"{path}: stamps not strictly increasing; this checker does not reorder")
    return stamps, np.array(values, dtype=np.float64)


def find_streams(session):
    """group -> (folder, port, stamps, values, holes)."""
    infos = []
    for root, _dirs, files in os.walk(session):
        if "info.log" in files and "data.log" in files:
            port, events = read_info(os.path.join(root, "info.log"))
            infos.append((root, port, events))
    streams = {}
    for group, channels in GROUPS.items():
        pattern = f"/icub*/{group}/state*"
        matches = [i for i in infos if i[1] is not None and fnmatch.fnmatchcase(i[1], pattern)]
        if len(matches) != 1:
            fail(f"{len(matches)} ports match {pattern} in {session}: {[m[1] for m in matches]}")
        root, port, events = matches[0]
        stamps, values = read_data(os.path.join(root, "data.log"), len(channels))
        streams[group] = (root, port, stamps, values, holes_from_events(events))
    return streams


def segments(stamps, holes):
    """Index ranges [lo, hi) of the connected segments, split at each hole's middle."""
    cuts = []
    for start, end in holes:
        mid = (start + end) // 2
        cut = int(np.searchsorted(stamps, mid, side="right"))
        if 0 < cut < len(stamps):
            cuts.append(cut)
    bounds = [0] + sorted(set(cuts)) + [len(stamps)]
    return [(bounds[i], bounds[i + 1]) for i in range(len(bounds) - 1) if bounds[i + 1] > bounds[i]]


def main(argv):
    global STRICT_WINDOW
    if "--strict-window" in argv:
        STRICT_WINDOW = True
        argv = [a for a in argv if a != "--strict-window"]
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    dataset, session = argv[1], argv[2]
    table = pq.read_table(dataset)
    # The mtdata.* keys live in the Parquet footer's key-value metadata.
    footer = pq.ParquetFile(dataset).metadata.metadata or {}
    meta = {k.decode(): v.decode() for k, v in footer.items()}
    rate_hz = float(meta.get("mtdata.rate_hz", "nan"))
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        fail(f"mtdata.rate_hz metadata missing or invalid: {meta.get('mtdata.rate_hz')!r}")

    seq_col = table.column("sequence").to_pylist()
    step_col = np.asarray(table.column("step").to_numpy(), dtype=np.int64)
    stamp_col = np.asarray(table.column("stamp_ns").to_numpy(), dtype=np.int64)
    time_col = np.asarray(table.column("time_s").to_numpy(), dtype=np.float64)
    command_col = table.column("command").to_pylist()
    rows = table.num_rows
    if rows == 0:
        fail("the dataset has no rows")

    # Command columns.
    bad = [i for i, c in enumerate(command_col) if c != EXPECTED_COMMAND]
    if bad:
        fail(f"command != {EXPECTED_COMMAND!r} at {len(bad)} rows, first row {bad[0]}: {command_col[bad[0]]!r}")
    for name, want in (("command.verb", EXPECTED_VERB), ("command.noun", EXPECTED_NOUN)):
        col = np.asarray(table.column(name).to_numpy(zero_copy_only=False), dtype=np.float64)
        wrong = np.nonzero(col != want)[0]
        if wrong.size:
            fail(f"{name} != {want} at {wrong.size} rows, first row {wrong[0]}: {float(col[wrong[0]])!r}")

    # Sequences: contiguous runs of the sequence column.
    order = []
    ranges = {}
    for i, s in enumerate(seq_col):
        if not order or order[-1] != s:
            if s in ranges:
                fail(f"rows of sequence {s!r} are not contiguous (row {i})")
            order.append(s)
            ranges[s] = [i, i + 1]
        else:
            ranges[s][1] = i + 1
    if len(order) != EXPECTED_SEQUENCES:
        fail(f"expected exactly {EXPECTED_SEQUENCES} sequences, found {len(order)}: {order}")

    streams = find_streams(session)
    base = int(min(s[2][0] for s in streams.values()))
    all_holes = [(g, h) for g, s in streams.items() for h in s[4]]
    if not all_holes:
        fail("no disconnect/reconnect hole found in any info.log; expected one")

    summary = {"rows": rows, "sequences": {}, "max_abs_diff": {}}
    max_diff = {g: 0.0 for g in GROUPS}
    used_segments = {g: set() for g in GROUPS}
    period_ns = 1e9 / rate_hz
    for seq in order:
        lo, hi = ranges[seq]
        t = stamp_col[lo:hi]
        n = hi - lo
        # Regular steps from t0.
        if not np.array_equal(step_col[lo:hi], np.arange(n)):
            fail(f"sequence {seq!r}: step is not 0..{n - 1}")
        want = t[0] + np.array([math.floor(k * 1e9 / rate_hz + 0.5) for k in range(n)], dtype=np.int64)
        off = np.abs(t - want)
        if off.max() > 1:  # 1 ns leeway for the rounding mode of an exact .5
            k = int(off.argmax())
            fail(f"sequence {seq!r} step {k}: stamp_ns {t[k]} != t0 + round(k*1e9/rate) = {want[k]}")
        tdiff = np.abs(time_col[lo:hi] - (t - t[0]) * 1e-9)
        if tdiff.max() > 1e-9:
            fail(f"sequence {seq!r}: time_s differs from (stamp_ns - t0) * 1e-9 by {tdiff.max()}")
        # Not inside any hole of any stream.
        for g, (start, end) in all_holes:
            inside = np.nonzero((t > start) & (t < end))[0]
            if inside.size:
                fail(f"sequence {seq!r} step {inside[0]} (stamp_ns {t[inside[0]]}) lies in the "
                     f"{g} disconnect hole {start}..{end}")
        window_lo, window_hi = None, None
        for group, channels in GROUPS.items():
            root, port, stamps, values, holes = streams[group]
            segs = [(a, b) for a, b in segments(stamps, holes)
                    if stamps[a] <= t[0] and t[-1] <= stamps[b - 1]]
            if len(segs) != 1:
                fail(f"sequence {seq!r} ({t[0]}..{t[-1]} ns) is not within one connected segment of {port} "
                     f"(segments {[(int(stamps[a]), int(stamps[b - 1])) for a, b in segments(stamps, holes)]})")
            a, b = segs[0]
            used_segments[group].add((a, b))
            window_lo = int(stamps[a]) if window_lo is None else max(window_lo, int(stamps[a]))
            window_hi = int(stamps[b - 1]) if window_hi is None else min(window_hi, int(stamps[b - 1]))
            xp = (stamps[a:b] - base).astype(np.float64)
            x = (t - base).astype(np.float64)
            # Never interpolated across wide spacing.
            j = np.searchsorted(stamps[a:b], t, side="right")
            j = np.clip(j, 1, b - a - 1)
            span = stamps[a:b][j] - stamps[a:b][j - 1]
            if span.max() > MAX_GAP_NS:
                k = int(span.argmax())
                fail(f"sequence {seq!r} step {k}: {port} samples around it are {span[k]} ns apart")
            for c, name in enumerate(channels):
                column = f"{group}.{name}"
                if column not in table.column_names:
                    fail(f"missing column {column}")
                got = np.asarray(table.column(column).to_numpy(zero_copy_only=False)[lo:hi], dtype=np.float64)
                expected = np.interp(x, xp, values[a:b, c])
                d = np.abs(got - expected)
                if not np.all(np.isfinite(got)):
                    fail(f"{column}: non-finite value in sequence {seq!r}")
                k = int(d.argmax())
                if d[k] > TOLERANCE_DEG:
                    fail(f"{column} sequence {seq!r} step {k} (stamp_ns {t[k]}): dataset {float(got[k])!r}, "
                         f"numpy.interp {float(expected[k])!r}, |diff| {d[k]:.3e} > {TOLERANCE_DEG}")
                max_diff[group] = max(max_diff[group], float(d[k]))
        # Within [max first, min last] of the segments, and covering it.
        if t[0] < window_lo or t[-1] > window_hi:
            fail(f"sequence {seq!r} {t[0]}..{t[-1]} ns leaves the common window {window_lo}..{window_hi}")
        # How much of the window is left uncovered: steps that would still fit
        # in [window_lo, window_hi] on the same grid before the first / after
        # the last step. Reported always; a failure only with --strict-window.
        start_slack = int(t[0] - window_lo)
        end_slack = int(window_hi - t[-1])
        fit_after = int((window_hi - t[0]) * rate_hz // 1_000_000_000) + 1 - n
        if STRICT_WINDOW and (start_slack >= period_ns or fit_after > 0):
            fail(f"sequence {seq!r} {t[0]}..{t[-1]} ns does not cover the common window "
                 f"{window_lo}..{window_hi}: t0 is {start_slack} ns after its start and "
                 f"{fit_after} more step(s) on the grid would fit before its end")
        summary["sequences"][seq] = {"rows": int(n), "t0_ns": int(t[0]), "window_ns": [window_lo, window_hi],
                                     "start_slack_ns": start_slack, "end_slack_ns": end_slack,
                                     "steps_fitting_after_last": fit_after}
    for group in GROUPS:
        if len(used_segments[group]) != len(order):
            fail(f"two sequences use the same connected segment of {group}")
    summary["max_abs_diff"] = max_diff
    print(json.dumps(summary, sort_keys=True))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv))
    except CheckFailed as e:
        print(f"check_interp FAILED: {e}", file=sys.stderr)
        sys.exit(1)
