"""Prints one table row per fuzz log: target, seconds, executions, and the
ooms/timeouts/crashes libFuzzer's fork mode counted (its last `#N:` line).

    python3 fuzz/stats.py fuzz/logs/*.log
"""
import re
import sys

for path in sys.argv[1:]:
    last = None
    for line in open(path, errors='replace'):
        m = re.match(r'#(\d+): .*oom/timeout/crash: (\d+)/(\d+)/(\d+) time: (\d+)s', line)
        if m:
            last = m
    name = path.rsplit('/', 1)[-1].removesuffix('.log')
    if last:
        n, oom, timeout, crash, secs = last.groups()
        print(f'| {name} | {int(secs) / 60:.1f} | {int(n):,} | {oom}/{timeout}/{crash} |')
    else:
        print(f'| {name} | no stats line |')
