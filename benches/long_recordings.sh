#!/usr/bin/env bash
# The long-recording benchmark (issue 14): write a MINUTES-long 2×3D recording in lockstep
# (default 60), report its size and the writer's wall time, then the wall time and peak
# resident memory of inspect, export, replay and plot on it, whole and on a 10-s window
# (.ci/memcheck.py). With OLD_EMNS=path/to/emns an older binary is measured on the same
# file too (the "before" column; each of its commands is capped at 20 GB of address space,
# so a reader that loads the file fails instead of taking the machine's memory).
#
#   benches/long_recordings.sh [MINUTES] [OUTDIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
minutes="${1:-60}"
out="${2:-${TMPDIR:-/tmp}/emns-long-bench}"
mkdir -p "$out"
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
emns="${CARGO_TARGET_DIR:-$root/target}/release/emns"
log="$out/long_${minutes}min.mcap"
secs=$((minutes * 60))
start=$(date +%s.%N)
"$emns" simulate --setup octomag-2x3d --paradigm torque --integrator-until 1000 \
  --duration "$secs" --record "$log" > /dev/null
end=$(date +%s.%N)
echo "wrote $log: $(du -m "$log" | cut -f1) MB in $(echo "$end - $start" | bc) s ($secs s of run time)"
mid=$((secs / 2))
python3 "$root/.ci/memcheck.py" "$emns" "$log" 150 "$out" --window "$mid" "$((mid + 10))"
if [ -n "${OLD_EMNS:-}" ]; then
  echo "before ($OLD_EMNS):"
  python3 "$root/.ci/memcheck.py" "$OLD_EMNS" "$log" 1e9 "$out" --as-limit-gb 20 --report-only
fi
