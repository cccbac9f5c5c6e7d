"""Seed inputs for the fuzz targets, from the project's own generators and
files (never copies of ../shared/fixtures): writes fuzz/corpus-raw/<target>/.

    cargo build && python3 fuzz/make_seeds.py

Uses target/debug/mtdata (synth icub, synth case1, train, export lerobot),
tests/py/make_bags.py (rosbags writers: ROS1 .bag, ROS2 MCAP), the repo's
data/ files, and small hand-written inputs. Each entry function's input
format (flag byte first where it has one) is documented in fuzz/entry.rs.
"""

import json
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RAW = ROOT / 'fuzz' / 'corpus-raw'
MTDATA = ROOT / 'target' / 'debug' / 'mtdata'
KEEP = 4096  # bytes of a big seed kept (libFuzzer's default -max_len)

counts = {}


def seed(target, data, name=None):
    d = RAW / target
    d.mkdir(parents=True, exist_ok=True)
    n = counts.get(target, 0)
    counts[target] = n + 1
    (d / (name or f'seed-{n:03}')).write_bytes(data)


def head_lines(data, limit=KEEP):
    """Whole lines from the start, at most `limit` bytes."""
    cut = data[:limit]
    nl = cut.rfind(b'\n')
    return cut[: nl + 1] if nl >= 0 else cut


def run(*args, **kw):
    subprocess.run([str(a) for a in args], check=True, capture_output=True, **kw)


def yarp(work):
    sessions = [ROOT / 'data' / 'samples']
    synth = work / 'icub'
    run(MTDATA, 'synth', 'icub', '-o', synth, '--verbs', 'lift', '--objects', 'ball', '--repeats', '1',
        '--locations', '1')
    sessions.append(synth)
    for root in sessions:
        for info in sorted(root.rglob('info.log')):
            text = info.read_bytes()
            seed('yarp_info_log', text)
            frames = b'rgb' in text.lower() or b'image' in text.lower()
            data = head_lines((info.parent / 'data.log').read_bytes(), 2048)
            for flags in (0, 2, 4, 6):
                seed('yarp_data_log', bytes([flags | int(frames)]) + data)
    for tok in [b'1489817504.153848', b'-40.000069', b'932', b'-1', b'0.5', b'1e5', b'12',
                b'9223372036.854775807', b'0.0000000019', b'-0.0', b'123456789012345']:
        seed('yarp_number', tok)


JS2 = open(ROOT / 'fuzz' / 'entry.rs').read().split('const JOINT_STATE_ROS2: &str = "')[1].split('";')[0]


def rust_str(text):
    return text.replace('\\n\\\n', '\n').replace('\\n', '\n')


def mcap_records(data):
    """Top-level (opcode, body) pairs, and those inside uncompressed chunks."""
    out, at = [], 8
    while at + 9 <= len(data):
        op = data[at]
        n = struct.unpack_from('<Q', data, at + 1)[0]
        body = data[at + 9: at + 9 + n]
        out.append((op, body))
        if op == 0x06:
            comp_len = struct.unpack_from('<I', body, 28)[0]
            comp = body[32:32 + comp_len]
            size_at = 32 + comp_len
            size = struct.unpack_from('<Q', body, size_at)[0]
            records = body[size_at + 8: size_at + 8 + size]
            if comp == b'':
                out.extend(mcap_records(b'\0' * 8 + records))
        at += 9 + n
    return out


