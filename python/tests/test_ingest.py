"""mtdata.ingest and friends against the CLI: the same dataset, file for file."""

import json
import subprocess
import sys
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import mtdata
from conftest import REPO, run_cli

ROS_LAYOUT = REPO / "data" / "layouts" / "ros-example.toml"


def same_dataset(a: Path, b: Path):
    """Two dataset files hold the same rows and the same footer."""
    ta, tb = pq.read_table(a), pq.read_table(b)
    assert ta.schema.names == tb.schema.names
    assert ta.equals(tb)
    meta = lambda p: {k: v for k, v in pq.ParquetFile(p).metadata.metadata.items() if k != b"ARROW:schema"}
    assert meta(a) == meta(b)


def test_the_fixture_gives_433_rows_and_48_columns(fixture_session):
    t = mtdata.ingest(str(fixture_session), command="grasp the ball")
    assert (t.num_rows, t.num_columns, len(t)) == (433, 48, 433)
    assert "433 rows x 48 columns" in repr(t)
    assert pa.table(t).shape == (433, 48)
    assert t.metadata["layout_name"] == "icub43"
    assert t.metadata["rate_hz"] == 10.0
    assert t.metadata["command_columns"] == ["command.verb", "command.noun"]


def test_python_and_cli_write_the_same_file_for_the_fixture(fixture_session, tmp_path):
    cli = tmp_path / "cli.parquet"
    py = tmp_path / "py.parquet"
    run_cli("ingest", fixture_session, "--command", "grasp the ball", "-o", cli)
    mtdata.ingest([fixture_session], command="grasp the ball").write(py)
    same_dataset(cli, py)
    assert cli.read_bytes() == py.read_bytes()
    # And reading it back gives the same table.
    back = mtdata.read_dataset(py)
    assert pa.table(back).equals(pa.table(mtdata.ingest(fixture_session, command="grasp the ball")))


def test_python_and_cli_give_the_same_dataset_for_a_ros_bag(tmp_path):
    subprocess.run(
        [sys.executable, str(REPO / "tests" / "py" / "make_bags.py"), str(tmp_path)], check=True
    )
    for bag in [tmp_path / "bag" / "rec.bag", tmp_path / "mcap" / "rec"]:
        cli = tmp_path / f"cli-{bag.parent.name}.parquet"
        py = tmp_path / f"py-{bag.parent.name}.parquet"
        run_cli("ingest", bag, "--layout", ROS_LAYOUT, "-o", cli)
        mtdata.read_session(bag, layout=str(ROS_LAYOUT)).write(py)
        same_dataset(cli, py)


def test_write_refuses_an_existing_file_without_force(fixture_session, tmp_path):
    t = mtdata.ingest(fixture_session, command="grasp the ball")
    out = tmp_path / "x.parquet"
    t.write(out)
    with pytest.raises(mtdata.OutputError, match="force=True"):
        t.write(out)
    t.write(out, force=True)


def test_inspect_reads_datasets_sessions_and_bags(fixture_session, tmp_path):
    ports = mtdata.inspect(fixture_session)
    assert len(ports["streams"]) >= 4
    t = mtdata.ingest(fixture_session, command="grasp the ball")
    t.write(tmp_path / "x.parquet")
    info = mtdata.inspect(tmp_path / "x.parquet")
    assert [s["steps"] for s in info["sequences"]] == [39, 394]
    assert info["rate_hz"] == 10.0


def test_camera_frames_reach_arrow_and_match_the_cli(tmp_path):
    run_cli("synth", "icub", "-q", "-o", tmp_path / "s", "--verbs", "lift", "--nouns", "ball",
            "--locations", "1", "--repeats", "1", "--camera")
    session = tmp_path / "s" / "lift-ball-az+0.0-r0"
    cli = tmp_path / "cli.parquet"
    run_cli("ingest", session, "--layout", "icub43-cam", "--embed-images", "-o", cli)
    t = mtdata.ingest(session, layout="icub43-cam", embed_images=True)
    t.write(tmp_path / "py.parquet")
    same_dataset(cli, tmp_path / "py.parquet")
    arrow = pa.table(t)
    assert t.column_names[-3:] == ["cam.stamp_ns", "cam.frame", "cam.image"]
    assert t.num_columns == arrow.num_columns == 51
    assert arrow["cam.frame"][0].as_py().startswith("cam/left/")
    assert arrow["cam.image"][0].as_py()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(mtdata.DatasetError, match="embed_images=True"):
        mtdata.export_lerobot(mtdata.ingest(session, layout="icub43-cam"), tmp_path / "lr")


