#!/usr/bin/env python3
"""Reproduce a Table II-style comparison of the paper on Case 1.

Runs `mtdata train` for MTRNN and MTGRU, SGD (the paper's, lr 1e-4) and Adam
(lr 1e-3), with Algorithm 1 (30 epochs, the paper's max_iter 2000 and
threshold 1e-3) and the batch schedule (5000 steps), then prints a markdown
table of the final per-sequence RMSE (at the trained alpha 0.9 and in open
loop) and the mean ms per GD step (wall time / steps) that metrics.json records.

Usage: python3 bench/table2.py [--mtdata target/release/mtdata] [--out DIR]
"""

import argparse
import json
import pathlib
import subprocess
import sys

PAPER = {  # Table II: "Prediction Error (RMS after 30 epochs)", "Time per GD (ms)"
    "mtrnn": ("1.6353", "135.66"),
    "mtgru": ("1.5212", "226.26"),
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mtdata", default="target/release/mtdata")
    ap.add_argument("--out", default="table2-runs")
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(exist_ok=True)
    data = out / "c1.parquet"
    subprocess.run([args.mtdata, "synth", "case1", "-o", str(data)], check=True,
                   stdout=subprocess.DEVNULL)
    rows = []
    for model in ["mtrnn", "mtgru"]:
        for opt, lr in [("sgd", "1e-4"), ("adam", "1e-3")]:
            for schedule, budget in [("algorithm1", ["--epochs", "30"]),
                                     ("batch", ["--steps", "5000"])]:
                run = out / f"{model}-{opt}-{schedule}"
                cmd = [args.mtdata, "train", str(data), "--model", model,
                       "--optimizer", opt, "--lr", lr, "--schedule", schedule,
                       *budget, "--force", "-o", str(run)]
                print("$", " ".join(cmd), file=sys.stderr, flush=True)
                subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
                m = json.loads((run / "metrics.json").read_text())
                seqs = m["best"]["sequences"]
                rows.append((model, opt, lr, schedule, m["gd_steps"],
                             " / ".join(f"{s['rmse']:.4f}" for s in seqs),
                             " / ".join(f"{s['rmse_open_loop']:.4f}" for s in seqs),
                             m["ms_per_gd_step"]))
    print("| model | optimizer (lr) | schedule | GD steps | RMSE seq1 / seq2 (alpha 0.9) "
          "| RMSE open loop | ms per GD step | paper: RMS, ms per GD |")
    print("|---|---|---|---|---|---|---|---|")
    for model, opt, lr, schedule, steps, rmse, rmse_open, ms in rows:
        rms, paper_ms = PAPER[model]
        print(f"| {model.upper()} | {opt} ({lr}) | {schedule} | {steps} | {rmse} | {rmse_open} "
              f"| {ms:.3f} | {rms}, {paper_ms} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
