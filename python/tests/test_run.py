"""mtdata.train, mtdata.Run and friends against the CLI: the same runs, numbers and files."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pyarrow.parquet as pq
import pytest
from safetensors import safe_open
from safetensors.numpy import load_file

import mtdata
from conftest import REPO, run_cli

# A few hundred fast batch steps: seconds, not minutes.
SMALL = dict(schedule="batch", optimizer="adam", lr=1e-2, steps=40, fast=12, slow=3, threads=1)


@pytest.fixture(scope="module")
def case1(tmp_path_factory):
    path = tmp_path_factory.mktemp("case1") / "c1.parquet"
    mtdata.synth_case1().write(path)
    return path


@pytest.fixture(scope="module")
def trained(case1, tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "run"
    run = mtdata.train(case1, out, **SMALL)
    return case1, out, run


def test_synth_case1_is_the_cli_file(case1, tmp_path):
    cli = tmp_path / "cli.parquet"
    run_cli("synth", "case1", "-o", cli)
    assert cli.read_bytes() == case1.read_bytes()


def same_checkpoint(a, b):
    """Two last.safetensors hold the same tensors and the same metadata but the wall time."""
    assert {k: v for k, v in load_file(str(a)).items()}.keys() == load_file(str(b)).keys()
    for name, array in load_file(str(a)).items():
        np.testing.assert_array_equal(array, load_file(str(b))[name], err_msg=name)
    meta = lambda p: {k: v for k, v in safe_open(str(p), "np").metadata().items() if k != "wall_ms"}
    assert meta(a) == meta(b)


def test_train_writes_the_run_the_cli_writes(trained, tmp_path):
    case1, out, run = trained
    cli = tmp_path / "cli-run"
    flags = [f"--{k.replace('_', '-')}={v}" for k, v in SMALL.items()]
    run_cli("train", case1, "-o", cli, *flags)
    for name in ("model.safetensors", "config.toml", "source.json"):
        assert (out / name).read_bytes() == (cli / name).read_bytes(), name
    same_checkpoint(out / "last.safetensors", cli / "last.safetensors")
    assert run.kind == "mtrnn" and run.sequences == ["seq1", "seq2"]
    assert run.metrics["gd_steps"] == 40 and run.metrics["finished"]


def test_model_weights_are_the_safetensors_tensors(trained):
    _, out, run = trained
    want = load_file(str(out / "model.safetensors"))
    got = run.model
    assert set(got) == set(want) and "slow_init" in got
    for name, array in want.items():
        assert got[name].dtype == np.float32
        np.testing.assert_array_equal(got[name], array, err_msg=name)


def test_numpy_predictions_match_mtdata_eval(trained, tmp_path):
    case1, out, run = trained
    pred = tmp_path / "pred.parquet"
    done = run_cli("eval", out, case1, "--predictions", pred, "--json")
    table = mtdata.read_dataset(case1)
    cli = pq.read_table(pred).to_pandas()
    for seq in table.sequences:
        want = cli[cli.sequence == seq][run.channels].to_numpy()
        got = run.predict(table.values(seq), sequence=seq)
        np.testing.assert_array_equal(got, want, err_msg=seq)
        # From the zero slow state the predictions differ: the state matters.
        assert not np.array_equal(run.predict(table.values(seq)), want)
    assert run.evaluate(table) == json.loads(done.stdout)
    assert pq.read_table(pred).equals(pq.read_table(write(run.predictions(case1), tmp_path / "p.parquet")))


def write(table, path):
    table.write(path)
    return path


def test_generate_and_activity_are_the_cli_files(trained, tmp_path):
    case1, out, run = trained
    cli = tmp_path / "gen-cli.parquet"
    run_cli("generate", out, "--sequence", "seq2", "--steps", "50", "-o", cli)
    py = write(run.generate("seq2", steps=50), tmp_path / "gen-py.parquet")
    assert cli.read_bytes() == py.read_bytes()
    cli = tmp_path / "act-cli.parquet"
    run_cli("activity", out, case1, "--components", "2", "-o", cli)
    py = write(run.activity(case1, components=2), tmp_path / "act-py.parquet")
    assert cli.read_bytes() == py.read_bytes()


@pytest.fixture(scope="module")
def icub(tmp_path_factory):
    """8 synthetic iCub demonstrations, ingested."""
    tmp = tmp_path_factory.mktemp("icub")
    demos = mtdata.synth_icub(
        tmp / "demos", verbs=["lift", "push"], objects=["ball", "car"], locations=1, repeats=2
    )
    assert len(demos) == 8 and all(os.path.isdir(p) for p in demos)
    data = tmp / "train.parquet"
    mtdata.ingest(demos).write(data)
    return data


def test_recognize_is_what_the_cli_prints(icub, tmp_path):
    data = icub
    run = mtdata.train(data, tmp_path / "run", preset="case2", fast=16, slow=4, **{
        k: v for k, v in SMALL.items() if k not in ("fast", "slow")
    })
    done = run_cli("recognize", tmp_path / "run", data, "--iterations", "10", "--json")
    assert run.recognize(data, iterations=10) == json.loads(done.stdout)
    raw = run.recognize(mtdata.read_dataset(data), method="raw-nearest")
    assert raw["method"] == "raw-nearest" and raw["commands_judged"] == 8


def test_train_refuses_what_the_cli_refuses(trained, tmp_path):
    case1, out, _ = trained
    with pytest.raises(mtdata.RunError, match="already holds a run; continue it with resume=True, replace it with force=True"):
        mtdata.train(case1, out, **SMALL)
    with pytest.raises(mtdata.SettingsError, match="invalid lr=-1: must be a finite number > 0"):
        mtdata.train(case1, tmp_path / "r", lr=-1.0)
    # A setting the schedule does not use is refused, not ignored.
    with pytest.raises(mtdata.SettingsError, match='invalid steps=100: must be given with schedule="batch" only'):
        mtdata.train(case1, tmp_path / "r", steps=100)
    with pytest.raises(mtdata.SettingsError, match="unknown field `learning_rate`"):
        mtdata.train(case1, tmp_path / "r", learning_rate=1e-3)
    with pytest.raises(mtdata.SettingsError, match=r"write it with table.write\(PATH\)"):
        mtdata.train(mtdata.synth_case1(), tmp_path / "r")
    with pytest.raises(mtdata.RunError, match="not a trained run folder"):
        mtdata.Run.load(tmp_path)
    assert not (tmp_path / "r").exists()


INTERRUPTED = """
import sys, mtdata
try:
    mtdata.train(sys.argv[1], sys.argv[2], checkpoint_every=0.2, **{SMALL!r} | dict(steps=100000))
