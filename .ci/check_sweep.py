"""A study table of `emns sweep run` as a pandas user reads it: results.parquet and
results.csv have the documented columns, one row per run, and the same values."""
import math
import sys

import pandas as pd

out = sys.argv[1]
pq = pd.read_parquet(f"{out}/results.parquet")
csv = pd.read_csv(f"{out}/results.csv", keep_default_na=False, na_values=[""])
fixed = ["run", "status", "exit_code", "message", "upright", "expectations_passed",
         "expectations_failed", "expectations", "p98_current_a", "peak_current_a",
         "p98_command_a", "peak_command_a", "peak_i2t",
         "rms_actuator_deg", "rms_pendulum_deg", "safety_events", "trips", "end_s"]
for c in fixed + ["param.amplitude_deg", "calibration.gain_error", "seed",
                  "report.phi_max_deg", "report.big", "report.label"]:
    assert c in pq.columns, f"{c} missing from the Parquet table: {list(pq.columns)}"
assert list(pq.columns) == list(csv.columns), (list(pq.columns), list(csv.columns))
assert len(pq) == 8 and list(pq["run"]) == list(range(8)), pq["run"]
assert str(pq["run"].dtype) == "int64" and str(pq["p98_current_a"].dtype) == "float64"
assert pq["report.big"].dtype == bool, pq["report.big"].dtype
# levels written as integers in the plan are integers; floats and draws are floats
assert str(pq["seed"].dtype) == "int64", pq["seed"].dtype
assert str(pq["param.amplitude_deg"].dtype) == "float64", pq["param.amplitude_deg"].dtype
assert str(pq["calibration.gain_error"].dtype) == "float64", pq["calibration.gain_error"].dtype
assert set(pq["status"]) == {"passed"}, pq[["run", "status", "message"]]
# the drivers lag the commands: the actual peak is never above the commanded one by more
# than the drivers' first-order overshoot-free response allows (none), and both are set
assert (pq["peak_command_a"] > 0).all() and (pq["peak_current_a"] > 0).all()
assert (pq["peak_current_a"] <= pq["peak_command_a"] + 1e-9).all(), pq[["peak_current_a", "peak_command_a"]]
assert (pq["report.big"] == (pq["param.amplitude_deg"] > 2)).all()
assert pq["report.label"].str.startswith("circle ").all()
for c in pq.columns:
    for i, (a, b) in enumerate(zip(pq[c], csv[c])):
        if a is None or (isinstance(a, float) and math.isnan(a)):
            assert isinstance(b, float) and math.isnan(b), (c, i, a, b)
        elif isinstance(a, (bool,)) or c in ("upright", "report.big"):
            assert str(a).lower() == str(b).lower(), (c, i, a, b)
        elif a == "":
            # an empty string and a null are one empty CSV cell
            assert isinstance(b, float) and math.isnan(b), (c, i, a, b)
        else:
            assert a == b, f"{c} row {i}: parquet {a!r} vs csv {b!r}"
print(f"{out}: {len(pq)} runs × {len(pq.columns)} columns, Parquet = CSV, pandas {pd.__version__}")
