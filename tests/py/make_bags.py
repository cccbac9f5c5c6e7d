"""Write one JointState/String recording as ROS1 .bag, ROS2 .db3 and ROS2 .mcap
with the rosbags writers (a writer nobody here wrote), for the ROS ingest tests.

    python3 tests/py/make_bags.py OUT_DIR [--messages N] [--joints J]
    python3 tests/py/make_bags.py OUT_DIR --camera

Writes OUT_DIR/bag/rec.bag (ROS1, lz4 chunks), OUT_DIR/db3/rec/ (ROS2 sqlite3
folder: metadata.yaml + rec.db3), OUT_DIR/mcap/rec/ (ROS2 mcap folder,
uncompressed chunks) and OUT_DIR/zstd/rec/ (ROS2 mcap folder, zstd chunks).

Content (--messages 0, the default, is the test recording): /arm/joint_states
at 50 Hz for 2 s with joints in another order than the layout's plus an extra
one, /head/joint_states at 30 Hz, header stamps 3 ms before the log time, and
/command (std_msgs/String) "lift the ball" at the start and "push the car"
after 1.5 s, and /idle/joint_states, declared but without messages (not in zstd/). With --messages N only /arm/joint_states is written: N messages
of J joints at 1 kHz, into OUT_DIR/mcap/rec/ only (the benchmark file).

With --camera: /arm/joint_states as above, /cam/image_raw (sensor_msgs/Image,
rgb8, 32x24, about 30 Hz with a few ms of stamp jitter, every frame a
different pattern) and /cam/compressed (sensor_msgs/CompressedImage, the
same frames as PNG, written with zlib), into OUT_DIR/cam/rec/ (ROS2 mcap
folder) and OUT_DIR/cambag/rec.bag (ROS1).
"""

import argparse
import math
import struct
import sys
import zlib
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
from rosbags.typesys import Stores, get_typestore

T0_NS = 1_700_000_000_000_000_000
ARM = ['wrist', 'shoulder', 'elbow', 'gripper', 'spare']
HEAD = ['pan', 'tilt']
JS = 'sensor_msgs/msg/JointState'
STR = 'std_msgs/msg/String'
IMG = 'sensor_msgs/msg/Image'
CIMG = 'sensor_msgs/msg/CompressedImage'
CAM_W, CAM_H = 32, 24


def cam_pixels(k):
    """Frame k, rgb8 row-major: a pattern that differs in every frame."""
    return bytes(((x * 7 + k * 13) % 256, (y * 11 + k * 5) % 256, (x * y + k) % 256)[c]
                 for y in range(CAM_H) for x in range(CAM_W) for c in range(3))


def png(width, height, rgb):
    """An 8-bit RGB PNG of rgb, filter 0 on every row (zlib only)."""
    def chunk(kind, body):
        return (struct.pack('>I', len(body)) + kind + body
                + struct.pack('>I', zlib.crc32(kind + body) & 0xFFFFFFFF))
    rows = b''.join(b'\x00' + rgb[r * width * 3:(r + 1) * width * 3] for r in range(height))
    return (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', width, height, 8, 2, 0, 0, 0))
            + chunk(b'IDAT', zlib.compress(rows)) + chunk(b'IEND', b''))


def camera_recording():
    """recording()'s arm topic plus the two camera topics, in log-time order."""
    events = [e for e in recording() if e[0] == '/arm/joint_states']
    for k in range(58):
        # About 30 Hz, with -4..+4 ms of jitter on the header stamp.
        t = T0_NS + 10_000_000 + k * 33_333_333
        stamp = t - 2_000_000 + ((k * 37) % 9 - 4) * 1_000_000
        px = cam_pixels(k)
        events.append(('/cam/image_raw', t, 'img', (stamp, px)))
        events.append(('/cam/compressed', t + 1_000, 'cimg', (stamp, png(CAM_W, CAM_H, px))))
    events.sort(key=lambda e: e[1])
    return events


def recording():
    """(topic, log_ns, kind, payload) in log-time order."""
    events = []
    for k in range(100):
        t = T0_NS + k * 20_000_000
        pos = [0.3 * math.sin(0.5 * k * 0.02 * math.tau + 0.7 * j) for j in range(len(ARM))]
        events.append(('/arm/joint_states', t, 'js', (t - 3_000_000, ARM, pos)))
    for k in range(60):
        t = T0_NS + 5_000_000 + k * 33_333_333
        pos = [0.1 * k * 0.0333, -0.2 + 0.01 * k]
        events.append(('/head/joint_states', t, 'js', (t - 3_000_000, HEAD, pos)))
    events.append(('/command', T0_NS - 1_000_000, 'str', 'lift the ball'))
    events.append(('/command', T0_NS + 1_500_000_000, 'str', 'push the car'))
    events.sort(key=lambda e: e[1])
    return events


