"""Wall time and peak resident memory of emns's recording readers on a long recording
(issue 14).

Usage: memcheck.py EMNS LONG.mcap LIMIT_MB OUTDIR [--window FROM TO] [--as-limit-gb G]
                   [--report-only]
Runs inspect, export, replay and plot one after another, each in its own process, reads its
peak resident set size (getrusage of the finished child) and fails when any exceeds the
limit or exits non-zero. --window adds the same commands on a window (--from/--to);
--as-limit-gb caps each child's address space (an older reader that would take the
machine's memory fails instead); --report-only never fails (a benchmark's "before").
"""
import os
import resource
import sys
import time

args = sys.argv[1:]
window = None
as_limit = None
report_only = False
if "--window" in args:
    i = args.index("--window")
    window = (args[i + 1], args[i + 2])
    del args[i : i + 3]
if "--as-limit-gb" in args:
    i = args.index("--as-limit-gb")
    as_limit = int(float(args[i + 1]) * (1 << 30))
    del args[i : i + 2]
if "--report-only" in args:
    args.remove("--report-only")
    report_only = True
emns, log, limit_mb, out = args[0], args[1], float(args[2]), args[3]


def commands(extra, tag):
    return [
        ("inspect" + tag, [emns, "inspect", log] + extra),
        ("export" + tag, [emns, "export", log, "--csv", os.path.join(out, "long.csv")] + extra),
        ("replay" + tag, [emns, "replay", log, "--allocation", "two_step", "--csv",
                          os.path.join(out, "replay.csv")] + extra),
        ("plot" + tag, [emns, "plot", log, "--preset", "currents", "--out",
                        os.path.join(out, "currents.png")] + extra),
    ]


runs = commands([], "")
if window:
    runs += commands(["--from", window[0], "--to", window[1]], f" {window[0]}–{window[1]} s")
failed = False
size_mb = os.path.getsize(log) / 1e6
print(f"{log}: {size_mb:.0f} MB")
for name, cmd in runs:
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:
        if as_limit:
            resource.setrlimit(resource.RLIMIT_AS, (as_limit, as_limit))
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            os.execv(cmd[0], cmd)
    _, status, usage = os.wait4(pid, 0)
    wall = time.monotonic() - t0
    rss_mb = usage.ru_maxrss / 1024.0  # kB on Linux
    code = os.waitstatus_to_exitcode(status)
    ok = code == 0 and rss_mb <= limit_mb
    failed |= not ok
    verdict = "ok" if ok else ("failed" if report_only else "FAIL")
    print(f"  {name:22s} {wall:7.1f} s  peak RSS {rss_mb:8.1f} MB  exit {code}  {verdict}")
sys.exit(1 if failed and not report_only else 0)