except KeyboardInterrupt as e:
    print("interrupted:", e)
    sys.exit(130)
"""


def signalled(script, case1, out, sig):
    """Runs `script` (a training of case1 into out) in a child, sends `sig` once
    the first checkpoint exists; returns the child, its output and the GD steps
    its interrupted run saved."""
    child = subprocess.Popen(
        [sys.executable, "-c", script.format(SMALL=SMALL), str(case1), str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    deadline = time.monotonic() + 120
    while not (out / "last.safetensors").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    child.send_signal(sig)
    stdout, stderr = child.communicate(timeout=120)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["stopped"]["reason"] == "interrupted", stderr
    steps = metrics["gd_steps"]
    assert 0 < steps < 100000
    return child, stdout, stderr, steps


def test_ctrl_c_saves_the_run_and_resume_continues_it(case1, tmp_path):
    out = tmp_path / "run"
    child, stdout, stderr, steps = signalled(INTERRUPTED, case1, out, signal.SIGINT)
    assert child.returncode == 130, stderr
    assert "interrupted after" in stdout and "resume=True" in stdout
    # Resumed to a few more steps, it matches a run that was never stopped.
    resumed = mtdata.train(case1, out, resume=True, steps=steps + 5)
    straight = mtdata.train(case1, tmp_path / "straight", **SMALL | dict(steps=steps + 5))
    assert resumed.metrics["gd_steps"] == steps + 5
    assert (out / "model.safetensors").read_bytes() == (tmp_path / "straight" / "model.safetensors").read_bytes()
    same_checkpoint(out / "last.safetensors", tmp_path / "straight" / "last.safetensors")
    assert straight.kind == "mtrnn"


TERMINATED = """
import sys, mtdata
try:
    mtdata.train(sys.argv[1], sys.argv[2], checkpoint_every=0.2, **{SMALL!r} | dict(steps=100000))
