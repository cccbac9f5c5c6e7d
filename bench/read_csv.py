"""Times pandas.read_csv and polars.read_csv on a yarpdatadumper data.log.

Called by `mtdata bench parse --compare` on the file it just parsed, so the
figures come from the same run on the same machine. Prints one JSON object:
{"pandas": {"median_s": ..., "runs_s": [...]}, "polars": {...}, "rows": N}.
A library that is not installed is reported as {"error": "..."}.
"""

import json
import statistics
import sys
import time


def time_runs(read, repeats):
    runs = []
    rows = None
    for _ in range(repeats):
        start = time.perf_counter()
        frame = read()
        runs.append(time.perf_counter() - start)
        rows = len(frame)
    return {"median_s": statistics.median(runs), "runs_s": runs, "rows": rows}


def main():
    path, repeats = sys.argv[1], int(sys.argv[2])
    out = {}
    try:
        import pandas

        out["pandas"] = time_runs(
            lambda: pandas.read_csv(path, sep=" ", header=None, engine="c"), repeats
        )
        out["pandas"]["version"] = pandas.__version__
    except Exception as e:  # report, never hide, a missing or failing reader
        out["pandas"] = {"error": repr(e)}
    try:
        import polars

        out["polars"] = time_runs(
            lambda: polars.read_csv(path, separator=" ", has_header=False), repeats
        )
        out["polars"]["version"] = polars.__version__
        out["polars"]["threads"] = polars.thread_pool_size()
    except Exception as e:
        out["polars"] = {"error": repr(e)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
