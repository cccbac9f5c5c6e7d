"""Every exception type, raised by a real bad input, with the CLI's message."""

import shutil
import subprocess
import traceback

import pytest

import mtdata
from conftest import cli_path


def cli_error(*args) -> str:
    """The CLI's `error:` line for the same bad input."""
    done = subprocess.run([str(cli_path()), *map(str, args)], capture_output=True, text=True)
    assert done.returncode == 1, done
    line = done.stderr.strip()
    assert line.startswith("error: "), line
    return line.removeprefix("error: ")


def raised(kind, call, *args, **kwargs) -> str:
    with pytest.raises(kind) as info:
        call(*args, **kwargs)
    assert isinstance(info.value, mtdata.Error)
    # The traceback ends in the caller's code: no frame of glue code.
    frames = traceback.extract_tb(info.tb)
    assert all(f.filename == __file__ or "_pytest" in f.filename for f in frames), frames
    return str(info.value)


def broken_session(fixture_session, tmp_path):
    session = tmp_path / "session"
    shutil.copytree(fixture_session, session)
    data = next(session.rglob("data.log"))
    with open(data, "a") as f:
        f.write("12 not a number at all\n")
    return session, data


def test_a_garbage_line_is_an_input_error_naming_the_line(fixture_session, tmp_path):
    session, data = broken_session(fixture_session, tmp_path)
    message = raised(mtdata.InputError, mtdata.ingest, session, command="grasp the ball")
    assert str(data) in message and "line" in message
    assert message == cli_error("ingest", session, "--command", "grasp the ball", "-o", tmp_path / "o.parquet")
    assert not (tmp_path / "o.parquet").exists()


def test_a_missing_input_is_an_input_error(tmp_path):
    message = raised(mtdata.InputError, mtdata.ingest, tmp_path / "nowhere", command="lift the ball")
    assert "nowhere" in message


def test_an_unknown_layout_is_a_layout_error(fixture_session, tmp_path):
    message = raised(mtdata.LayoutError, mtdata.ingest, fixture_session, layout="icub99", command="grasp the ball")
    assert message == cli_error("ingest", fixture_session, "--layout", "icub99", "--command", "grasp the ball", "-o", tmp_path / "o.parquet")


def test_a_command_the_vocab_cannot_encode_is_a_vocab_error(fixture_session, tmp_path):
    message = raised(mtdata.VocabError, mtdata.ingest, fixture_session, command="fly the kite")
    cli = cli_error("ingest", fixture_session, "--command", "fly the kite", "-o", tmp_path / "o.parquet")
    # The same words, each front end naming the setting its way.
    assert message == cli.replace("--vocab", "vocab")
    assert "give vocab with its file" in message


def test_a_file_that_is_not_parquet_is_a_dataset_error(tmp_path):
    junk = tmp_path / "junk.parquet"
    junk.write_bytes(b"not parquet")
    message = raised(mtdata.DatasetError, mtdata.read_dataset, junk)
    assert "junk.parquet" in message


def test_an_existing_output_is_an_output_error(fixture_session, tmp_path):
    t = mtdata.ingest(fixture_session, command="grasp the ball")
    (tmp_path / "x.parquet").write_bytes(b"keep me")
    raised(mtdata.OutputError, t.write, tmp_path / "x.parquet")
    assert (tmp_path / "x.parquet").read_bytes() == b"keep me"
    # The CLI's policy: force replaces only a Parquet file, never an input.
    message = raised(mtdata.OutputError, t.write, tmp_path / "x.parquet", force=True)
    assert "x.parquet" in message
    assert (tmp_path / "x.parquet").read_bytes() == b"keep me"
    t.write(tmp_path / "d.parquet")
    back = mtdata.read_dataset(tmp_path / "d.parquet")
    raised(mtdata.OutputError, back.write, tmp_path / "d.parquet", force=True)


def test_bad_settings_are_settings_errors(fixture_session):
    message = raised(mtdata.SettingsError, mtdata.ingest, fixture_session, command="grasp the ball", on_gap="sometimes")
    assert "on_gap must be one of split, error" in message
    message = raised(mtdata.SettingsError, mtdata.ingest, fixture_session, command="grasp the ball", rate_hz=-1.0)
    assert "rate_hz must be a positive number" in message


def test_a_missing_command_names_the_keyword_where_the_cli_names_the_flag(fixture_session, tmp_path):
    message = raised(mtdata.InputError, mtdata.ingest, fixture_session)
    cli = cli_error("ingest", fixture_session, "-o", tmp_path / "o.parquet")
    assert "--command TEXT" in cli and "--manifest CSV" in cli
    # The library names the settings; each front end words them its own way.
    assert message == cli.replace("--command TEXT", 'command="TEXT"').replace("--manifest CSV", 'manifest="CSV"')
