"""Rewrite an MCAP file with the `mcap` package's writer (not mtdata's, not rosbags'), changing
only what a test needs, for tests/ros_formats.rs and tests/ros_bad_input.rs:

    python3 tests/py/rewrite_mcap.py IN OUT [--reverse-blocks N] [--duplicate TOPIC:K,K,...]
                                            [--backwards TOPIC:K]

--reverse-blocks N  writes the messages in blocks of N, each block in reverse log-time order,
                    in chunks of about 1 KiB (so chunks overlap in time). The MCAP spec allows
                    this; the summary's chunk indexes still give each chunk's time range.
--duplicate T:K,..  after message K of topic T (a sensor_msgs/msg/JointState topic, counted from
                    0 in log-time order), writes a copy with the same header stamp and log time
                    and every position + 0.5 (a device publishing twice within the stamp's
                    resolution).
--backwards T:K     gives message K of topic T the header stamp of message K-2 (a stamp that
                    goes backwards).
--truncate T:K      cuts message K of topic T to its first 12 bytes (a message that ends early).

Messages are decoded and re-encoded with rosbags' typestore (ROS 2 Humble) only where changed.
"""

import argparse
import sys

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from rosbags.typesys import Stores, get_typestore

JS = 'sensor_msgs/msg/JointState'


def spec(text):
    topic, _, ks = text.rpartition(':')
    return topic, [int(k) for k in ks.split(',')]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('src')
    parser.add_argument('dst')
    parser.add_argument('--reverse-blocks', type=int, default=0)
    parser.add_argument('--duplicate', type=spec, action='append', default=[])
    parser.add_argument('--backwards', type=spec, action='append', default=[])
    parser.add_argument('--truncate', type=spec, action='append', default=[])
    args = parser.parse_args()
    ts = get_typestore(Stores.ROS2_HUMBLE)

    with open(args.src, 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        schemas = dict(summary.schemas)
        channels = dict(summary.channels)
        messages = [(m.channel_id, m.log_time, m.publish_time, m.data)
                    for _, _, m in reader.iter_messages(log_time_order=True)]

    topic_of = {cid: c.topic for cid, c in channels.items()}
    duplicate = {t: set(ks) for t, ks in args.duplicate}
    backwards = {t: set(ks) for t, ks in args.backwards}
    truncate = {t: set(ks) for t, ks in args.truncate}
    out = []
    index = {}
    stamps = {}
    for cid, log, pub, data in messages:
        topic = topic_of[cid]
        k = index.get(topic, 0)
        index[topic] = k + 1
        if k in truncate.get(topic, ()):
            data = data[:12]
        if topic in backwards or topic in duplicate:
            msg = ts.deserialize_cdr(data, JS)
            stamps.setdefault(topic, []).append(msg.header.stamp)
            if k in backwards.get(topic, ()):
                msg.header.stamp = stamps[topic][k - 2]
                data = bytes(ts.serialize_cdr(msg, JS))
            out.append((cid, log, pub, data))
            if k in duplicate.get(topic, ()):
                msg.position = msg.position + 0.5
                out.append((cid, log, pub, bytes(ts.serialize_cdr(msg, JS))))
            continue
        out.append((cid, log, pub, data))

    if args.reverse_blocks:
        n = args.reverse_blocks
        out = [m for i in range(0, len(out), n) for m in reversed(out[i:i + n])]

    with open(args.dst, 'wb') as f:
        writer = Writer(f, chunk_size=1024 if args.reverse_blocks else 1 << 20,
                        compression=CompressionType.NONE)
        writer.start(profile='ros2', library='tests/py/rewrite_mcap.py')
        # The writer numbers schemas and channels itself.
        schema_ids = {sid: writer.register_schema(name=s.name, encoding=s.encoding, data=s.data)
                      for sid, s in sorted(schemas.items())}
        channel_ids = {cid: writer.register_channel(topic=c.topic,
                                                    message_encoding=c.message_encoding,
                                                    schema_id=schema_ids.get(c.schema_id, 0),
                                                    metadata=dict(c.metadata))
                       for cid, c in sorted(channels.items())}
        for seq, (cid, log, pub, data) in enumerate(out):
            writer.add_message(channel_id=channel_ids[cid], log_time=log, data=data,
                               publish_time=pub, sequence=seq)
        writer.finish()


if __name__ == '__main__':
    sys.exit(main())
