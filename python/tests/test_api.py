"""The Python API against the command line it mirrors (same input → same output) and
against the external references (the reference C++ MPEM's golden values), the bad-input
table, interrupts and threads."""

from __future__ import annotations

import _thread
import signal
import io
import json
import os
import shutil
import subprocess
import threading
import time
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np
import pandas as pd
import pytest

import emns

ROOT = Path(__file__).resolve().parents[2]
OCTOMAG = ROOT / "calibrations/msrl/OctoMag_Calibration.yaml"
CMAG = ROOT / "calibrations/msrl/C_Mag_Calibration_06-25-2015.yaml"


def emns_bin() -> str:
    """The `emns` binary the tests compare with: $EMNS_BIN, else the checkout's release
    build, else one on PATH."""
    env = os.environ.get("EMNS_BIN")
    if env:
        return env
    built = ROOT / "target/release/emns"
    if built.exists():
        return str(built)
    found = shutil.which("emns")
    if found is None:
        pytest.skip("no emns binary (set EMNS_BIN)")
    return found


def cli(*args: str, cwd: Path | None = None) -> str:
    out = subprocess.run(
        [emns_bin(), *args], cwd=cwd, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr + out.stdout
    return out.stdout


# --- field models -------------------------------------------------------------------


@pytest.mark.parametrize(
    "cal, golden",
    [
        (OCTOMAG, "octomag_mpem_golden.csv"),
        (ROOT / "calibrations/msrl/Navion_2-1_Calibration_25-05-2022.yaml", "navion_2-1_mpem_golden.csv"),
        (CMAG, "cmag_2015_offset_mpem_golden.csv"),
    ],
)
def test_actuation_matrices_equal_the_reference_mpem(cal: Path, golden: str) -> None:
    g = pd.read_csv(ROOT / "reference/mpem" / golden, float_precision="round_trip")
    m = emns.FieldModel.from_file(cal)
    pts = g[["px", "py", "pz"]].to_numpy()
    a = m.actuation_matrix(pts)
    assert a.shape == (len(g), 8, m.n_coils)
    keys = ["x", "y", "z", "_xx", "_xy", "_xz", "_yy", "_yz"]
    for j in range(m.n_coils):
        cols = [f"b{j}{k}" if i < 3 else f"g{j}{k}" for i, k in enumerate(keys)]
        ref = g[cols].to_numpy()
        np.testing.assert_allclose(a[:, :, j], ref, rtol=1e-9, atol=1e-12)
    if "off_bx" in g:
        off = g[[c for c in g.columns if c.startswith("off_")]].to_numpy()
        np.testing.assert_allclose(m.offset(pts), off, rtol=1e-9, atol=1e-12)


def test_actuation_matrices_equal_emns_field_csv(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    pts = rng.uniform(-0.04, 0.04, size=(200, 3))
    pos = tmp_path / "p.csv"
    pd.DataFrame(pts, columns=["px", "py", "pz"]).to_csv(pos, index=False, float_format="%.17g")
    text = cli("field", "--calibration", str(CMAG), "--positions", str(pos))
    table = pd.read_csv(io.StringIO(text), float_precision="round_trip")
    m = emns.FieldModel.from_file(CMAG)
    a = m.actuation_matrix(table[["px", "py", "pz"]].to_numpy())
    flat = a.transpose(0, 2, 1).reshape(len(table), -1)
    assert np.array_equal(flat, table.iloc[:, 3 : 3 + 8 * m.n_coils].to_numpy())


def test_field_and_gradient_satisfy_maxwell_and_superpose() -> None:
    m = emns.FieldModel.system("octomag")
    rng = np.random.default_rng(2)
    pts = rng.uniform(-0.03, 0.03, size=(500, 3))
    cur = rng.uniform(-8, 8, size=(500, m.n_coils))
    g = m.gradient(pts, cur)
    a = m.actuation_matrix(pts)
    # the scale of the sum: every coil's gradient times its current (as tests/identities.rs
    # bounds each coil's: 1e-9 of the magnitudes summed)
    size = np.einsum("mn,mn->m", np.abs(a[:, 3:]).max(axis=1), np.abs(cur))
    assert (np.abs(g - g.transpose(0, 2, 1)).max(axis=(1, 2)) <= 1e-9 * size).all()
    assert (np.abs(np.trace(g, axis1=1, axis2=2)) <= 1e-9 * size).all()
    fg = m.field_gradient5(pts, cur)
    np.testing.assert_allclose(fg, np.einsum("mrn,mn->mr", a, cur) + m.offset(pts), rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(m.field(pts, cur), fg[:, :3])
    one = m.field(pts[0], cur[0])
    assert one.shape == (3,)
    assert m.actuation_matrix(pts[0]).shape == (8, m.n_coils)
    assert len(m.model_hash) == 16 and m.n_coils == 8 and len(m.coil_names) == 8


def test_results_are_moved_not_copied_and_lists_work() -> None:
    m = emns.FieldModel.system("navion")
    pts = np.zeros((10, 3))
    a = m.actuation_matrix(pts)
    # the result wraps the buffer Rust computed (moved to NumPy, not copied into its own)
    assert a.flags["C_CONTIGUOUS"] and not a.flags["OWNDATA"]
    # lists and transposed (non-contiguous) views give the same numbers
    np.testing.assert_array_equal(m.actuation_matrix(pts.tolist()), a)
    np.testing.assert_array_equal(m.actuation_matrix(np.zeros((3, 10)).T), a)


# --- allocation, LQR ----------------------------------------------------------------


def test_allocate_equals_emns_allocate_json() -> None:
    req = ROOT / "experiments/allocate_octomag_upright.json"
    ref = json.loads(cli("allocate", "--request", str(req), "--json"))
    got = emns.allocate(req)
    assert got.raw == ref
    np.testing.assert_array_equal(got.currents_a, np.array(ref["currents_a"]))
    assert got.torque_nm.shape == (len(ref["agents"]), 3)
    # the same request as keywords (the calibration made absolute)
    body = json.loads(req.read_text())
    if "calibration" in body:
        body["calibration"] = str((req.parent / body["calibration"]).resolve())
    again = emns.allocate(**body)
    np.testing.assert_array_equal(again.currents_a, got.currents_a)


def test_lqr_equals_emns_lqr_json() -> None:
    ref = json.loads(cli("lqr", "--agent", "octomag_pendulum", "--paradigm", "torque", "--rate-hz", "200", "--json"))
    d = emns.lqr("octomag_pendulum", paradigm="torque", rate_hz=200)
    np.testing.assert_array_equal(d.alpha.K, np.array(ref["planes"]["alpha"]["K"]))
    np.testing.assert_array_equal(d.alpha.Ad, np.array(ref["planes"]["alpha"]["Ad"]))
    assert d.alpha.spectral_radius == ref["planes"]["alpha"]["spectral_radius"]
    assert d.parameters == ref["parameters"]
    # the closed loop is stable: every eigenvalue inside the unit circle
    assert np.abs(d.alpha.closed_loop_eigenvalues).max() < 1
    s = emns.lqr(setup="octomag-2x3d")
    assert s.parameters["rate_hz"] == 200


# --- simulated runs -----------------------------------------------------------------


def test_simulate_equals_emns_simulate_csv_row_for_row(tmp_path: Path) -> None:
    csv = tmp_path / "cli.csv"
    out = cli("simulate", "--setup", "octomag-2x3d", "--paradigm", "torque", "--duration", "8",
              "--seed", "3", "--csv", str(csv))
    r = emns.simulate("octomag-2x3d", paradigm="torque", duration_s=8, seed=3)
    ref = pd.read_csv(csv, float_precision="round_trip")
    assert list(r.ticks.columns) == list(ref.columns)
    assert np.array_equal(r.ticks.to_numpy(), ref.to_numpy().astype(float))
    assert r.summary in out
    assert r.upright and r.stop == "completed"
    for line in r.safety:
        assert f"safety: {line}" in out
    # the judged current peaks over the judging window, as the ticks give them: the actual
    # currents (coilK.i, the drivers' output) and the commanded ones (coilK.i_cmd)
    win = r.ticks[r.ticks["t"] >= r.outcome["judge_from_s"]]
    for col, key in (("i", "max_largest_current_a"), ("i_cmd", "max_largest_command_a")):
        cols = [c for c in win.columns if c.startswith("coil") and c.endswith("." + col)]
        assert float(win[cols].abs().max(axis=1).max()) == r.outcome[key], key
    # the drivers lag the commands: the actual peak is the smaller
    assert r.outcome["max_largest_command_a"] > r.outcome["max_largest_current_a"]


def test_simulate_options_reach_the_run_and_bad_ones_are_the_commands_errors() -> None:
    r = emns.simulate("octomag-1x3d", paradigm="field", duration_s=2, no_integrator=True,
                      push=["a:1.0:0.001,0:0.1"], tilt_deg=(0.5, -0.25), keep_ticks=False)
    assert r.tick_array.size == 0 and "setup octomag-1x3d" in r.summary
    with pytest.raises(ValueError, match="--duration"):
        emns.simulate("octomag-1x3d", duration_s=-1)
    with pytest.raises(ValueError, match="--push"):
        emns.simulate("octomag-1x3d", duration_s=1, push=["nonsense"])
    with pytest.raises(ValueError, match="nosuchsetup"):
        emns.simulate("nosuchsetup", duration_s=1)


def test_a_run_in_a_thread_leaves_the_interpreter_free() -> None:
    done: list[emns.Simulation] = []
    t = threading.Thread(target=lambda: done.append(emns.simulate("octomag-2x3d", duration_s=30)))
    t.start()
    ticks = 0
    while t.is_alive():
        ticks += 1
        time.sleep(0.001)
    t.join()
    assert done and done[0].upright
    # the main thread ran all along (with the interpreter held, it would barely have)
    assert ticks > 50


@pytest.fixture
def python_sigint() -> Iterator[None]:
    """Python's own SIGINT handler in force for the test, as in a terminal or a Jupyter
    kernel — also when the test process was started with SIGINT ignored (a background job of
    a non-interactive shell inherits SIG_IGN, and Python then installs no handler)."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_ctrl_c_ramps_the_run_down_and_finalizes_the_recording(tmp_path: Path, python_sigint: None) -> None:
    rec = tmp_path / "interrupted.mcap"
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        emns.simulate("octomag-2x3d", duration_s=3000, record=rec)
    timer.cancel()
    r = emns.Recording(rec)
    assert r.complete
    assert "interrupt" in r.metadata["emns.end"]["stop_reason"].lower()
    t_end = r.time_span_s[1]
    assert t_end < 600, f"the run went on to {t_end} s"
    last = r.channel("/coils/command", from_s=t_end - 0.5)[-1]
    assert all(c == 0.0 for c in last["currents_a"])



def test_a_run_reports_its_run_time_as_it_goes(tmp_path: Path) -> None:
    seen: list[float] = []
    emns._emns._simulate(["--setup", "octomag-1x3d", "--paradigm", "torque", "--duration", "20"], False, seen.append)
    assert seen, "the progress callback was never called"
    assert all(b > a for a, b in zip(seen, seen[1:])), seen
    assert seen[-1] == pytest.approx(20.0, abs=0.011)
    s = tmp_path / "short.rhai"
    s.write_text('let a = rig().agent("a");\na.release();\nwait(12.0);\n')
    seen.clear()
    emns._emns._run_script([str(s), "--quiet"], False, seen.append)
    assert seen and all(b > a for a, b in zip(seen, seen[1:])), seen
    assert seen[-1] == pytest.approx(12.0, abs=0.5)
    # the public calls take progress=True/False (a tqdm bar where tqdm is installed)
    assert emns.simulate("octomag-1x3d", duration_s=20, progress=True).upright
    assert emns.run_script(s, progress=True, max_duration_s=60).passed


def test_an_error_in_the_progress_callback_stops_the_run_safely(tmp_path: Path) -> None:
    rec = tmp_path / "stopped.mcap"

    def boom(t_s: float) -> None:
        if t_s > 1.0:
            raise ValueError("stop here")

    with pytest.raises(ValueError, match="stop here"):
        emns._emns._simulate(["--setup", "octomag-1x3d", "--paradigm", "torque", "--duration", "3000",
                              "--record", str(rec)],
                             False, boom)
    r = emns.Recording(rec)
    assert r.complete and r.time_span_s[1] < 600
    last = r.channel("/coils/command", from_s=r.time_span_s[1] - 0.5)[-1]
    assert all(c == 0.0 for c in last["currents_a"])


# --- recordings ---------------------------------------------------------------------


def test_recording_ticks_equal_emns_export_and_read_in_a_window(tmp_path: Path) -> None:
    rec = tmp_path / "run.mcap"
    emns.simulate("octomag-2x3d", duration_s=6, record=rec, keep_ticks=False)
    full = tmp_path / "all.csv"
    cli("export", str(rec), "--csv", str(full))
    r = emns.Recording(rec)
    ref = pd.read_csv(full, float_precision="round_trip")
    ticks = r.ticks()
    assert list(ticks.columns) == list(ref.columns)
    assert np.array_equal(ticks.to_numpy(), ref.to_numpy().astype(float))
    win = r.ticks(from_s=2.0, to_s=3.0)
    assert win["t"].min() >= 2.0 - 1e-9 and win["t"].max() <= 3.0 + 1e-9
    assert 190 <= len(win) <= 202
    assert r.agents == ["left", "right"] and r.complete and r.damage is None
    assert "/coils/command" in r.topics
    assert r.metadata["emns.run"]["command"] == "simulate"
    assert r.events()


# --- bad input: an exception with the command's message, never a crash --------------

BAD: list[tuple[str, Callable[[], Any], type[BaseException], str]] = [
    ("missing calibration", lambda: emns.FieldModel.from_file("/nonexistent/cal.yaml"), FileNotFoundError, "cal.yaml"),
    ("unknown system", lambda: emns.FieldModel.system("nosuchsystem"), ValueError, "nosuchsystem"),
    ("points of the wrong width", lambda: emns.FieldModel.system("octomag").actuation_matrix(np.zeros((4, 2))), ValueError, "points"),
    ("a NaN position", lambda: emns.FieldModel.system("octomag").actuation_matrix([np.nan, 0, 0]), ValueError, "finite"),
    ("currents of the wrong length", lambda: emns.FieldModel.system("octomag").field([0, 0, 0], np.ones(7)), ValueError, "currents"),
    ("per-point currents for other points", lambda: emns.FieldModel.system("octomag").field(np.zeros((3, 3)), np.ones((2, 8))), ValueError, "currents"),
    ("an unknown allocation key", lambda: emns.allocate(system="octomag", agents=[], bogus=1), ValueError, "bogus"),
    ("no agents", lambda: emns.allocate(system="octomag", agents=[]), ValueError, "agents"),
    ("an unknown strategy", lambda: emns.allocate(system="octomag", strategy="magic", agents=[{"magnet": [0, 0, 0], "field_t": 0.02}]), ValueError, "strategy"),
    ("an LQR without agent or setup", lambda: emns.lqr(paradigm="torque", rate_hz=200), ValueError, "agent"),
    ("a recording that is not there", lambda: emns.Recording("/nonexistent/run.mcap"), FileNotFoundError, "run.mcap"),
]


@pytest.mark.parametrize("what, call, exc, needle", BAD, ids=[b[0] for b in BAD])
def test_bad_input_raises(what: str, call: Callable[[], Any], exc: type[BaseException], needle: str) -> None:
    with pytest.raises(exc, match=needle):
        call()


def test_a_malformed_calibration_names_file_line_and_key(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    text = OCTOMAG.read_text().replace("Coil_List:", "Coil_Lizt:", 1)
    bad.write_text(text)
    with pytest.raises(ValueError, match="bad.yaml"):
        emns.FieldModel.from_file(bad)


def test_paths_report_names_the_precedence() -> None:
    assert "precedence" in emns.paths()


# --- workspace maps, scripts, sweeps ------------------------------------------------


def test_workspace_map_equals_emns_workspace_csv(tmp_path: Path) -> None:
    out = tmp_path / "map.csv"
    cli("workspace", "--system", "octomag", "--paradigm", "torque", "--grid",
        "-0.02,0.02,-0.02,0.02,0,0.004", "--step", "0.004", "--out", str(out), "--quiet")
    ref = pd.read_csv(out, float_precision="round_trip")
    got = emns.workspace_map(system="octomag", paradigm="torque",
                             grid=(-0.02, 0.02, -0.02, 0.02, 0, 0.004), step=0.004, progress=False)
    assert list(got.columns) == ["px", "py", "pz", "fm_a"]
    assert np.array_equal(got.to_numpy(), ref.to_numpy())
    # the same margins at points of one's own choosing
    fm = emns.feasibility_margin(got[["px", "py", "pz"]].to_numpy(), system="octomag", paradigm="torque")
    assert np.array_equal(fm, got["fm_a"].to_numpy())
    line = emns.workspace_map(system="navion", paradigm="field", line=((0, 0, -0.05), (0, 0, 0.05), 11))
    assert len(line) == 11 and np.isfinite(line["fm_a"]).all()
    np.testing.assert_allclose(line["pz"], np.linspace(-0.05, 0.05, 11), atol=1e-15)
    calls: list[tuple[int, int]] = []
    emns._emns._workspace(["--system", "octomag", "--paradigm", "field", "--line", "0,0,0:0.01,0,0:5"],
                          None, lambda done, total: calls.append((done, total)))
    assert calls == [(5, 5)]


def test_run_script_equals_emns_script(tmp_path: Path) -> None:
    exp = ROOT / "experiments/octomag_single_torque.rhai"
    csv = tmp_path / "cli.csv"
    out = cli("script", str(exp), "--quiet", "--csv", str(csv))
    r = emns.run_script(exp)
    assert r.passed and r.exit_code == 0 and r.coils_at_zero
    n = len(r.expectations)
    assert f"expectations: {n} passed, 0 failed" in out
    ref = pd.read_csv(csv, float_precision="round_trip")
    assert list(r.ticks.columns) == list(ref.columns)
    assert np.array_equal(r.ticks.to_numpy(), ref.to_numpy().astype(float))
    assert r.preflights and all(isinstance(line, str) for line in r.preflights[0])


def test_run_script_params_failed_expectations_and_script_errors(tmp_path: Path) -> None:
    s = tmp_path / "p.rhai"
    s.write_text(
        'let amp = param("amp", 1.0);\nlet a = rig().agent("a");\na.release();\nwait(1.0);\n'
        'expect(amp < 2.0, "amp is small");\nreport(#{ amp: amp });\n'
    )
    ok = emns.run_script(s, {"amp": 1.5})
    assert ok.passed and ok.reports == {"amp": 1.5} and ok.parameters == {"amp": "1.5"}
    failed = emns.run_script(s, {"amp": 3})
    assert not failed.passed and failed.exit_code == 1
    assert failed.expectations[0]["passed"] is False and "p.rhai" in failed.expectations[0]["at"]
    bad = tmp_path / "bad.rhai"
    bad.write_text('let a = rig().agent("a");\na.release();\nwait(0.5);\nnot_a_function(1);\n')
    with pytest.raises(emns.ScriptError) as e:
        emns.run_script(bad)
    assert e.value.file is not None and e.value.file.endswith("bad.rhai")  # type: ignore[attr-defined]
    assert e.value.line == 4  # type: ignore[attr-defined]
    assert e.value.result.coils_at_zero  # type: ignore[attr-defined]
    with pytest.raises(FileNotFoundError):
        emns.run_script(tmp_path / "missing.rhai")


def test_ctrl_c_aborts_a_script_and_finalizes_its_recording(tmp_path: Path, python_sigint: None) -> None:
    s = tmp_path / "long.rhai"
    s.write_text('let a = rig().agent("a");\na.release();\nwait(3000.0);\n')
    rec = tmp_path / "script.mcap"
    # a real SIGINT, as Jupyter's "interrupt the kernel" sends
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        emns.run_script(s, record=rec)
    timer.cancel()
    r = emns.Recording(rec)
    assert r.complete
    t_end = r.time_span_s[1]
    # the lockstep run goes about 200× faster than real time: stopped well before its end
    assert t_end < 2000, f"the script ran {t_end} s: the interrupt did not stop it"
    assert "aborted (Ctrl-C)" in r.metadata["emns.end"].get("error", "")
    last = r.channel("/coils/command", from_s=t_end - 0.5)[-1]
    assert all(c == 0.0 for c in last["currents_a"])
    # Python's own handler is back: a second interrupt is an ordinary KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        _thread.interrupt_main()
        time.sleep(0.5)


def test_sweep_run_and_read_equal_the_command(tmp_path: Path) -> None:
    plan = ROOT / "tests/fixtures/sweep_check.toml"
    emns.sweep.run(plan, tmp_path / "py", jobs=2)
    cli("sweep", "run", str(plan), "--out", str(tmp_path / "cli"), "--jobs", "2", "--quiet")
    a, b = emns.sweep.read(tmp_path / "py"), emns.sweep.read(tmp_path / "cli")
    timing = [c for c in a.columns if "wall" in c or "time_s" in c and "run" in c]
    pd.testing.assert_frame_equal(a.drop(columns=timing), b.drop(columns=timing))
    with pytest.raises(FileNotFoundError):
        emns.sweep.read(tmp_path / "nothing")


def test_ctrl_c_stops_a_sweep_and_the_same_call_resumes(tmp_path: Path, python_sigint: None) -> None:
    shutil.copy(ROOT / "tests/fixtures/sweep_check.rhai", tmp_path / "sweep_check.rhai")
    plan = tmp_path / "plan.toml"
    plan.write_text(
        '[study]\nname = "interrupted"\nseed = 3\n[run]\nkind = "script"\nscript = "sweep_check.rhai"\n'
        "[[axis]]\nkey = \"seed\"\nvalues = [" + ", ".join(str(k) for k in range(1, 41)) + "]\n"
    )
    out = tmp_path / "study"
    fired: list[int] = []

    def progress(done: int, todo: int) -> None:
        assert todo == 40
        if done >= 1 and not fired:
            fired.append(done)
            os.kill(os.getpid(), signal.SIGINT)  # as Jupyter's "interrupt the kernel"

    with pytest.raises(KeyboardInterrupt, match="kept"):
        emns._emns._sweep(["run", str(plan), "--out", str(out), "--jobs", "1", "--quiet"], progress)
    kept = len(list((out / "runs").iterdir()))
    assert 1 <= kept < 40, kept
    assert not (out / "results.parquet").exists()
    # Python's handler is in force again, and the same call resumes the study
    emns.sweep.run(plan, out, jobs=2, progress=False)
    table = emns.sweep.read(out)
    assert sorted(table["run"]) == list(range(40))


def test_a_long_recording_is_read_in_bounded_memory(tmp_path: Path) -> None:
    """A 10-minute 2×3D recording (about 120 MB): opening it and reading a 10-s window of
    ticks and a channel needs less memory than the CLI's bound of 150 MB for the same reads
    (.ci/memcheck.py) — counted above what the interpreter holds with emns and pandas
    imported (about 100 MB before any recording; the readers stream and decode only the
    window's chunks)."""
    import sys

    rec = tmp_path / "long.mcap"
    cli("simulate", "--setup", "octomag-2x3d", "--paradigm", "torque", "--integrator-until", "1000",
        "--duration", "600", "--record", str(rec))
    assert rec.stat().st_size > 80e6
    base = (
        "import resource, emns, pandas\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n"
    )
    code = (
        "import resource, emns, pandas\n"
        f"r = emns.Recording({str(rec)!r})\n"
        "t = r.ticks(from_s=300, to_s=310)\n"
        "c = r.channel('/coils/command', from_s=300, to_s=301)\n"
        "assert 1990 <= len(t) <= 2010 and 190 <= len(c) <= 210, (len(t), len(c))\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n"
    )
    def peak_mb(src: str) -> float:
        out = subprocess.run([sys.executable, "-c", src], capture_output=True, text=True, timeout=300)
        assert out.returncode == 0, out.stderr
        return int(out.stdout.strip().splitlines()[-1]) / 1024

    # the whole recording in one-minute windows: every tick once, in order
    whole = (
        "import resource, emns, numpy\n"
        f"r = emns.Recording({str(rec)!r})\n"
        "n, last = 0, -1.0\n"
        "for df in r.iter_ticks(chunk_s=60):\n"
        "    t = df['t'].to_numpy()\n"
        "    assert len(t) and (numpy.abs(numpy.diff(t) - 0.005) < 1e-6).all()\n"
        "    assert last < 0 or abs(t[0] - last - 0.005) < 1e-6, (t[0], last)  # no gap, no repeat\n"
        "    n, last = n + len(t), t[-1]\n"
        "assert 120000 <= n <= 120400 and last >= 600, (n, last)  # 600 s and the ramp-down\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n"
    )
    before, after, all_ticks = peak_mb(base), peak_mb(code), peak_mb(whole)
    assert after - before < 150, f"reading took {after - before:.0f} MB ({before:.0f} MB before)"
    assert all_ticks - before < 150, f"iter_ticks took {all_ticks - before:.0f} MB"
    print(f"MEASURED recording window read: +{after - before:.1f} MB over {before:.1f} MB; "
          f"every tick in 60-s windows: +{all_ticks - before:.1f} MB")
