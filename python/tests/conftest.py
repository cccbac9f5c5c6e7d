"""Shared fixtures: the mtdata CLI (built by `cargo test`) and the shared recordings."""

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SHARED = REPO.parent / "shared"
FIXTURE = SHARED / "fixtures" / "yarp" / "icubsim-csl-bgm-testss021"


def cli_path() -> Path:
    """The mtdata binary: $MTDATA_BIN, else the one `cargo test` built."""
    if "MTDATA_BIN" in os.environ:
        return Path(os.environ["MTDATA_BIN"])
    for profile in ("debug", "release"):
        path = REPO / "target" / profile / "mtdata"
        if path.exists():
            return path
    pytest.fail("no mtdata binary: run `cargo build` (or set MTDATA_BIN)")


def run_cli(*args, cwd=None) -> subprocess.CompletedProcess:
    """Runs the CLI; fails the test with its stderr when it fails."""
    done = subprocess.run(
        [str(cli_path()), *map(str, args)], cwd=cwd, capture_output=True, text=True
    )
    if done.returncode != 0:
        pytest.fail(f"mtdata {' '.join(map(str, args))} failed:\n{done.stderr}")
    return done


@pytest.fixture(scope="session")
def fixture_session() -> Path:
    if not FIXTURE.is_dir():
        pytest.fail(f"the shared fixture is missing: {FIXTURE} (CI has ../shared beside the clone)")
    return FIXTURE


@pytest.fixture(scope="session")
def synth_sessions(tmp_path_factory) -> list[Path]:
    """24 synthetic iCub sessions written by `mtdata synth icub`."""
    out = tmp_path_factory.mktemp("synth") / "demos"
    run_cli(
        "synth", "icub", "-o", out, "--verbs", "lift,push,grasp",
        "--objects", "ball,car", "--locations", "2", "--repeats", "2",
    )
    sessions = sorted(p for p in out.iterdir() if p.is_dir())
    assert len(sessions) == 24, sessions
    return sessions
