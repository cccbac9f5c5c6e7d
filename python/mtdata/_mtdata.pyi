"""Type stubs of the compiled part of mtdata (``mtdata._mtdata``)."""

from os import PathLike
from typing import Any, Literal, Sequence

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

def ingest(
    paths: StrPath | Sequence[StrPath],
    *,
    layout: str = "icub43",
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
) -> Table:
    """Recordings (session folders, ROS bags) to one dataset table, as ``mtdata ingest``."""

def read_session(
    path: StrPath,
    *,
    layout: str = "icub43",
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
) -> Table:
    """One recording in, its sequences out: the per-file reader for Ray or Spark."""

def read_dataset(path: StrPath) -> Table:
    """A dataset Parquet file as a table."""

def inspect(path: StrPath, *, lenient: bool = False, max_gap_s: float = 0.5) -> dict[str, Any]:
    """What ``mtdata inspect --json`` prints, as a dict."""
