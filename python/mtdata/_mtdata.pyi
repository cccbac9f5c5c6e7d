"""Type stubs of the compiled part of mtdata (``mtdata._mtdata``)."""

from os import PathLike
from pathlib import Path
from typing import Any, Literal, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

StrPath = str | PathLike[str]

class Error(Exception):
    """Base class of every mtdata error; the message is the CLI's one line."""

class InputError(Error):
    """A recording that cannot be read or aligned, or a command or manifest that does not fit it."""

class LayoutError(Error):
    """A layout that does not parse, or does not match the recording's ports or topics."""

class VocabError(Error):
    """A vocab or encoder that cannot be loaded, or a command it cannot encode."""

class DatasetError(Error):
    """A dataset file that cannot be read: not Parquet, missing columns, or a bad footer."""

class OutputError(Error):
    """An output that is refused (it exists, or would overwrite an input) or cannot be written."""

class SettingsError(Error):
    """An argument out of range or not one of the choices."""

class RunError(Error):
    """A run folder that cannot be used as asked (holds another run, has no checkpoint, is no run folder)."""

class Table:
    """A dataset: one row per aligned step. Implements ``__arrow_c_stream__``."""

    def __arrow_c_stream__(self, requested_schema: object | None = None) -> object: ...
    def __len__(self) -> int: ...
    @property
    def num_rows(self) -> int: ...
    @property
    def num_columns(self) -> int: ...
    @property
    def column_names(self) -> list[str]: ...
    @property
    def sequences(self) -> list[str]: ...
    @property
    def metadata(self) -> dict[str, Any]:
        """The typed ``mtdata.*`` footer: version, layout_name, rate_hz, sources, ..."""
    def write(self, path: StrPath, *, force: bool = False) -> None:
        """Writes the file ``mtdata ingest`` writes, atomically."""
    def values(self, sequence: str) -> npt.NDArray[np.float64]:
        """One sequence's channel values, shape (steps, channels): what ``Run.predict`` takes."""

Data = Table | StrPath

class Run:
    """A trained run folder (``mtdata train -o``) with its best (or last) weights loaded."""

    @staticmethod
    def load(dir: StrPath, *, last: bool = False) -> Run: ...
    @property
    def dir(self) -> Path: ...
    @property
    def kind(self) -> Literal["mtrnn", "mtgru"]: ...
    @property
    def alpha(self) -> float: ...
    @property
    def channels(self) -> list[str]: ...
    @property
    def sequences(self) -> list[str]: ...
    @property
    def model(self) -> dict[str, npt.NDArray[np.float32]]:
        """The weights by name, as model.safetensors holds them."""
    @property
    def metrics(self) -> dict[str, Any]:
        """metrics.json."""
    def evaluate(self, data: Data) -> dict[str, Any]:
        """What ``mtdata eval --json`` prints."""
    def to_onnx(self, path: StrPath, *, sequence: bool = False, force: bool = False) -> None:
        """Writes the ONNX step model ``mtdata export onnx`` writes (``sequence=True``: the whole-sequence Scan model)."""
    def predictions(self, data: Data) -> Table:
        """What ``mtdata eval --predictions`` writes."""
    def predict(
        self,
        array: npt.NDArray[np.float64],
        *,
        sequence: str | None = None,
        alpha: float | None = None,
    ) -> npt.NDArray[np.float64]:
        """Row 0 the first frame, row t the prediction of frame t (data units)."""
    def generate(
        self,
        sequence: str,
        *,
        steps: int | None = None,
        alpha: float = 1.0,
        command: str | None = None,
        dataset: Data | None = None,
    ) -> Table:
        """What ``mtdata generate`` writes."""
    def recognize(
        self,
        data: Data,
        *,
        observed: float = 0.5,
        method: Literal["candidates", "nearest", "output", "raw-nearest", "raw-per-slot"] | None = None,
        candidates: Literal["train", "vocab", "grid"] = "train",
        iterations: int = 300,
        lr: float = 0.05,
        prior: float = 1.0,
    ) -> dict[str, Any]:
        """What ``mtdata recognize --json`` prints."""
    def activity(
        self,
        data: Data,
        *,
        sequences: Sequence[str] | None = None,
        components: int = 3,
        alpha: float | None = None,
    ) -> Table:
        """What ``mtdata activity`` writes."""

def train(
    data: Data,
    out: StrPath,
    *,
    resume: bool = False,
    force: bool = False,
    preset: Literal["case1", "case2"] = "case1",
    config: StrPath | None = None,
    checkpoint_every: float = 60.0,
    channels: Sequence[str] | None = None,
    **settings: Any,
) -> Run:
    """``mtdata train``; settings are config.toml's keys. Releases the GIL; Ctrl-C saves and raises."""

