"""mtdata's side of the rosbags bridge, run inside the embedded interpreter.

read() returns, per requested topic, column buffers (numpy arrays as bytes)
so that Rust copies each topic once instead of crossing into Python per
message. Problems the user can fix raise MtdataError(topic, message); the
Rust side turns those, and any other exception, into one-line errors.
"""

from contextlib import contextmanager
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

JOINT_STATE = 'sensor_msgs/msg/JointState'
STRING = 'std_msgs/msg/String'
IMAGE = 'sensor_msgs/msg/Image'
COMPRESSED_IMAGE = 'sensor_msgs/msg/CompressedImage'


class MtdataError(Exception):
    """A problem with one topic (or the whole bag when topic is None)."""

    def __init__(self, topic, message):
        super().__init__(topic, message)
        self.topic = topic
        self.message = message


STORAGE_SUFFIX = {'sqlite3': '.db3', 'mcap': '.mcap'}


def _check_metadata(path):
    """metadata.yaml must name the storage the folder holds (rosbags says only 'bad magic')."""
    meta = path / 'metadata.yaml'
    if not path.is_dir() or not meta.is_file():
        return
    from ruamel.yaml import YAML
    info = YAML(typ='safe').load(meta.read_text()).get('rosbag2_bagfile_information', {})
    storage = info.get('storage_identifier')
    suffix = STORAGE_SUFFIX.get(storage)
    for rel in info.get('relative_file_paths', []):
        if suffix and not rel.endswith(suffix):
            raise MtdataError(None, f'metadata.yaml says storage_identifier {storage}, but '
                              f'its storage file is {rel}')


@contextmanager
def _open(path):
    _check_metadata(Path(path))
    # Bags without embedded definitions (older rosbag2 .db3) need a typestore.
    with AnyReader([Path(path)], default_typestore=get_typestore(Stores.LATEST)) as reader:
        _pair_by_name_and_type(reader)
        yield reader


def _pair_by_name_and_type(reader):
    """Pair a bag folder's metadata.yaml topics with its storage's by topic and type.

    rosbags pairs them only when their QoS text (and type hash) are identical too; ros2 bag's own
    bags often differ there (metadata.yaml rewritten by `ros2 bag convert`, MCAP channels without
    QoS), and then every message of the topic is silently skipped. Where exactly one metadata
    topic has the storage connection's name and type, the storage connection takes its QoS and
    hash, so that rosbags' pairing finds it. Counts are checked against metadata.yaml afterwards.
    """
    for bag in reader.readers:
        folder = getattr(bag, 'storage', None)
        storages = getattr(folder, 'storages', None)
        if not storages:
            continue
        listed = folder.connections
        for storage in storages:
            conns = storage.connections
            for i, x in enumerate(conns):
                same = [y for y in listed if y.topic == x.topic and y.msgtype == x.msgtype]
                if len(same) == 1 and (x.ext != same[0].ext or x.digest != same[0].digest):
                    conns[i] = x._replace(ext=same[0].ext, digest=same[0].digest)


def _connections(reader, topic, msgtype):
    """The topic's connections, which must all have type msgtype (or one of a tuple)."""
    types = msgtype if isinstance(msgtype, tuple) else (msgtype,)
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        # The JointState topics first, names only, at most ten: as the native reader says it.
        few = len({c.topic for c in reader.connections}) <= 10
        names = sorted({(not c.msgtype.endswith('JointState'), f'{c.topic} ({c.msgtype})' if few else c.topic)
                        for c in reader.connections})
        joints = sum(1 for other, _ in names if not other)
        shown = ', '.join(t for _, t in names[:10])
        more = f' and {len(names) - 10} more' if len(names) > 10 else ''
        count = f'{len(names)} topic' + ('' if len(names) == 1 else 's')
        if not names:
            raise MtdataError(topic, 'the bag has no such topic; it has no topics')
        raise MtdataError(
            topic,
            f'the bag has no such topic; it has {count} ({joints} of type sensor_msgs/JointState, listed first): '
            f'{shown or "none"}{more}; `mtdata inspect` lists them with their types',
        )
    for c in conns:
        if c.msgtype not in types:
            raise MtdataError(
                topic, f'the topic has type {c.msgtype}, but the layout reads '
                f'{" or ".join(types)} from it')
    return conns


