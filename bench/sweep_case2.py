"""A 16-trial Ray Tune sweep over F, tau_s and the learning rate on the quick
Case 2 data (`mtdata demo --case2 --budget quick` writes it), then the best
configuration and the quick budget's own settings each trained with 3 seeds
and scored by held-out command accuracy (`recognize`, method candidates).

usage: sweep_case2.py CASE2_DIR OUT_DIR [--samples 16] [--seeds 3]

CASE2_DIR holds train.parquet and heldout.parquet. Writes OUT_DIR/sweep.csv
(the Tune results frame, best first) and OUT_DIR/summary.json. The CLI is
$MTDATA (default `mtdata` on PATH).
"""

import argparse
import json
import os
import statistics
import subprocess
from pathlib import Path

import ray
from ray import tune
from ray.tune.schedulers import ASHAScheduler

import mtdata
import mtdata.tune

# The quick budget's settings (src/cli/demo_case2/plan.rs): the Case 1 preset, MTGRU here.
QUICK = dict(model="mtgru", optimizer="adam", lr=1e-3, clip=1.0, fast=40, slow=6, until_plateau=300)
STEPS = 4000


def accuracy(train, heldout, out, settings, seed):
    """Held-out command accuracy of one full training (`mtdata` CLI)."""
    mt = os.environ.get("MTDATA", "mtdata")
    args = [mt, "train", str(train), "-o", str(out), "--force", "-q", "--schedule", "batch",
            "--steps", str(STEPS), "--seed", str(seed)]
    for key, value in settings.items():
        args += [f"--{key.replace('_', '-')}", str(value)]
    subprocess.run(args, check=True)
    done = subprocess.run([mt, "recognize", str(out), str(heldout), "--json"],
                          check=True, capture_output=True, text=True)
    return json.loads(done.stdout)["accuracy"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case2", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--seeds", type=int, default=3)
    args = ap.parse_args()
    train, heldout = (args.case2 / "train.parquet").resolve(), (args.case2 / "heldout.parquet").resolve()
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    fixed = {k: v for k, v in QUICK.items() if k not in ("lr", "fast")}
    trainable = tune.with_resources(
        mtdata.tune.trainable(train, heldout=heldout, steps=STEPS, report_every=400, **fixed),
        {"cpu": 1},
    )
    space = {
        "fast": tune.choice([20, 40, 60, 90]),
        "tau_slow": tune.choice([5.0, 10.0, 20.0, 40.0]),
        "lr": tune.loguniform(3e-4, 3e-3),
    }
    path = out / "tune" / "sweep"
    if tune.Tuner.can_restore(str(path)):
        tuner = tune.Tuner.restore(str(path), trainable=trainable)
    else:
        tuner = tune.Tuner(
            trainable,
            param_space=space,
            tune_config=tune.TuneConfig(metric="heldout_rmse", mode="min", num_samples=args.samples,
                                        scheduler=ASHAScheduler(max_t=STEPS // 400, grace_period=2)),
            run_config=tune.RunConfig(name="sweep", storage_path=str(out / "tune")),
        )
    results = tuner.fit()
    frame = results.get_dataframe()
    cols = ["config/fast", "config/tau_slow", "config/lr", "heldout_rmse", "training_loss",
            "gd_steps", "training_iteration"]
    frame[cols].sort_values("heldout_rmse").to_csv(out / "sweep.csv", index=False)
    best = results.get_best_result()
    ray.shutdown()

    best_settings = {**QUICK, **{k: best.config[k] for k in space}}
    rows = {}
    for name, settings in [("quick", QUICK), ("best", best_settings)]:
        accs = [accuracy(train, heldout, out / f"{name}-seed{s}", settings, s) for s in range(args.seeds)]
        rows[name] = {"settings": settings, "accuracy": accs, "mean": statistics.mean(accs)}
        print(name, settings, accs)
    summary = {"best_trial": {"config": best.config, "heldout_rmse": best.metrics["heldout_rmse"]},
               "held_out_command_accuracy": rows}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