class Vocab:
    """A command vocabulary (Table III by default)."""

    @staticmethod
    def table3() -> Vocab: ...
    @staticmethod
    def load(path: StrPath) -> Vocab: ...
    @staticmethod
    def init(path: StrPath, *, force: bool = False) -> Vocab: ...
    @property
    def path(self) -> Path | None: ...
    @property
    def name(self) -> str: ...
    @property
    def slots(self) -> list[str]:
        """The slots' names in description order: ``["verb", "noun"]`` for Table III."""
    def words(self, slot: str) -> list[tuple[str, float]]:
        """The words of one slot and their values, in file order."""
    @property
    def verbs(self) -> list[tuple[str, float]]: ...
    @property
    def nouns(self) -> list[tuple[str, float]]: ...
    def encode(self, text: str, *, strict: bool = False) -> tuple[float, ...]:
        """One value per slot: ``(verb, noun)`` for Table III."""
    def decode(self, *values: float) -> str:
        """The nearest word of each slot, e.g. ``decode(0.71, 0.19) == "grasp ball"``."""
    def add(self, slot: str, phrase: str, value: float) -> str:
        """Adds a word to a slot ("verb", "noun", or a slot the file declares)."""
    def set(self, phrase: str, value: float) -> str: ...
    def remove(self, phrase: str) -> str: ...
    def rename(self, old: str, new: str) -> str: ...
    def alias(self, alias: str, target: str) -> str: ...

def synth_case1() -> Table:
    """The paper's Case 1 data, as ``mtdata synth case1``."""

def synth_icub(
    out: StrPath,
    *,
    verbs: Sequence[str] | None = None,
    objects: Sequence[str] | None = None,
    locations: int = 6,
    repeats: int = 1,
    seed: int = 0,
    vocab: StrPath | None = None,
    format: Literal["yarp", "ros2-mcap", "ros1"] = "yarp",
    force: bool = False,
    variation: float = 1.0,
) -> list[Path]:
    """Synthetic iCub demonstrations, as ``mtdata synth icub``; returns the recordings."""

def export_lerobot(
    data: Data,
    out: StrPath,
    *,
    state: Sequence[str] | None = None,
    action: str = "next",
    robot_type: str | None = None,
    task: Literal["command", "transcript"] = "command",
    fps: float | None = None,
    force: bool = False,
) -> dict[str, Any]:
    """A LeRobot v3.0 dataset, as ``mtdata export lerobot``."""

def import_lerobot(path: StrPath, *, vocab: StrPath | None = None) -> Table:
    """A LeRobot v3.0 dataset as a table, as ``mtdata import lerobot``."""

def ingest(
    paths: StrPath | Sequence[StrPath],
    *,
    layout: str | None = None,
    command: str | None = None,
    manifest: StrPath | None = None,
    rate_hz: float | None = None,
    on_gap: Literal["split", "error"] = "split",
    lenient: bool = False,
    vocab: StrPath | None = None,
    encoder: str | None = None,
    strict_words: bool = False,
    reader: Literal["auto", "native", "python"] = "auto",
    stamp: Literal["header", "log"] = "header",
    embed_images: bool = False,
    split: str | None = None,
) -> Table:
    """Recordings (session folders, ROS bags) or array datasets (paired text folders, stacked
    ``.npy``) to one dataset table, as ``mtdata ingest``. ``split`` keeps one split of an array
    dataset; a vocab built from its descriptions is in ``table.metadata["vocab"]``."""

def read_session(
    path: StrPath,
    *,
    layout: str | None = None,
    command: str | None = None,
    manifest: StrPath | None = None,
    rate_hz: float | None = None,
    on_gap: Literal["split", "error"] = "split",
    lenient: bool = False,
    vocab: StrPath | None = None,
    encoder: str | None = None,
    strict_words: bool = False,
    reader: Literal["auto", "native", "python"] = "auto",
    stamp: Literal["header", "log"] = "header",
    embed_images: bool = False,
    split: str | None = None,
) -> Table:
    """One recording in, its sequences out: the per-file reader for Ray or Spark."""

def read_dataset(path: StrPath) -> Table:
    """A dataset Parquet file, or a folder of them (Ray's write_parquet output), as a table."""

def inspect(path: StrPath, *, lenient: bool = False, max_gap_s: float = 0.5) -> dict[str, Any]:
    """What ``mtdata inspect --json`` prints, as a dict."""