def ros(work):
    run(sys.executable, ROOT / 'tests' / 'py' / 'make_bags.py', work / 'bags')
    bags = work / 'bags'
    schemas, messages = {}, {}
    for f in [bags / 'mcap' / 'rec' / 'rec.mcap', bags / 'zstd' / 'rec' / 'rec.mcap']:
        data = f.read_bytes()
        if len(data) <= 64 * 1024:
            seed('mcap', data)
        for op, body in mcap_records(data):
            if op == 0x03:
                sid = struct.unpack_from('<H', body)[0]
                n = struct.unpack_from('<I', body, 2)[0]
                name = body[6:6 + n].decode()
                at = 6 + n
                m = struct.unpack_from('<I', body, at)[0]
                at += 4 + m
                k = struct.unpack_from('<I', body, at)[0]
                schemas[sid] = (name, body[at + 4: at + 4 + k])
            elif op == 0x05:
                cid = struct.unpack_from('<H', body)[0]
                messages.setdefault(cid, []).append(body[22:])
    for name, text in schemas.values():
        seed('ros_schema', b'\0' + text)
    # Channel ids and schema ids agree in the rosbags writer's files.
    for cid, msgs in messages.items():
        name, text = schemas.get(cid, ('', b''))
        for m in msgs[:3]:
            seed('ros_cdr', b'\0' + text + b'\0' + m)
            if name.endswith('JointState'):
                seed('ros_cdr', b'\x02' + m)  # the fixed JointState schema
            if name.endswith('String'):
                seed('ros_cdr', b'\x04' + m)  # the fixed String schema
    seed('ros_schema', b'\0' + rust_str(JS2).encode())
    # ROS1 messages and their schemas from the ROS1 bag, through rosbags.
    from rosbags.highlevel import AnyReader
    with AnyReader([bags / 'bag' / 'rec.bag']) as reader:
        seen = {}
        for conn, _, raw in reader.messages():
            k = seen.get(conn.topic, 0)
            if k >= 2:
                continue
            seen[conn.topic] = k + 1
            text = conn.msgdef.data.encode() if hasattr(conn.msgdef, 'data') else conn.msgdef.encode()
            if k == 0:
                seed('ros_schema', b'\x01' + text)
            seed('ros_cdr', b'\x01' + text + b'\0' + bytes(raw))
            if conn.msgtype.endswith('JointState'):
                seed('ros_cdr', b'\x03' + bytes(raw))
            if conn.msgtype.endswith('String'):
                seed('ros_cdr', b'\x05' + bytes(raw))


def toml_files():
    for f in sorted((ROOT / 'data' / 'layouts').glob('*.toml')):
        seed('layout_toml', f.read_bytes())
    seed('vocab_toml', (ROOT / 'data' / 'vocab' / 'table3.toml').read_bytes())
    seed('vocab_toml', b'name = "tiny"\nrange = [-1.0, 1.0]\nstopwords = ["the"]\n[verbs]\nlift = 0.1\n'
                       b'[nouns]\nball = 0.5\n[aliases]\nraise = "lift"\n')


def embeddings():
    words = ['the', 'ball', 'Lift', 'push', 'car']
    vecs = [[0.1 * (i + 1), -0.2 * i, 0.5, 1.0 / (i + 1)] for i in range(len(words))]
    text = ''.join(f'{w} ' + ' '.join(f'{v:.6f}' for v in vec) + '\n' for w, vec in zip(words, vecs))
    seed('embeddings', b'\0' + f'{len(words)} 4\n{text}'.encode())
    seed('embeddings', b'\0' + b'2 3\nlift 1 2 3\nball 0.5 -0.5 1e-3\n')
    seed('embeddings', b'\x02' + text.encode())
    seed('embeddings', b'\x02' + b'lift 1 2 3\nball 0.5 -0.5 1e-3\n')
    for newline in (True, False):
        out = bytearray(b'\x01' + f'{len(words)} 4\n'.encode())
        for w, vec in zip(words, vecs):
            out += w.encode() + b' ' + struct.pack('<4f', *vec) + (b'\n' if newline else b'')
        seed('embeddings', bytes(out))


def learner_and_lerobot(work):
    data = work / 'case1.parquet'
    run(MTDATA, 'synth', 'case1', '-o', data)
    for model in ('mtrnn', 'mtgru'):
        for opt in ('sgd', 'adam'):
            out = work / f'run-{model}-{opt}'
            run(MTDATA, 'train', data, '-o', out, '--model', model, '--optimizer', opt, '--fast', '4',
                '--slow', '2', '--schedule', 'batch', '--steps', '2', '--seed', '1')
            seed('checkpoint', b'\0' + (out / 'model.safetensors').read_bytes())
            seed('checkpoint', b'\x01' + (out / 'optimizer.safetensors').read_bytes())
    session = work / 'lift.parquet'
    run(MTDATA, 'ingest', ROOT / 'data' / 'samples' / 'lift-ball', '--layout', 'icub43', '-o', session)
    lr = work / 'lerobot'
    run(MTDATA, 'export', 'lerobot', session, '-o', lr)
    seed('lerobot_import', (lr / 'meta' / 'info.json').read_bytes())
    info = json.loads((lr / 'meta' / 'info.json').read_text())
    # The entry's own export has 2-wide state and action, Table III-less tasks.
    info['features']['observation.state']['shape'] = [2]
    info['features']['observation.state']['names'] = ['arm.j0', 'arm.j1']
    info['features']['action']['shape'] = [2]
    seed('lerobot_import', json.dumps(info, indent=2).encode())


def main():
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        yarp(work)
        ros(work)
        toml_files()
        embeddings()
        learner_and_lerobot(work)
    for t, n in sorted(counts.items()):
        print(f'{t}: {n} seeds')


if __name__ == '__main__':
    main()
