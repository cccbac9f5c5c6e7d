"""Independent checks of an `mtdata export lerobot` folder, with pyarrow,
pandas and numpy only (no mtdata code, no lerobot package).

    python3 tests/py/check_lerobot.py DIR DATASET.parquet [--action next|delta] [--images GROUP ...]

Checks every file against ../shared/LEROBOT.md (paths, JSON keys, Arrow
types), the values against the mtdata dataset the export was made from
(observation.state is its joint channels as float32, action the next state,
task the command text), the file split (episodes never span files, the
episode rows point at the file that holds them), and every statistic in
meta/episodes and meta/stats.json against numpy over the data files.
With --images, each image group GROUP of the dataset must be the feature
observation.images.GROUP: dtype image with the frames' [height, width,
channels], a binary data column holding the dataset's GROUP.image bytes
row for row, and per-channel statistics of the pixels scaled to [0, 1]
(numpy over the frames, decoded with png_stats.py) of shape [channels, 1, 1]
in stats.json and [channels] in meta/episodes.
Exits 1 with the first difference; prints `ok: ...` otherwise.
"""

import argparse
import json
import sys
import tomllib
from pathlib import Path

import os

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from png_stats import decode as decode_png  # noqa: E402

FEATURES = ["observation.state", "action", "timestamp", "frame_index",
            "episode_index", "index", "task_index"]
INTS = ["frame_index", "episode_index", "index", "task_index"]
QUANTILES = {"q01": 0.01, "q10": 0.10, "q50": 0.50, "q90": 0.90, "q99": 0.99}


def fail(message):
    print(f"FAIL: {message}")
    sys.exit(1)


def expect(cond, message):
    if not cond:
        fail(message)


def decoder(meta):
    """The task of a row of command values: the nearest verb and noun of the
    dataset's Table III vocab, as "verb the noun"; None without one."""
    commands = json.loads(meta.get(b"mtdata.command_columns", b"[]"))
    if meta.get(b"mtdata.encoder") != b"table" or len(commands) != 2:
        return commands, None
    vocab = tomllib.loads(meta[b"mtdata.vocab"].decode())
    nearest = lambda table, v: min(table, key=lambda w: abs(table[w] - v))
    return commands, lambda verb, noun: f"{nearest(vocab['verbs'], verb)} the {nearest(vocab['nouns'], noun)}"


def mtdata_dataset(path, images=()):
    """Sequences of the mtdata dataset: (task, time_s, joint values), joint
    names, and each sequence's (id, transcript). The task is the decoded
    command, as `export lerobot` makes it by default."""
    meta = pq.ParquetFile(path).metadata.metadata or {}
    commands, decode = decoder(meta)
    df = pd.read_parquet(path)
    fixed = ["sequence", "step", "stamp_ns", "time_s", "command"]
    framed = {f"{g}.{k}" for g in images for k in ("stamp_ns", "frame", "image")}
    joints = [c for c in df.columns if c not in fixed and c not in commands and c not in framed]
    seqs, extra = [], []
    for sid, g in df.groupby("sequence", sort=False):
        text = g["command"].iloc[0]
        task = decode(g[commands[0]].iloc[0], g[commands[1]].iloc[0]) if decode else text
        seqs.append((task, g["time_s"].to_numpy(), g[joints].to_numpy()))
        extra.append((sid, text))
    return seqs, joints, extra, {g: list(df[f"{g}.image"]) for g in images}


def pixels(encoded):
    """Frames (N, H, W, C) uint8 of a list of PNG bytes."""
    out = []
    for data in encoded:
        width, height, bpp, px = decode_png(data)
        out.append(np.frombuffer(px, dtype=np.uint8).reshape(height, width, bpp))
    return np.stack(out)


def image_stats(frames):
    """LeRobot's image statistics by numpy: per channel over every pixel, in [0, 1]."""
    v = frames.reshape(-1, frames.shape[-1]).astype(np.float64) / 255.0
    out = {"min": v.min(axis=0), "max": v.max(axis=0), "mean": v.mean(axis=0),
           "std": v.std(axis=0), "count": np.array([len(frames)])}
    for key, q in QUANTILES.items():
        out[key] = np.quantile(v, q, axis=0)
    return out


def check_schema(path, want):
    schema = pq.read_schema(path)
    got = [(f.name, f.type) for f in schema]
    expect(got == want, f"{path}: schema\n  {got}\nwant\n  {want}")


def stats_of(values, integer):
    """LEROBOT.md's statistics, by numpy: per dimension over frames."""
    v = values.astype(np.float64).reshape(len(values), -1)
    out = {"min": v.min(axis=0), "max": v.max(axis=0), "mean": v.mean(axis=0),
           "std": v.std(axis=0), "count": np.array([len(v)])}
    for key, q in QUANTILES.items():
        out[key] = np.quantile(v, q, axis=0)
    return out


