"""Ingest through Python against the CLI, and Ray against a CLI loop.

    python3 bench/python_ingest.py session  [--mb 100] [--rounds 5]
    python3 bench/python_ingest.py ray      [--sessions 200] [--rounds 3]

`session`: writes a four-port yarpdatadumper session (head 6, torso 3 and
both arms 16 joints, 100 Hz) of about --mb MB, then times, alternating,
`mtdata ingest S -o cli.parquet` (the release CLI, wall time of the process)
and `mtdata.ingest(S).write(...)` in this process (the call and the write).
`ray`: writes --sessions synthetic iCub sessions (`mtdata synth icub`), then
times a sequential shell loop of `mtdata ingest` (one file per session)
against `mtdata.ray.read_sessions(...).write_parquet(...)` on a local Ray
with 2 CPUs (ray.init timed apart). Prints medians and the ratio.
"""

import argparse
import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CLI = os.environ.get("MTDATA_BIN", str(REPO / "target" / "release" / "mtdata"))
COMMAND = "grasp the ball"
PORTS = [("head", 6), ("torso", 3), ("left_arm", 16), ("right_arm", 16)]


def write_session(root: Path, mb: float) -> Path:
    session = root / "big-session"
    rate_hz = 100.0
    t0 = 1_489_817_504.0
    bytes_per_s = sum(int(rate_hz) * (22 + 11 * width) for _, width in PORTS)
    seconds = mb * 1e6 / bytes_per_s
    steps = int(seconds * rate_hz)
    for name, width in PORTS:
        folder = session / name / name
        folder.mkdir(parents=True)
        (folder / "info.log").write_text(
            f"Type: Bottle;\n[{t0:.6f}] /icubSim/{name}/state:o [connected]\n"
        )
        with open(folder / "data.log", "w") as f:
            for k in range(steps):
                t = t0 + k / rate_hz + 0.0003 * math.sin(k)
                values = " ".join(f"{10 * math.sin(0.01 * k + j):.6f}" for j in range(width))
                f.write(f"{k} {t:.6f} {values}\n")
    size = sum(p.stat().st_size for p in session.rglob("data.log"))
    print(f"session: {size / 1e6:.1f} MB of data.log, {steps} samples per port, {seconds:.0f} s")
    return session


def median_ms(samples):
    return statistics.median(samples) * 1e3


def bench_session(args):
    import mtdata

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        session = write_session(tmp, args.mb)
        cli_s, py_s = [], []
        for _ in range(args.rounds):
            start = time.perf_counter()
            subprocess.run(
                [CLI, "ingest", str(session), "--command", COMMAND, "-o", str(tmp / "cli.parquet"), "--force"],
                check=True, capture_output=True,
            )
            cli_s.append(time.perf_counter() - start)
            start = time.perf_counter()
            mtdata.ingest(session, command=COMMAND).write(tmp / "py.parquet", force=True)
            py_s.append(time.perf_counter() - start)
        same = (tmp / "cli.parquet").read_bytes() == (tmp / "py.parquet").read_bytes()
        print(f"rounds: {args.rounds}; outputs byte-identical: {same}")
        print(f"CLI    median {median_ms(cli_s):8.1f} ms  (all: {', '.join(f'{s*1e3:.0f}' for s in cli_s)})")
        print(f"Python median {median_ms(py_s):8.1f} ms  (all: {', '.join(f'{s*1e3:.0f}' for s in py_s)})")
        print(f"Python / CLI: {statistics.median(py_s) / statistics.median(cli_s):.3f}")


def bench_ray(args):
    import ray

    import mtdata.ray

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        demos = tmp / "demos"
        # 5 verbs x 5 objects x 4 locations x 2 repeats = 200 sessions.
        subprocess.run(
            [CLI, "synth", "icub", "-o", str(demos), "--verbs", "lift,push,grasp,touch,pull",
             "--objects", "ball,car,cup,bus,hammer", "--locations", "4", "--repeats", "2"],
            check=True, capture_output=True,
        )
        sessions = sorted(str(p) for p in demos.iterdir() if p.is_dir())[: args.sessions]
        print(f"sessions: {len(sessions)}")
        start = time.perf_counter()
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="ERROR")
        init_s = time.perf_counter() - start
        loop_s, ray_s = [], []
        for r in range(args.rounds):
            out = tmp / f"loop{r}"
            out.mkdir()
            start = time.perf_counter()
            for s in sessions:
                subprocess.run([CLI, "ingest", s, "-o", str(out / (Path(s).name + ".parquet"))],
                               check=True, capture_output=True)
            loop_s.append(time.perf_counter() - start)
            start = time.perf_counter()
            mtdata.ray.read_sessions(sessions).write_parquet(str(tmp / f"ray{r}"))
            ray_s.append(time.perf_counter() - start)
        ray.shutdown()
        print(f"ray.init: {init_s * 1e3:.0f} ms (once per program)")
        print(f"CLI loop median {median_ms(loop_s):8.0f} ms  (all: {', '.join(f'{s*1e3:.0f}' for s in loop_s)})")
        print(f"Ray      median {median_ms(ray_s):8.0f} ms  (all: {', '.join(f'{s*1e3:.0f}' for s in ray_s)})")
        print(f"CLI loop / Ray: {statistics.median(loop_s) / statistics.median(ray_s):.2f}x;"
              f" with ray.init: {statistics.median(loop_s) / (statistics.median(ray_s) + init_s):.2f}x")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="what", required=True)
    s = sub.add_parser("session")
    s.add_argument("--mb", type=float, default=100)
    s.add_argument("--rounds", type=int, default=5)
    r = sub.add_parser("ray")
    r.add_argument("--sessions", type=int, default=200)
    r.add_argument("--rounds", type=int, default=3)
    args = p.parse_args()
    if not Path(CLI).exists():
        sys.exit(f"no release CLI at {CLI}: run `cargo build --release` (or set MTDATA_BIN)")
    bench_session(args) if args.what == "session" else bench_ray(args)


if __name__ == "__main__":
    main()