def bench_recording(n, joints):
    names = [f'joint_{j}' for j in range(joints)]
    rng = np.random.default_rng(7)
    for k in range(n):
        t = T0_NS + k * 1_000_000
        pos = rng.standard_normal(joints)
        yield ('/arm/joint_states', t, 'js', (t, names, pos))


MSGTYPE = {'str': STR, 'js': JS, 'img': IMG, 'cimg': CIMG}


def make(ts, kind, payload, ros1):
    if kind == 'str':
        return ts.types[STR](data=payload)
    stamp_ns = payload[0]
    time = ts.types['builtin_interfaces/msg/Time'](sec=stamp_ns // 1_000_000_000,
                                                   nanosec=stamp_ns % 1_000_000_000)
    if ros1:
        header = ts.types['std_msgs/msg/Header'](seq=0, stamp=time, frame_id='base')
    else:
        header = ts.types['std_msgs/msg/Header'](stamp=time, frame_id='base')
    if kind == 'img':
        return ts.types[IMG](header=header, height=CAM_H, width=CAM_W, encoding='rgb8',
                             is_bigendian=0, step=CAM_W * 3,
                             data=np.frombuffer(payload[1], dtype=np.uint8))
    if kind == 'cimg':
        return ts.types[CIMG](header=header, format='png',
                              data=np.frombuffer(payload[1], dtype=np.uint8))
    _, names, pos = payload
    arr = np.asarray(pos, dtype=np.float64)
    return ts.types[JS](header=header, name=list(names), position=arr,
                        velocity=np.zeros(len(names)), effort=np.zeros(0))


def write_ros2(path, events, storage, compress=False):
    ts = get_typestore(Stores.ROS2_HUMBLE)
    writer = Writer2(path, version=9, storage_plugin=storage)
    if compress:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    conns = {}
    with writer:
        if not compress:
            # A topic that is declared but never published, for the bad-input tests.
            writer.add_connection('/idle/joint_states', JS, typestore=ts)
        for topic, t, kind, payload in events:
            msgtype = MSGTYPE[kind]
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=ts)
            writer.write(conns[topic], t, ts.serialize_cdr(make(ts, kind, payload, False), msgtype))


def write_ros1(path, events):
    ts = get_typestore(Stores.ROS1_NOETIC)
    writer = Writer1(path)
    writer.set_compression(Writer1.CompressionFormat.LZ4)
    conns = {}
    with writer:
        writer.add_connection('/idle/joint_states', JS, typestore=ts)
        for topic, t, kind, payload in events:
            msgtype = MSGTYPE[kind]
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=ts)
            writer.write(conns[topic], t, ts.serialize_ros1(make(ts, kind, payload, True), msgtype))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('out', type=Path)
    parser.add_argument('--messages', type=int, default=0)
    parser.add_argument('--joints', type=int, default=16)
    parser.add_argument('--camera', action='store_true')
    args = parser.parse_args()
    out = args.out
    if args.camera:
        events = camera_recording()
        (out / 'cam').mkdir(parents=True, exist_ok=True)
        write_ros2(out / 'cam' / 'rec', events, StoragePlugin.MCAP, compress=True)
        (out / 'cambag').mkdir(parents=True, exist_ok=True)
        write_ros1(out / 'cambag' / 'rec.bag', events)
        return
    if args.messages:
        (out / 'mcap').mkdir(parents=True, exist_ok=True)
        write_ros2(out / 'mcap' / 'rec', bench_recording(args.messages, args.joints), StoragePlugin.MCAP)
        return
    events = recording()
    (out / 'bag').mkdir(parents=True, exist_ok=True)
    write_ros1(out / 'bag' / 'rec.bag', events)
    for sub, storage, compress in [('db3', StoragePlugin.SQLITE3, False),
                                   ('mcap', StoragePlugin.MCAP, False),
                                   ('zstd', StoragePlugin.MCAP, True)]:
        (out / sub).mkdir(parents=True, exist_ok=True)
        write_ros2(out / sub / 'rec', events, storage, compress)


if __name__ == '__main__':
    sys.exit(main())
