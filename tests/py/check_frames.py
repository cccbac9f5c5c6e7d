#!/usr/bin/env python3
"""Independent check of an image group of an `mtdata ingest` dataset
against the recording it came from: for every step it decides from the raw
stamps which frame is nearest the step (ties to the earlier) or the latest
at or before it, checks that the frame is within the tolerance, and that
the dataset's `GROUP.stamp_ns` and `GROUP.frame` name that frame. Where the
dataset embeds the frames (`GROUP.image`), a sample of steps is decoded
(PNG, with Pillow) and compared pixel for pixel with the
recorded frame. No mtdata code is used.

Usage: check_frames.py DATASET GROUP POLICY TOLERANCE_S yarp PORT_DIR REL [SEQUENCE]
       check_frames.py DATASET GROUP POLICY TOLERANCE_S ros BAG TOPIC [SEQUENCE]

With SEQUENCE, only the rows of that sequence (and its parts `SEQUENCE#k`)
are checked: the ones that came from this recording.

yarp: PORT_DIR is the image port's folder, REL its path in the session
(`cam/left`); a frame's reference is REL/FILE. ros: the bag is read with
the `rosbags` package, a frame's stamp is its header stamp, and its
reference is TOPIC#INDEX (its place in the topic, in log-time order).
"""
import bisect
import os
import sys
from decimal import Decimal

import pyarrow.parquet as pq

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from png_stats import decode  # noqa: E402


def stamp_ns(text):
    return int(Decimal(text) * 1_000_000_000)


def ppm_pixels(data):
    """Pixels of a binary P6/P5 PPM with maxval 255."""
    fields, at = [], 0
    while len(fields) < 4:
        while data[at : at + 1].isspace():
            at += 1
        end = at
        while not data[end : end + 1].isspace():
            end += 1
        fields.append(data[at:end])
        at = end
    at += 1
    assert fields[0] in (b"P6", b"P5") and fields[3] == b"255", fields
    return data[at:]


def yarp_frames(port_dir, rel):
    frames = []
    with open(os.path.join(port_dir, "data.log")) as f:
        for line in f:
            parts = line.split()
            if len(parts) >= 3:
                name = parts[2]
                frames.append(
                    (
                        stamp_ns(parts[1]),
                        f"{rel}/{name}",
                        lambda name=name: ("pixels", ppm_pixels(open(os.path.join(port_dir, name), "rb").read())),
                    )
                )
    return frames


def ros_frames(bag, topic):
    from pathlib import Path

    from rosbags.highlevel import AnyReader

    frames = []
    with AnyReader([Path(bag)]) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        for index, (conn, _log, raw) in enumerate(reader.messages(connections=connections)):
            msg = reader.deserialize(raw, conn.msgtype)
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            data = bytes(msg.data)
            if hasattr(msg, "format"):
                # A CompressedImage: mtdata keeps PNG and JPEG bytes as recorded.
                expect = lambda data=data: ("bytes", data)  # noqa: E731
            else:
                assert msg.encoding == "rgb8" and msg.step == msg.width * 3, (msg.encoding, msg.step)
                expect = lambda data=data: ("pixels", data)  # noqa: E731
            frames.append((stamp, f"{topic}#{index}", expect))
    return frames


def main(argv):
    if len(argv) not in (8, 9):
        sys.exit(__doc__)
    dataset, group, policy, tolerance_s, kind, source, where = argv[1:8]
    only = argv[8] if len(argv) == 9 else None
    tolerance = stamp_ns(tolerance_s)
    frames = yarp_frames(source, where) if kind == "yarp" else ros_frames(source, where)
    if not frames:
        sys.exit("FAIL: the recording has no frames")
    frames.sort(key=lambda f: f[0])
    stamps = [f[0] for f in frames]
    table = pq.read_table(dataset).to_pydict()
    for column in (f"{group}.stamp_ns", f"{group}.frame"):
        if column not in table:
            sys.exit(f"FAIL: no column {column}")
    images = table.get(f"{group}.image")
    checked, largest, compared = 0, 0, 0
    rows = len(table["stamp_ns"])
    sample = set(range(0, rows, max(1, rows // 6)))
    for row, step in enumerate(table["stamp_ns"]):
        seq = table["sequence"][row]
        if only is not None and seq != only and not seq.startswith(only + "#"):
            continue
        if policy == "nearest":
            # The frame at or after the step, and the earliest of the frames
            # at the last stamp before it: the nearer, ties to the earlier.
            after = bisect.bisect_left(stamps, step)
            near = [after] if after < len(frames) else []
            if after > 0:
                near.append(bisect.bisect_left(stamps, stamps[after - 1]))
            i = min(near, key=lambda i: (abs(stamps[i] - step), stamps[i], i))
        else:
            i = bisect.bisect_right(stamps, step) - 1
            if i < 0:
                sys.exit(f"FAIL: step {step} has no frame at or before it, but is in the dataset")
        stamp, reference, expected = frames[i]
        if abs(stamp - step) > tolerance:
            sys.exit(f"FAIL: step {step}: its frame is {abs(stamp - step)} ns away, over the tolerance")
        got = (table[f"{group}.stamp_ns"][row], table[f"{group}.frame"][row])
        if got != (stamp, reference):
            sys.exit(f"FAIL: step {step} ({table['sequence'][row]}): {got}, want frame {i} {(stamp, reference)}")
        if images is not None and row in sample:
            kind, want = expected()
            got = decode(images[row])[3] if kind == "pixels" else images[row]
            if got != want:
                sys.exit(f"FAIL: step {step}: the embedded image differs from {reference} ({kind})")
            compared += 1
        checked += 1
        largest = max(largest, abs(stamp - step))
    if checked == 0:
        sys.exit("FAIL: no step to check")
    print(f"ok: {checked} steps of {group} are the {policy} frame within {tolerance_s} s")
    if images is not None:
        print(f"ok: {compared} embedded images equal their recorded frames (pixels, or the recorded PNG/JPEG bytes)")
    print(f"largest_offset_ns={largest}")


if __name__ == "__main__":
    main(sys.argv)