def read(path, joint_topics, string_topics, image_topics=()):
    import rosbags
    with _open(path) as reader:
        wanted = {}
        for t in joint_topics:
            for c in _connections(reader, t, JOINT_STATE):
                wanted[c.id] = ('j', t)
        for t in string_topics:
            for c in _connections(reader, t, STRING):
                wanted[c.id] = ('s', t)
        for t in image_topics:
            for c in _connections(reader, t, (IMAGE, COMPRESSED_IMAGE)):
                wanted[c.id] = ('i', t)
        images = {t: {'header': [], 'log': [], 'frames': []} for t in image_topics}
        joints = {t: {'header': [], 'log': [], 'sets': [], 'set': [], 'pos': [], 'prev': None,
                      'prev_set': 0} for t in joint_topics}
        strings = {t: {'log': [], 'texts': []} for t in string_topics}
        conns = [c for c in reader.connections if c.id in wanted]
        deserialize = reader.deserialize
        for conn, timestamp, raw in reader.messages(connections=conns):
            kind, topic = wanted[conn.id]
            msg = deserialize(raw, conn.msgtype)
            if kind == 's':
                s = strings[topic]
                s['log'].append(timestamp)
                s['texts'].append(msg.data)
                continue
            if kind == 'i':
                i = images[topic]
                stamp = msg.header.stamp
                i['header'].append(stamp.sec * 1_000_000_000 + stamp.nanosec)
                i['log'].append(timestamp)
                raw = conn.msgtype == IMAGE
                i['frames'].append({
                    'width': int(msg.width) if raw else None,
                    'height': int(msg.height) if raw else 0,
                    'encoding': msg.encoding if raw else '',
                    'step': int(msg.step) if raw else 0,
                    'format': '' if raw else msg.format,
                    'data': np.ascontiguousarray(msg.data, dtype=np.uint8).tobytes(),
                })
                continue
            j = joints[topic]
            names = msg.name
            position = msg.position
            if len(position) != len(names):
                raise MtdataError(topic, f'message {len(j["log"])}: message has {len(names)} '
                                  f'names but {len(position)} positions')
            if names != j['prev']:
                names = list(names)
                if names in j['sets']:
                    j['prev_set'] = j['sets'].index(names)
                else:
                    j['sets'].append(names)
                    j['prev_set'] = len(j['sets']) - 1
                j['prev'] = names
            stamp = msg.header.stamp
            j['header'].append(stamp.sec * 1_000_000_000 + stamp.nanosec)
            j['log'].append(timestamp)
            j['set'].append(j['prev_set'])
            j['pos'].append(position)
        out_joints = []
        for t in joint_topics:
            j = joints[t]
            pos = np.concatenate(j['pos']) if j['pos'] else np.zeros(0)
            out_joints.append({
                'topic': t,
                'header_ns': np.asarray(j['header'], dtype='<i8').tobytes(),
                'log_ns': np.asarray(j['log'], dtype='<i8').tobytes(),
                'name_sets': j['sets'],
                'name_set': np.asarray(j['set'], dtype='<u4').tobytes(),
                'positions': np.ascontiguousarray(pos, dtype='<f8').tobytes(),
            })
        out_strings = [{'topic': t, 'log_ns': np.asarray(strings[t]['log'], dtype='<i8').tobytes(),
                        'texts': strings[t]['texts']} for t in string_topics]
        out_images = [{'topic': t, 'header_ns': np.asarray(images[t]['header'], dtype='<i8').tobytes(),
                       'log_ns': np.asarray(images[t]['log'], dtype='<i8').tobytes(),
                       'frames': images[t]['frames']} for t in image_topics]
        version = getattr(rosbags, '__version__', None)
        if version is None:
            from importlib.metadata import version as v
            version = v('rosbags')
        return {'reader': f'rosbags {version}', 'joints': out_joints, 'strings': out_strings,
                'images': out_images}


def inspect(path):
    with _open(path) as reader:
        stamps = {c.id: [] for c in reader.connections}
        names = {}
        for conn, timestamp, raw in reader.messages():
            stamps[conn.id].append(timestamp)
            if conn.msgtype == JOINT_STATE and conn.id not in names:
                names[conn.id] = list(reader.deserialize(raw, conn.msgtype).name)
        rows = []
        for c in reader.connections:
            rows.append({'topic': c.topic, 'msgtype': c.msgtype, 'count': len(stamps[c.id]),
                         'log_ns': np.asarray(stamps[c.id], dtype='<i8').tobytes(),
                         'joint_names': names.get(c.id)})
        return rows
