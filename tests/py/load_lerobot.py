"""Loads an `mtdata export lerobot` folder with the real `lerobot` package.

    HF_HUB_OFFLINE=1 python tests/py/load_lerobot.py DIR DATASET.parquet \
        [--episodes 2] [--task "grasp the ball"] [--images cam]

Needs `pip install lerobot` (0.4.x: v3.0 datasets; it brings torch). Checks
that LeRobotDataset("local/x", root=DIR) loads, has the expected number of
episodes, that every frame's task is the expected text, and that every
frame's observation.state equals the mtdata dataset's joint values (as
float32). With --images GROUP, every frame's observation.images.GROUP
tensor must have the shape info.json gives (channels, height, width) and,
scaled back to bytes, equal the pixels of the dataset's GROUP.image PNG
(decoded with tests/py/png_stats.py, by Pillow). Exits 1
on the first difference.
"""

import argparse
import json
import os
import sys

os.environ.setdefault("HF_HUB_OFFLINE", "1")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402
import lerobot  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from png_stats import decode  # noqa: E402
from lerobot.datasets.lerobot_dataset import LeRobotDataset  # noqa: E402


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("dir")
    parser.add_argument("dataset")
    parser.add_argument("--episodes", type=int, default=2)
    parser.add_argument("--task", default="grasp the ball")
    parser.add_argument("--images", nargs="*", default=[])
    args = parser.parse_args()

    ds = LeRobotDataset("local/x", root=args.dir)
    print(f"lerobot {lerobot.__version__}: loaded {args.dir}: {ds.num_episodes} episodes, "
          f"{ds.num_frames} frames, fps {ds.fps}, features {list(ds.features)}")
    if ds.num_episodes != args.episodes:
        sys.exit(f"FAIL: {ds.num_episodes} episodes, want {args.episodes}")

    meta = pq.ParquetFile(args.dataset).metadata.metadata or {}
    commands = json.loads(meta.get(b"mtdata.command_columns", b"[]"))
    df = pd.read_parquet(args.dataset)
    fixed = ["sequence", "step", "stamp_ns", "time_s", "command"]
    image_columns = {f"{g}.{k}" for g in args.images for k in ("stamp_ns", "frame", "image")}
    joints = [c for c in df.columns if c not in fixed and c not in commands and c not in image_columns]
    want = df[joints].to_numpy().astype(np.float32)
    if len(ds) != len(want):
        sys.exit(f"FAIL: {len(ds)} frames, the dataset has {len(want)} rows")

    tasks = set()
    for i in range(len(ds)):
        item = ds[i]
        tasks.add(item["task"])
        if item["task"] != args.task:
            sys.exit(f"FAIL: frame {i} task {item['task']!r}, want {args.task!r}")
        state = item["observation.state"].numpy()
        if not np.array_equal(state, want[i]):
            sys.exit(f"FAIL: frame {i} observation.state differs: {state[:4]} vs {want[i][:4]}")
        for g in args.images:
            key = f"observation.images.{g}"
            h, w, c = ds.features[key]["shape"]
            frame = item[key]
            if tuple(frame.shape) != (c, h, w):
                sys.exit(f"FAIL: frame {i} {key} has shape {tuple(frame.shape)}, want {(c, h, w)}")
            width, height, bpp, pixels = decode(df[f"{g}.image"][i])
            source = np.frombuffer(pixels, dtype=np.uint8).reshape(height, width, bpp)
            got = (frame.numpy() * 255.0).round().astype(np.uint8).transpose(1, 2, 0)
            if not np.array_equal(got, source):
                sys.exit(f"FAIL: frame {i} {key} differs from the dataset's {g}.image pixels")
    names = ds.features["observation.state"]["names"]
    if list(names) != joints:
        sys.exit(f"FAIL: observation.state names {names[:3]}..., want {joints[:3]}...")
    print(f"ok: {len(ds)} frames; every task {sorted(tasks)}; observation.state ({want.shape[1]} values, "
          f"names {joints[0]} .. {joints[-1]}) equals the dataset's joint values")
    for g in args.images:
        shape = ds.features[f"observation.images.{g}"]["shape"]
        print(f"ok: every frame's observation.images.{g} is a {shape} image equal to the dataset's pixels")


if __name__ == "__main__":
    main()
