"""mtdata: robot recordings to aligned, fixed-rate training sequences.

iCub yarpdatadumper sessions and ROS bags become one table per dataset:
one row per aligned step, columns ``sequence``, ``step``, ``stamp_ns``,
``time_s``, ``command`` and one float column per channel. Tables implement
the Arrow PyCapsule stream interface, so ``pyarrow.table(t)``,
``polars.DataFrame(t)`` and DuckDB read them without a copy::

    import mtdata, polars
    t = mtdata.ingest("session/", command="grasp the ball")
    df = polars.DataFrame(t)
    t.write("grasp.parquet")   # the file `mtdata ingest` writes

``mtdata.train(path, "run", model="mtgru", ...)`` trains into a run folder
and ``mtdata.Run.load("run")`` gives its weights as NumPy arrays and the
CLI's eval, generate, recognize and activity as methods. ``mtdata.Vocab``
is the command vocabulary. ``mtdata.ray.read_sessions(paths)`` reads many
recordings with Ray Data.
Every error is an ``mtdata.Error`` with the CLI's one-line message.
"""

from ._mtdata import (
    DatasetError,
    Error,
    InputError,
    LayoutError,
    OutputError,
    Run,
    RunError,
    SettingsError,
    Table,
    Vocab,
    VocabError,
    __version__,
    export_lerobot,
    import_lerobot,
    ingest,
    inspect,
    read_dataset,
    read_session,
    synth_case1,
    synth_icub,
    train,
)

__all__ = [
    "DatasetError",
    "Error",
    "InputError",
    "LayoutError",
    "OutputError",
    "Run",
    "RunError",
    "SettingsError",
    "Table",
    "Vocab",
    "VocabError",
    "__version__",
    "export_lerobot",
    "import_lerobot",
    "ingest",
    "inspect",
    "read_dataset",
    "read_session",
    "synth_case1",
    "synth_icub",
    "train",
]
