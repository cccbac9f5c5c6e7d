#!/bin/sh
# Runs fuzz targets for SECONDS each, two at a time, at nice 19, with limits
# that expose unbounded allocation and hangs; logs to fuzz/logs/<target>.log.
#
#   fuzz/run.sh SECONDS TARGET... [-- EXTRA_SEED_DIR...]
#
# New inputs go to fuzz/corpus-work/<target>/ (seeded from fuzz/corpus/ and
# fuzz/corpus-raw/), crashes to fuzz/artifacts/<target>/. Fork mode with
# -ignore_crashes keeps a run going after a crash, so each target gets its
# whole time; the last "#N" stats line of a log is its executions.
set -eu
cd "$(dirname "$0")/.."
secs=$1; shift
targets=""
while [ $# -gt 0 ] && [ "$1" != "--" ]; do targets="$targets $1"; shift; done
[ "${1:-}" = "--" ] && shift
extra="$*"
mkdir -p fuzz/logs
run_one() {
    t=$1
    mkdir -p "fuzz/corpus-work/$t" "fuzz/artifacts/$t" "fuzz/corpus/$t" "fuzz/corpus-raw/$t"
    seeds="fuzz/corpus/$t fuzz/corpus-raw/$t"
    for d in $extra; do [ -d "$d/$t" ] && seeds="$seeds $d/$t"; done
    nice -n 19 cargo +nightly fuzz run -a "$t" "fuzz/corpus-work/$t" $seeds -- \
        -max_total_time="$secs" -rss_limit_mb=2048 -malloc_limit_mb=512 -timeout=10 \
        -print_final_stats=1 -fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1 \
        -artifact_prefix="fuzz/artifacts/$t/" > "fuzz/logs/$t.log" 2>&1 || true
    echo "$t finished $(date -u +%H:%M:%S)" >> fuzz/logs/progress
}
set -- $targets
while [ $# -gt 0 ]; do
    a=$1; shift
    echo "$a started $(date -u +%H:%M:%S)" >> fuzz/logs/progress
    run_one "$a" &
    if [ $# -gt 0 ]; then
        b=$1; shift
        echo "$b started $(date -u +%H:%M:%S)" >> fuzz/logs/progress
        run_one "$b" &
    fi
    wait
done