except SystemExit as e:
    print("exit:", e.code)
    raise
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_and_sighup_save_the_run_and_raise_system_exit(case1, tmp_path, sig):
    """Python's default for SIGTERM and SIGHUP ends the process unsaved; train
    saves first, then raises SystemExit(128 + the signal)."""
    out = tmp_path / "run"
    handler = signal.getsignal(signal.SIGTERM)
    child, stdout, stderr, steps = signalled(TERMINATED, case1, out, sig)
    assert child.returncode == 128 + sig, stderr
    assert f"exit: {128 + sig}" in stdout
    assert "interrupted after" in stderr and "resume=True" in stderr
    resumed = mtdata.train(case1, out, resume=True, steps=steps + 5)
    straight = mtdata.train(case1, tmp_path / "straight", **SMALL | dict(steps=steps + 5))
    assert resumed.metrics["gd_steps"] == steps + 5
    same_checkpoint(out / "last.safetensors", tmp_path / "straight" / "last.safetensors")
    # The handler is the caller's again once train returns.
    assert signal.getsignal(signal.SIGTERM) == handler


def test_vocab_encodes_edits_and_decodes_as_the_cli(tmp_path):
    table3 = mtdata.Vocab.table3()
    assert table3.encode("grasp the ball") == (0.7, 0.2)
    done = run_cli("vocab", "encode", "grasp the ball")
    assert [float(x) for x in done.stdout.split()[:2]] == [0.7, 0.2]
    assert table3.decode(0.71, 0.19) == "grasp ball"
    path = tmp_path / "v.toml"
    vocab = mtdata.Vocab.init(path)
    assert "box" in vocab.add("noun", "box", 0.95)
    assert vocab.encode("grasp the box") == (0.7, 0.95)
    assert mtdata.Vocab.load(path).encode("grasp the box") == (0.7, 0.95)
    with pytest.raises(mtdata.VocabError):
        vocab.add("noun", "crate", 0.95)  # the value is taken
    with pytest.raises(mtdata.VocabError):
        table3.encode("grasp the zebra", strict=True)
    with pytest.raises(mtdata.OutputError, match="already exists"):
        mtdata.Vocab.init(path)
    with pytest.raises(mtdata.SettingsError, match="cannot be edited"):
        table3.add("verb", "wave", 0.95)


def test_lerobot_export_and_import_are_the_cli_files(icub, tmp_path):
    summary = mtdata.export_lerobot(icub, tmp_path / "py")
    run_cli("export", "lerobot", icub, "-o", tmp_path / "cli")
    assert summary["episodes"] == 8
    files = lambda d: sorted(p.relative_to(d) for p in d.rglob("*") if p.is_file())
    assert files(tmp_path / "py") == files(tmp_path / "cli")
    for f in files(tmp_path / "cli"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    back = tmp_path / "back.parquet"
    run_cli("import", "lerobot", tmp_path / "cli", "-o", back)
    assert write(mtdata.import_lerobot(tmp_path / "py"), tmp_path / "b.parquet").read_bytes() != b""
    assert pq.read_table(back).equals(pq.read_table(tmp_path / "b.parquet"))
