"""The nearest-frame pick of `mtdata ingest --layout icub43-cam`, as a user
would write it with pandas and numpy: for each session, read the joint
ports' and the camera's data.log, make the 10 Hz steps over the joints'
common window, pick each step's nearest frame with numpy.searchsorted
(within 50 ms), and check every frame file (stat, and read its header).
No interpolation of the joints, no Parquet: less work than the ingest.

Called by `mtdata bench camera --compare REPEATS SESSION...`; prints one
JSON object {"median_s": ..., "runs_s": [...], "pandas": VERSION}.
"""

import json
import os
import statistics
import sys
import time

import numpy as np
import pandas as pd

PORTS = ["head/head", "torso/torso", "left_arm/left_arm", "right_arm/right_arm"]


def stamps(path, usecols):
    frame = pd.read_csv(path, sep=" ", header=None, usecols=usecols, engine="c")
    return frame


def one(session):
    starts, ends = [], []
    for port in PORTS:
        t = stamps(os.path.join(session, port, "data.log"), [1])[1].to_numpy()
        starts.append(t[0])
        ends.append(t[-1])
    cam_dir = os.path.join(session, "cam/left")
    cam = stamps(os.path.join(cam_dir, "data.log"), [1, 2])
    t_cam = cam[1].to_numpy()
    files = cam[2].tolist()
    for name in files:
        path = os.path.join(cam_dir, name)
        os.stat(path)
        with open(path, "rb") as f:
            if f.read(2) != b"P6":
                raise ValueError(f"{path} is not a PPM")
    steps = np.arange(max(starts), min(ends) + 1e-9, 0.1)
    i = np.clip(np.searchsorted(t_cam, steps), 1, len(t_cam) - 1)
    left, right = t_cam[i - 1], t_cam[i]
    nearest = np.where(steps - left <= right - steps, i - 1, i)
    ok = np.abs(t_cam[nearest] - steps) <= 0.05
    return [files[k] for k in nearest[ok]]


def main():
    repeats = int(sys.argv[1])
    sessions = sys.argv[2:]
    runs = []
    for k in range(repeats + 1):
        start = time.perf_counter()
        for s in sessions:
            one(s)
        if k > 0:
            runs.append(time.perf_counter() - start)
    print(json.dumps({"median_s": statistics.median(runs), "runs_s": runs, "pandas": pd.__version__}))


if __name__ == "__main__":
    main()
