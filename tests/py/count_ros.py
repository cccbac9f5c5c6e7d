"""Count the messages per topic that a ROS recording's storage holds, without mtdata, for the
fixture tests (tests/ros_fixtures.rs): the independent count that `mtdata inspect` must match.

    python3 tests/py/count_ros.py PATH

Prints one JSON object {topic: count}. PATH is a .db3 (counted with sqlite3: one COUNT(*) per
topics row), an .mcap (counted with the `mcap` package: every Message record of the file, read
in file order without its index or statistics), a ROS1 .bag (rosbags' rosbag1 reader, the only
independent ROS1 reader here), or a bag folder (the sum over its .db3/.mcap files; metadata.yaml
is NOT read: it is what the storage is checked against). Topics declared without messages count 0.
"""

import json
import sqlite3
import sys
from pathlib import Path


def count_db3(path, out):
    con = sqlite3.connect(f'file:{path}?mode=ro', uri=True)
    rows = con.execute(
        'SELECT name, (SELECT COUNT(*) FROM messages WHERE messages.topic_id = topics.id) FROM topics')
    for name, n in rows:
        out[name] = out.get(name, 0) + n
    con.close()


def count_mcap(path, out):
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader

    channels = {}
    with open(path, 'rb') as f:
        # StreamReader walks the records as written (chunks included), not the summary.
        for record in StreamReader(f, skip_magic=False, emit_chunks=False).records:
            if isinstance(record, Channel):
                channels[record.id] = record.topic
                out.setdefault(record.topic, 0)
            elif isinstance(record, Message):
                topic = channels[record.channel_id]
                out[topic] = out.get(topic, 0) + 1


def count_bag(path, out):
    from rosbags.rosbag1 import Reader

    with Reader(path) as reader:
        for c in reader.connections:
            out.setdefault(c.topic, 0)
        for c, _, _ in reader.messages():
            out[c.topic] += 1


def count(path):
    out = {}
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix in ('.db3', '.mcap'))
    else:
        files = [path]
    for f in files:
        {'.db3': count_db3, '.mcap': count_mcap, '.bag': count_bag}[f.suffix](f, out)
    return out


if __name__ == '__main__':
    print(json.dumps(count(Path(sys.argv[1])), sort_keys=True))
