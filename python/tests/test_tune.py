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