def compare_stats(got, want, where):
    for key, w in want.items():
        g = np.asarray(got[key], dtype=np.float64)
        expect(g.shape == w.shape, f"{where} {key}: shape {g.shape}, want {w.shape}")
        expect(np.allclose(g, w, rtol=1e-9, atol=1e-12),
               f"{where} {key}: {g[:4]}..., numpy gives {w[:4]}...")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("dir", type=Path)
    parser.add_argument("dataset", type=Path)
    parser.add_argument("--action", default="next", choices=["next", "delta"])
    parser.add_argument("--images", nargs="*", default=[])
    args = parser.parse_args()
    root = args.dir
    seqs, joints, extra, encoded = mtdata_dataset(args.dataset, args.images)
    n = len(joints)
    image_keys = [f"observation.images.{g}" for g in args.images]
    decoded = {f"observation.images.{g}": pixels(encoded[g]) for g in args.images}
    features = FEATURES[:2] + image_keys + FEATURES[2:]

    info = json.loads((root / "meta/info.json").read_text())
    total = sum(len(s[1]) for s in seqs)
    tasks = list(dict.fromkeys(s[0] for s in seqs))
    for key, want in [("codebase_version", "v3.0"), ("total_episodes", len(seqs)),
                      ("total_frames", total), ("total_tasks", len(tasks)),
                      ("splits", {"train": f"0:{len(seqs)}"}),
                      ("data_path", "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"),
                      ("video_path", None)]:
        expect(info.get(key) == want, f"info.json {key}: {info.get(key)!r}, want {want!r}")
    for key in ["robot_type", "chunks_size", "data_files_size_in_mb", "video_files_size_in_mb", "fps"]:
        expect(key in info, f"info.json has no {key}")
    feats = info["features"]
    expect(list(feats) == features, f"info.json features {list(feats)}, want {features}")
    for key in image_keys:
        shape = list(decoded[key].shape[1:])
        expect(feats[key] == {"dtype": "image", "shape": shape, "names": ["height", "width", "channels"]},
               f"{key} feature {feats[key]}, want shape {shape}")
    expect(feats["observation.state"] == {"dtype": "float32", "shape": [n], "names": joints},
           f"observation.state feature {feats['observation.state']}")
    expect(feats["action"]["dtype"] == "float32" and feats["action"]["shape"] == [n], "action feature")
    for name in FEATURES[2:]:
        dtype = "float32" if name == "timestamp" else "int64"
        expect(feats[name] == {"dtype": dtype, "shape": [1], "names": None}, f"{name} feature {feats[name]}")

    # Data files: schema, then the rows against the mtdata dataset.
    vec = pa.list_(pa.field("item", pa.float32()), n)
    data_schema = [("observation.state", vec), ("action", vec)] + \
        [(k, pa.binary()) for k in image_keys] + [("timestamp", pa.float32())] + \
        [(k, pa.int64()) for k in INTS]
    files = sorted((root / "data").glob("*/*.parquet"))
    expect(files, "no data files")
    for f in files:
        check_schema(f, data_schema)
    data = pa.concat_tables([pq.read_table(f) for f in files])
    expect(data.num_rows == total, f"{data.num_rows} data rows, want {total}")
    state = np.stack(data["observation.state"].to_numpy(zero_copy_only=False))
    action = np.stack(data["action"].to_numpy(zero_copy_only=False))
    cols = {k: data[k].to_numpy() for k in ["timestamp"] + INTS}
    for g, key in zip(args.images, image_keys):
        expect(data[key].to_pylist() == encoded[g], f"{key}: the data column is not the dataset's {g}.image bytes")
    expect((cols["index"] == np.arange(total)).all(), "index is not 0..total")
    start = 0
    for e, (command, time_s, values) in enumerate(seqs):
        rows = slice(start, start + len(time_s))
        expect((cols["episode_index"][rows] == e).all(), f"episode_index of episode {e}")
        expect((cols["frame_index"][rows] == np.arange(len(time_s))).all(), f"frame_index of episode {e}")
        expect((cols["task_index"][rows] == tasks.index(command)).all(), f"task_index of episode {e}")
        expect(np.array_equal(cols["timestamp"][rows], time_s.astype(np.float32)), f"timestamp of episode {e}")
        want = values.astype(np.float32)
        expect(np.array_equal(state[rows], want), f"observation.state of episode {e} differs from the joints")
        nxt = np.vstack([values[1:], values[-1:]])
        act = nxt if args.action == "next" else nxt - values
        expect(np.array_equal(action[rows], act.astype(np.float32)), f"action ({args.action}) of episode {e}")
        start += len(time_s)

    # Tasks: the string is the pandas index, as lerobot looks it up.
    check_schema(root / "meta/tasks.parquet", [("task_index", pa.int64()), ("__index_level_0__", pa.large_string())])
    task_df = pd.read_parquet(root / "meta/tasks.parquet")
    expect(list(task_df.index) == tasks, f"tasks index {list(task_df.index)}, want {tasks}")
    expect(list(task_df["task_index"]) == list(range(len(tasks))), "task_index column")

    # Episodes: schema, file pointers, per-episode stats against numpy.
    lists = pa.list_(pa.field("item", pa.float64()))
    ilists = pa.list_(pa.field("item", pa.int64()))
    ep_schema = [("episode_index", pa.int64()), ("tasks", pa.list_(pa.field("item", pa.string())))] + \
        [(k, pa.int64()) for k in ["length", "data/chunk_index", "data/file_index",
                                   "dataset_from_index", "dataset_to_index"]]
    for feat in features:
        for key in ["min", "max", "mean", "std", "count"] + list(QUANTILES):
            integer = key == "count" or (feat in INTS and key in ("min", "max"))
            ep_schema.append((f"stats/{feat}/{key}", ilists if integer else lists))
    ep_schema += [("mtdata/sequence", pa.string()), ("mtdata/transcript", pa.string())]
    ep_schema += [("meta/episodes/chunk_index", pa.int64()), ("meta/episodes/file_index", pa.int64())]
    ep_files = sorted((root / "meta/episodes").glob("*/*.parquet"))
    expect(ep_files, "no meta/episodes files")
    for f in ep_files:
        check_schema(f, ep_schema)
    episodes = pa.concat_tables([pq.read_table(f) for f in ep_files]).to_pylist()
    expect(len(episodes) == len(seqs), f"{len(episodes)} episode rows")
    arrays = {"observation.state": state, "action": action, **cols}
    start = 0
    for e, (ep, (command, time_s, _)) in enumerate(zip(episodes, seqs)):
        length = len(time_s)
        expect(ep["episode_index"] == e and ep["tasks"] == [command] and ep["length"] == length,
               f"episode row {e}: {ep['episode_index']}, {ep['tasks']}, {ep['length']}")
        expect((ep["mtdata/sequence"], ep["mtdata/transcript"]) == extra[e],
               f"episode row {e}: sequence and transcript {ep['mtdata/sequence']!r}, {ep['mtdata/transcript']!r}, want {extra[e]!r}")
        expect((ep["dataset_from_index"], ep["dataset_to_index"]) == (start, start + length), f"episode {e} range")
        path = root / f"data/chunk-{ep['data/chunk_index']:03d}/file-{ep['data/file_index']:03d}.parquet"
        held = pq.read_table(path, columns=["episode_index"])["episode_index"].to_numpy()
        expect((held == e).sum() == length, f"episode {e}: {path} does not hold its {length} rows")
        meta_path = root / f"meta/episodes/chunk-{ep['meta/episodes/chunk_index']:03d}/file-{ep['meta/episodes/file_index']:03d}.parquet"
        expect(meta_path.is_file(), f"episode {e}: no {meta_path}")
        for feat in features:
            got = {k: ep[f"stats/{feat}/{k}"] for k in ["min", "max", "mean", "std", "count"] + list(QUANTILES)}
            if feat in decoded:
                want = image_stats(decoded[feat][start:start + length])
            else:
                want = stats_of(arrays[feat][start:start + length], feat in INTS)
            compare_stats(got, want, f"episode {e} {feat}")
        start += length

    stats = json.loads((root / "meta/stats.json").read_text())
    expect(sorted(stats) == sorted(features), f"stats.json features {sorted(stats)}")
    for feat in features:
        if feat in decoded:
            want = image_stats(decoded[feat])
            want = {k: (v if k == "count" else v.reshape(-1, 1, 1)) for k, v in want.items()}
            compare_stats(stats[feat], want, f"stats.json {feat}")
            continue
        compare_stats(stats[feat], stats_of(arrays[feat], feat in INTS), f"stats.json {feat}")
        if feat in INTS:
            expect(all(isinstance(x, int) for x in stats[feat]["min"]), f"stats.json {feat} min not integers")

    print(f"ok: {len(seqs)} episodes, {total} frames, {len(files)} data file(s), "
          f"{len(ep_files)} episodes file(s), {n} state names, tasks {tasks}")
    for key in image_keys:
        print(f"ok: {key}: {list(decoded[key].shape[1:])} frames, bytes and per-channel stats as numpy gives them")


if __name__ == "__main__":
    main()
