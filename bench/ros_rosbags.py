"""Plain-Python baseline for `mtdata bench ros`: rosbags' AnyReader plus
deserialize, positions stacked into a numpy array; what a user would write.

    python3 bench/ros_rosbags.py FILE.mcap TOPIC REPEATS

Prints one JSON object: runs_s, median_s, messages, rosbags version.
"""

import json
import sys
import time
from importlib.metadata import version
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader


def once(path, topic):
    with AnyReader([Path(path)]) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        stamps, positions = [], []
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            stamps.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
            positions.append(msg.position)
        return np.asarray(stamps, dtype=np.int64), np.stack(positions)


def main():
    path, topic, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3])
    runs = []
    messages = 0
    for k in range(repeats + 1):
        start = time.perf_counter()
        stamps, positions = once(path, topic)
        seconds = time.perf_counter() - start
        messages = len(stamps)
        assert positions.shape[0] == messages
        if k > 0:  # the first run warms the page cache and imports
            runs.append(seconds)
    print(json.dumps({'runs_s': runs, 'median_s': sorted(runs)[len(runs) // 2],
                      'messages': messages, 'version': version('rosbags')}))


if __name__ == '__main__':
    main()