def test_ingest_warns_of_the_gap_splits_the_cli_reports(fixture_session):
    """The CLI prints each gap split; Python said nothing. Now a UserWarning
    says where, in seconds into the recording."""
    with pytest.warns(UserWarning, match=r"2 sequences kept; gap in /icub.* at [0-9.]+ s into the recording"):
        t = mtdata.ingest(fixture_session, command="grasp the ball")
    assert t.num_rows == 433


def test_a_path_of_the_wrong_kind_says_what_it_is(fixture_session, tmp_path):
    with pytest.raises(mtdata.DatasetError, match="is a yarp session; DATASET wants a dataset file"):
        mtdata.read_dataset(fixture_session)
    t = mtdata.ingest(fixture_session, command="grasp the ball")
    t.write(tmp_path / "d.parquet")
    with pytest.raises(mtdata.InputError, match="is a dataset file; INPUT wants a recording"):
        mtdata.ingest(tmp_path / "d.parquet", command="grasp the ball")


def test_an_array_dataset_ingests_by_split_as_the_cli_does(tmp_path):
    """The paired-folder dataset numpy writes: each split's table equals the
    CLI's file, keeps its split, and carries the vocab built from every split."""
    data = tmp_path / "pd"
    subprocess.run(
        [sys.executable, str(REPO / "tests" / "py" / "make_arrays_dataset.py"), "paired", str(data)],
        check=True,
    )
    for split, n in [("train", 72), ("test", 36)]:
        t = mtdata.ingest(str(data), split=split)
        assert len(t.sequences) == n
        assert "split" in t.column_names
        assert set(pa.table(t).column("split").to_pylist()) == {split}
        assert 'scarlet = "red"' in t.metadata["vocab"]
        py = tmp_path / f"py-{split}.parquet"
        cli = tmp_path / f"cli-{split}.parquet"
        t.write(py)
        run_cli("ingest", data, "--split", split, "-o", cli)
        same_dataset(py, cli)
    with pytest.raises(mtdata.InputError, match="no split `dev`; the dataset's splits are test, train"):
        mtdata.ingest(str(data), split="dev")


def test_three_word_sentences_train_and_are_recognised_slot_by_slot(tmp_path):
    """The 3-slot paired dataset, all through Python: ingest each split with a
    layout that names the slots, train an MTGRU, and recognise the test split
    at 90% or better on every slot, no worse than the raw-motion neighbour."""
    data = tmp_path / "pd"
    subprocess.run(
        [sys.executable, str(REPO / "tests" / "py" / "make_arrays_dataset.py"), "paired", str(data), "--words", "3"],
        check=True,
    )
    layout = tmp_path / "three.toml"
    shipped = (REPO / "data" / "layouts" / "paired.toml").read_text()
    layout.write_text(shipped.replace('# slots = ["verb", "noun"]', 'slots = ["verb", "colour", "manner"]'))
    train = mtdata.ingest(str(data), layout=str(layout), split="train")
    assert [c for c in train.column_names if c.startswith("command.")] == [
        "command.verb", "command.colour", "command.manner"]
    vocab = tmp_path / "vocab.toml"
    vocab.write_text(train.metadata["vocab"])
    assert mtdata.Vocab.load(vocab).slots == ["verb", "colour", "manner"]
    test = mtdata.ingest(str(data), layout=str(layout), split="test", vocab=vocab)
    train.write(tmp_path / "train.parquet")
    test.write(tmp_path / "test.parquet")
    run = mtdata.train(
        tmp_path / "train.parquet", tmp_path / "run", model="mtgru", fast=40, slow=6,
        optimizer="adam", lr=1e-3, schedule="batch", steps=1500,
    )
    got = run.recognize(tmp_path / "test.parquet")
    raw = run.recognize(tmp_path / "test.parquet", method="raw-nearest")
    assert got["slots"] == ["verb", "colour", "manner"]
    for slot in got["slots"]:
        key = f"{slot}_accuracy"
        assert got[key] >= 0.9, (slot, got[key])
        assert got[key] >= raw[key], (slot, got[key], raw[key])
    # The CLI reads the same run the same way.
    done = run_cli("recognize", tmp_path / "run", tmp_path / "test.parquet", "--json")
    assert json.loads(done.stdout)["colour_accuracy"] == got["colour_accuracy"]
