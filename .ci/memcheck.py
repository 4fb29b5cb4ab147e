"""Peak resident memory of emns's recording readers on a long recording (issue 14).

Usage: memcheck.py EMNS LONG.mcap LIMIT_MB OUTDIR
Runs inspect, export, replay and plot one after another, each in its own process, reads its
peak resident set size (getrusage of the finished child) and fails when any exceeds the
limit or exits non-zero.
"""
import os
import resource
import subprocess
import sys
import time

emns, log, limit_mb, out = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
commands = [
    ("inspect", [emns, "inspect", log]),
    ("export", [emns, "export", log, "--csv", os.path.join(out, "long.csv")]),
    ("replay", [emns, "replay", log, "--allocation", "two_step", "--csv", os.path.join(out, "replay.csv")]),
    ("plot", [emns, "plot", log, "--preset", "currents", "--out", os.path.join(out, "currents.png")]),
]
failed = False
size_mb = os.path.getsize(log) / 1e6
print(f"{log}: {size_mb:.0f} MB")
for name, cmd in commands:
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
            os.execv(cmd[0], cmd)
    _, status, usage = os.wait4(pid, 0)
    wall = time.monotonic() - t0
    rss_mb = usage.ru_maxrss / 1024.0  # kB on Linux
    code = os.waitstatus_to_exitcode(status)
    ok = code == 0 and rss_mb <= limit_mb
    failed |= not ok
    print(f"  {name:8s} {wall:6.1f} s  peak RSS {rss_mb:6.1f} MB  exit {code}  {'ok' if ok else 'FAIL'}")
sys.exit(1 if failed else 0)
