#!/usr/bin/env bash
# The binary runs anywhere (issue 22): `cargo install` into a temporary root, then, from an
# empty directory with a fresh HOME and no EMNS_* settings, run a copied experiment, a
# simulation of the 2×3D setup and the quick paper reproduction. Checks that the bundled
# files were used, that the stores went to the user's data folder, that the checkout was not
# written to, and that no recording names an absolute path of this machine.
# Usage: .ci/install_check.sh   (from the repository root)
set -euo pipefail
repo="$(pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# the release build's artifacts are reused (same profile, same lock file)
cargo install --quiet --path . --locked --root "$tmp/install" --target-dir "$repo/target"
emns="$tmp/install/bin/emns"
mkdir -p "$tmp/work" "$tmp/user"
cp experiments/octomag_2x3d_circles.rhai "$tmp/work/experiment.rhai"
before="$(git -C "$repo" status --porcelain --untracked-files=all)"
cd "$tmp/work"
run() { env -u EMNS_CALIBRATIONS -u EMNS_STDLIB -u EMNS_EXPERIMENTS -u EMNS_STATE_DIR \
  -u EMNS_REFERENCE -u XDG_DATA_HOME HOME="$tmp/user" "$emns" "$@"; }
echo "== emns paths (from an empty directory)"
run paths | tee paths.txt
grep -q "^calibrations:" paths.txt
# nothing but the bundled folders is searched here
if grep -E "^  /" paths.txt | grep -v "emns/state" | grep -q .; then
  echo "an on-disk folder was searched from an empty directory"; exit 1
fi
grep -q "bundled:/calibrations  \[bundled in the binary\]" paths.txt
grep -q "$tmp/user/.local/share/emns/state  \[user data folder\]" paths.txt
echo "== emns script experiment.rhai (a copied experiment, with a recording)"
run script experiment.rhai --record run.mcap --quiet
echo "== emns simulate --setup octomag-2x3d"
run simulate --setup octomag-2x3d --paradigm torque --duration 10 | tail -n 4
echo "== emns reproduce --quick"
run reproduce --quick --out reproduction | tail -n 2
test -s reproduction/REPORT.md
echo "== a script's stores go to the user's data folder"
cat > stores.rhai <<'RHAI'
import "emns/warmstart" as warmstart;
let a = rig().agent("a");
a.release();
wait(3.0);
warmstart::save([a], "install-check");
RHAI
run script stores.rhai --quiet
test -f "$tmp/user/.local/share/emns/state/warmstart-install-check.toml"
echo "== no absolute path of this machine in the recording (every record, decompressed)"
python3 - run.mcap "$tmp" "$repo" <<'PY'
import sys
from mcap.reader import make_reader
path, *machine = sys.argv[1:]
found = []
with open(path, "rb") as f:
    r = make_reader(f)
    blobs = [("message " + c.topic, m.data) for _, c, m in r.iter_messages()]
    blobs += [("metadata " + m.name, repr(m.metadata).encode()) for m in r.iter_metadata()]
    blobs += [("attachment " + a.name, a.data) for a in r.iter_attachments()]
for where, data in blobs:
    for p in machine:
        if p.encode() in data:
            found.append(f"{where} names {p}")
if found:
    sys.exit("\n".join(sorted(set(found))))
print(f"{len(blobs)} records, none names {', '.join(machine)}")
PY
after="$(git -C "$repo" status --porcelain --untracked-files=all)"
if [ "$before" != "$after" ]; then
  echo "the installed binary wrote into the checkout:"; diff <(echo "$before") <(echo "$after") || true
  exit 1
fi
echo "install check: ok"
