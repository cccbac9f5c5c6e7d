"""mtdata.tune on a local Ray with 2 CPUs: an 8-trial sweep in which ASHA stops
trials early, a restored Tuner that retrains nothing finished, and a best
trial whose run folder `mtdata eval` opens."""

import pytest
import ray
from ray import tune
from ray.tune.schedulers import ASHAScheduler

import mtdata
import mtdata.tune
from conftest import run_cli

# Best first: the later trials are worse, so ASHA has better ones to stop them against.
RATES = [3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5]
REPORTS = 5


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, ignore_reinit_error=True, log_to_driver=False)
    yield
    ray.shutdown()


def test_a_sweep_stops_trials_early_restores_and_leaves_runs(local_ray, tmp_path):
    data = tmp_path / "c1.parquet"
    mtdata.synth_case1().write(data)
    trainable = tune.with_resources(
        mtdata.tune.trainable(data, steps=20 * REPORTS, report_every=20, fast=12, slow=3, optimizer="adam"),
        {"cpu": 1},
    )
    storage = str(tmp_path / "results")

    def tuner():
        return tune.Tuner(
            trainable,
            param_space={"lr": tune.grid_search(RATES)},
            tune_config=tune.TuneConfig(
                metric="heldout_rmse",
                mode="min",
                scheduler=ASHAScheduler(max_t=REPORTS, grace_period=1, reduction_factor=2),
            ),
            run_config=tune.RunConfig(name="sweep", storage_path=storage),
        )

    results = tuner().fit()
    assert len(results) == 8 and not results.errors, results.errors
    reports = sorted(r.metrics["training_iteration"] for r in results)
    print("reports per trial:", reports)
    assert reports[-1] == REPORTS, reports
    assert reports[0] < REPORTS, f"ASHA stopped no trial early: {reports}"
    for r in results:
        assert r.metrics["gd_steps"] == 20 * r.metrics["training_iteration"]

    # The best trial's checkpoint is an ordinary run folder.
    best = results.get_best_result()
    done = run_cli("eval", best.checkpoint.path, data, "--json")
    assert '"mean_rmse"' in done.stdout
    assert mtdata.Run.load(best.checkpoint.path).metrics["gd_steps"] == best.metrics["gd_steps"]

    # Restored, the finished experiment trains nothing again.
    path = f"{storage}/sweep"
    assert tune.Tuner.can_restore(path)
    stamps = {r.path: (r.metrics["training_iteration"], r.metrics["time_total_s"]) for r in results}
    again = tune.Tuner.restore(path, trainable=trainable).fit()
    assert len(again) == 8 and not again.errors
    assert {r.path: (r.metrics["training_iteration"], r.metrics["time_total_s"]) for r in again} == stamps


def test_a_trial_that_fails_resumes_from_its_checkpoint_to_the_same_bits(local_ray, tmp_path):
    """A trial killed after its second report is retried by Ray from its last
    checkpoint (FailureConfig); it ends with the same weights as a trial that
    never failed."""
    import numpy as np
    from safetensors.numpy import load_file

    data = tmp_path / "c1.parquet"
    mtdata.synth_case1().write(data)
    inner = mtdata.tune.trainable(data, steps=100, report_every=20, fast=12, slow=3,
                                  optimizer="adam", lr=1e-2)
    marker = tmp_path / "failed-once"

    def flaky(config):
        from ray import tune as t

        real, seen = t.report, [0]

        def report(metrics, checkpoint=None):
            real(metrics, checkpoint=checkpoint)
            seen[0] += 1
            if config["fail"] and seen[0] == 2 and not marker.exists():
                marker.touch()
                raise RuntimeError("injected failure after the second report")

        t.report = report
        try:
            inner({k: v for k, v in config.items() if k != "fail"})
        finally:
            t.report = real

    results = tune.Tuner(
        tune.with_resources(flaky, {"cpu": 1}),
        param_space={"fail": tune.grid_search([False, True])},
        run_config=tune.RunConfig(name="flaky", storage_path=str(tmp_path / "results"),
                                  failure_config=tune.FailureConfig(max_failures=1)),
    ).fit()
    assert marker.exists(), "the failure was injected"
    assert not results.errors, results.errors
    runs = {r.config["fail"]: load_file(f"{r.checkpoint.path}/last.safetensors") for r in results}
    assert all(r.metrics["gd_steps"] == 100 for r in results)
    started = {r.config["fail"]: r.metrics["started_at_step"] for r in results}
    assert started == {False: 0, True: 40}, "the retry went on from the checkpoint of step 40"
    clean, resumed = runs[False], runs[True]
    assert clean.keys() == resumed.keys()
    for name in clean:
        assert np.array_equal(clean[name], resumed[name]), name


def test_a_sweep_can_report_held_out_recognition(local_ray, tmp_path):
    """recognize=True adds the held-out command accuracy to each report, as
    Run.recognize gives it for the checkpoint."""
    import subprocess
    import sys

    from conftest import REPO

    data = tmp_path / "pd"
    subprocess.run([sys.executable, str(REPO / "tests" / "py" / "make_arrays_dataset.py"), "paired", str(data)],
                   check=True)
    train = mtdata.ingest(str(data), split="train")
    train.write(tmp_path / "train.parquet")
    vocab = tmp_path / "vocab.toml"
    vocab.write_text(train.metadata["vocab"])
    mtdata.ingest(str(data), split="test", vocab=vocab).write(tmp_path / "test.parquet")
    trainable = mtdata.tune.trainable(tmp_path / "train.parquet", heldout=tmp_path / "test.parquet",
                                      steps=40, report_every=20, recognize=True, model="mtgru",
                                      fast=12, slow=3, optimizer="adam", lr=1e-2)
    results = tune.Tuner(
        tune.with_resources(trainable, {"cpu": 1}),
        run_config=tune.RunConfig(name="rec", storage_path=str(tmp_path / "results")),
    ).fit()
    assert not results.errors, results.errors
    (result,) = list(results)
    got = result.metrics["heldout_accuracy"]
    assert 0.0 <= got <= 1.0
    assert got == mtdata.Run.load(result.checkpoint.path).recognize(tmp_path / "test.parquet")["accuracy"]
