"""Sweeps of `mtdata.train` on Ray Tune: many trainings over one machine or a cluster.

    from ray import tune
    import mtdata.tune
    tuner = tune.Tuner(
        mtdata.tune.trainable("demos.parquet", heldout="heldout.parquet"),
        param_space={"fast": tune.choice([40, 60, 90]), "lr": tune.loguniform(1e-4, 1e-2)},
        tune_config=tune.TuneConfig(metric="heldout_rmse", mode="min", num_samples=8),
    )
    results = tuner.fit()

Each trial is an ordinary mtdata run folder (``run/`` in the trial's folder), trained
``report_every`` GD steps at a time with the batch schedule. After each stretch it reports
``training_loss``, ``heldout_rmse`` (the mean RMSE on ``heldout`` at the run's alpha; the
training data's when no held-out set is given), ``gd_steps``, ``started_at_step`` (0, or the
step a restored trial went on from) and, with ``recognize=True``, ``heldout_accuracy``
(``Run.recognize``'s command accuracy), with the run folder as the ``tune.Checkpoint``. A restored or resumed trial copies its last checkpoint back and goes on
with ``mtdata.train(resume=True)``, which continues to the same bits as an uninterrupted run.
Schedulers that stop trials early (ASHA) stop them between stretches.

Each trial trains on as many threads as the CPUs Ray gave it (``tune.with_resources``), so
concurrent trials do not oversubscribe the machine. The API is Ray Tune's own since Ray 2.41
(``ray.tune.report``, ``tune.get_checkpoint``, ``tune.RunConfig``).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Callable

import mtdata

__all__ = ["trainable", "RUN"]

#: The run folder's name inside a trial's folder.
RUN = "run"


def _threads() -> int:
    import ray

    try:
        cpus = ray.get_runtime_context().get_assigned_resources().get("CPU", 1)
    except Exception:  # outside a Ray worker
        cpus = 1
    return max(1, int(cpus))


def trainable(
    data: str | os.PathLike,
    heldout: str | os.PathLike | None = None,
    *,
    steps: int = 2000,
    report_every: int = 200,
    recognize: bool = False,
    preset: str = "case1",
    **fixed: Any,
) -> Callable[[dict], None]:
    """A Ray Tune function trainable over ``mtdata.train(data, ...)``.

    ``steps`` is the most GD steps a trial trains (``max_t`` for ASHA is
    ``steps // report_every`` reports); ``fixed`` are settings every trial shares
    (config.toml's keys, as ``mtdata.train`` takes them). A trial's ``config`` adds
    the swept settings. The schedule is always ``batch``.
    """
    data = str(Path(data).resolve())
    heldout = str(Path(heldout).resolve()) if heldout is not None else None
    if report_every <= 0 or steps <= 0:
        raise mtdata.SettingsError("steps and report_every must be > 0")

    def train_trial(config: dict) -> None:
        from ray import tune

        settings = {**fixed, **config}
        settings.setdefault("threads", _threads())
        settings["schedule"] = "batch"
        trial_dir = Path(tune.get_context().get_trial_dir())
        run_dir = trial_dir / RUN
        done = 0
        checkpoint = tune.get_checkpoint()
        if checkpoint is not None:
            with checkpoint.as_directory() as saved:
                if run_dir.exists():
                    shutil.rmtree(run_dir)
                shutil.copytree(saved, run_dir)
            done = int(mtdata.Run.load(run_dir, last=True).metrics["gd_steps"])
        started = done
        while done < steps:
            target = min(done + report_every, steps)
            if done == 0:
                run = mtdata.train(data, run_dir, force=True, preset=preset, **{**settings, "steps": target})
            else:
                run = mtdata.train(data, run_dir, resume=True, steps=target, threads=settings["threads"])
            done = target
            metrics = {**_metrics(run, heldout or data, recognize), "started_at_step": started}
            with tempfile.TemporaryDirectory() as staging:
                # Ray copies the checkpoint folder; a copy keeps the trial's
                # own run folder writable for the next stretch.
                shutil.copytree(run_dir, Path(staging) / RUN)
                tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(Path(staging) / RUN))

    train_trial.__name__ = "mtdata_train"
    return train_trial


def _metrics(run: "mtdata.Run", heldout: str, recognize: bool) -> dict:
    metrics = run.metrics
    last = metrics.get("last") or {}
    out = {
        "gd_steps": int(metrics["gd_steps"]),
        "training_loss": float(last.get("loss", metrics.get("best_loss", float("nan")))),
        "heldout_rmse": float(run.evaluate(heldout)["mean_rmse"]),
        "run": str(run.dir),
    }
    if recognize:
        acc = run.recognize(heldout).get("accuracy")
        out["heldout_accuracy"] = float("nan") if acc is None else float(acc)
    return out
