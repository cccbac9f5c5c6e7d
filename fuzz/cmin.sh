#!/bin/sh
# Minimises each target's corpus into fuzz/corpus/<target>/: the union of
# the committed corpus, the seeds (fuzz/corpus-raw/) and what runs found
# (fuzz/corpus-work/), merged by `cargo fuzz cmin`; then drops files over
# 64 KiB and any file equal to a shared fixture (also after a flag byte, or
# as a leading part of one). Regression inputs (regress-*) are always kept.
# Features are edges only (-use_counters=0, override with CMIN_ARGS), and
# past BUDGET_KIB (default 500) per target only the seeds and the smallest
# files are kept, so the whole corpus stays near 3 MB.
#
#   fuzz/cmin.sh TARGET...
set -eu
cd "$(dirname "$0")/.."
fixtures=../shared/fixtures
for t in "$@"; do
    tmp=$(mktemp -d)
    for d in fuzz/corpus/$t fuzz/corpus-raw/$t fuzz/corpus-work/$t; do
        [ -d "$d" ] && find "$d" -maxdepth 1 -type f ! -name 'regress-*' -exec cp {} "$tmp/" \;
    done
    nice -n 19 cargo +nightly fuzz cmin -a "$t" "$tmp" -- \
        -rss_limit_mb=2048 -malloc_limit_mb=512 -timeout=10 ${CMIN_ARGS--use_counters=0} \
        > "fuzz/logs/cmin-$t.txt" 2>&1
    python3 - "$tmp" "$fixtures" <<'PY'
import os, sys
tmp, fixtures = sys.argv[1], sys.argv[2]
fx = []
for root, _, files in os.walk(fixtures):
    for f in files:
        p = os.path.join(root, f)
        if os.path.isfile(p) and os.path.getsize(p) > 0:
            fx.append(open(p, 'rb').read())
for name in os.listdir(tmp):
    p = os.path.join(tmp, name)
    b = open(p, 'rb').read()
    copy = any(b == x or b[1:] == x or (len(b) >= 64 and (x.startswith(b) or x.startswith(b[1:]))) for x in fx)
    if len(b) > 64 * 1024 or copy:
        print(f'dropped {name}: {len(b)} bytes' + (', a fixture copy' if copy else ''))
        os.remove(p)
# A budget per target keeps the committed corpus small: the seeds are kept,
# then the other files smallest first while they fit.
budget = int(os.environ.get('BUDGET_KIB', '500')) * 1024
names = sorted(os.listdir(tmp), key=lambda n: (not n.startswith('seed-'), os.path.getsize(os.path.join(tmp, n)), n))
used = 0
for name in names:
    size = os.path.getsize(os.path.join(tmp, name))
    if used + size > budget and not name.startswith('seed-'):
        os.remove(os.path.join(tmp, name))
    else:
        used += size
PY
    find "fuzz/corpus/$t" -maxdepth 1 -type f ! -name 'regress-*' -delete
    mv "$tmp"/* "fuzz/corpus/$t/" 2>/dev/null || true
    rmdir "$tmp" 2>/dev/null || rm -rf "$tmp"
    echo "$t: $(ls fuzz/corpus/$t | wc -l) files, $(cat fuzz/corpus/$t/* | wc -c) bytes"
done
