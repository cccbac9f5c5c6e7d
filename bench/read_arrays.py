"""Times numpy.loadtxt and polars.read_csv on a folder of per-sequence
numeric text files (as numpy.savetxt writes them: space separated, no
header), one call per file, as a user loading such a dataset would.

Called by `mtdata bench parse --arrays --compare` on the files it just
read, so the figures come from the same run on the same machine. Prints one
JSON object: {"numpy": {"median_s": ..., "runs_s": [...], "values": N},
"polars": {...}}. A library that is not installed is reported as
{"error": "..."}.
"""

import json
import os
import statistics
import sys
import time


def time_runs(read_one, paths, repeats):
    runs = []
    values = 0
    # One warm-up pass (imports, page cache), then the timed ones.
    for k in range(repeats + 1):
        start = time.perf_counter()
        values = 0
        for p in paths:
            values += read_one(p)
        if k > 0:
            runs.append(time.perf_counter() - start)
    return {"median_s": statistics.median(runs), "runs_s": runs, "values": values}


def main():
    folder, repeats = sys.argv[1], int(sys.argv[2])
    paths = sorted(os.path.join(folder, n) for n in os.listdir(folder) if n.endswith(".txt"))
    out = {"files": len(paths)}
    try:
        import numpy

        out["numpy"] = time_runs(lambda p: numpy.loadtxt(p).size, paths, repeats)
        out["numpy"]["version"] = numpy.__version__
    except Exception as e:  # report, never hide, a missing or failing reader
        out["numpy"] = {"error": repr(e)}
    try:
        import polars

        def polars_one(p):
            # The DataFrame as read_csv returns it (no copy to numpy).
            frame = polars.read_csv(p, separator=" ", has_header=False)
            return frame.height * frame.width

        out["polars"] = time_runs(polars_one, paths, repeats)
        out["polars"]["version"] = polars.__version__
        out["polars"]["threads"] = polars.thread_pool_size()
    except Exception as e:
        out["polars"] = {"error": repr(e)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
