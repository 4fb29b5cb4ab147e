#!/usr/bin/env bash
# The Python package (python/, issue 23), as a notebook user gets it: the wheel built once
# with maturin (abi3), installed into two virtual environments —
#   1. NumPy 2 with pandas, pytest, mypy and nbclient: the API against the command line
#      (tests/test_api.py), the lab's own mag_manip tests with the import changed
#      (tests/lab/), mypy --strict over the package, the tests and the example notebook's
#      code, and the notebook executed (its outputs are not kept);
#   2. NumPy 1.26 with MSRL's mag-manip 3.0.0 from PyPI (it imports only with NumPy < 2):
#      emns.mag_manip side by side with mag_manip (tests/test_mag_manip_oracle.py, which
#      must not be skipped here), and the API tests again on NumPy 1.
# Uses target/release/emns (built by .ci/run before this) as the command the tests compare
# with. pytest's exit code 5 (no test collected) is a failure here, said as such.
set -euo pipefail
cd "$(dirname "$0")/.."
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
PIP="--quiet --disable-pip-version-check"
export EMNS_BIN="$PWD/target/release/emns"

python3 -m venv "$WORK/np2"
"$WORK/np2/bin/pip" install $PIP maturin numpy pandas pyarrow pytest mypy pandas-stubs \
  nbclient nbformat ipykernel matplotlib tqdm types-tqdm
# --strip false: the same code as the user's stripped wheel (python/pyproject.toml keeps
# `strip = true`), without symbol stripping, which changes the profile of every crate and
# so rebuilds the whole dependency graph (48 crates, 3 min here) instead of reusing what
# `cargo test --release` built (then only pyo3, numpy, emns without the ROS features and
# the extension compile: 1.5 min)
grep -q '^strip = true' python/pyproject.toml
"$WORK/np2/bin/maturin" build --release --strip false --quiet -m python/Cargo.toml -o "$WORK/wheels"
"$WORK/np2/bin/pip" install $PIP --no-deps "$WORK"/wheels/emns-*.whl

run_pytest() {
  local py="$1"
  shift
  local rc=0
  "$py" -m pytest -p no:cacheprovider -q "$@" || rc=$?
  if [ "$rc" -eq 5 ]; then
    echo "pytest collected no test in $* — the Python tests were not found"
    exit 1
  fi
  return "$rc"
}

# from the checkout's root: `python -m pytest` puts the working directory on sys.path, and
# python/emns (the sources, without the extension) must not shadow the installed wheel
run_pytest "$WORK/np2/bin/python" python/tests/test_api.py python/tests/lab -rxs

# mypy --strict: the package, its tests and the notebook's code cells
"$WORK/np2/bin/python" - "$WORK/notebook_code.py" <<'PY'
import sys, nbformat
nb = nbformat.read("examples/notebooks/emns_first_steps.ipynb", as_version=4)
code = "\n\n".join(c.source for c in nb.cells if c.cell_type == "code")
open(sys.argv[1], "w").write(code + "\n")
PY
(cd python && "$WORK/np2/bin/python" -m mypy --config-file pyproject.toml emns tests "$WORK/notebook_code.py")

# the example notebook, executed in a kernel of this environment; outputs stay in memory
"$WORK/np2/bin/python" - <<'PY'
import nbformat, nbclient
nb = nbformat.read("examples/notebooks/emns_first_steps.ipynb", as_version=4)
assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "the notebook is committed with outputs"
nbclient.NotebookClient(nb, timeout=600, kernel_name="python3").execute()
errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
assert not errors, errors
print(f"notebook: {sum(c.cell_type == 'code' for c in nb.cells)} code cells ran")
PY

python3 -m venv "$WORK/np1"
# pyarrow 21 and later need NumPy 2
"$WORK/np1/bin/pip" install $PIP "numpy<2" "pandas<2.3" "pyarrow<21" pytest pytest-xdist mag-manip==3.0.0
"$WORK/np1/bin/pip" install $PIP --no-deps "$WORK"/wheels/emns-*.whl
"$WORK/np1/bin/python" -c "import numpy, mag_manip.mag_manip; print('numpy', numpy.__version__, '· mag_manip imported')"
EMNS_REQUIRE_MAG_MANIP=1 run_pytest "$WORK/np1/bin/python" -n 2 python/tests/test_mag_manip_oracle.py
run_pytest "$WORK/np1/bin/python" python/tests/test_api.py python/tests/lab
echo "python: ok"
