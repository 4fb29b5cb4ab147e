"""emns from Python: MPEM field models, energy-optimal current allocation, LQR design, the
simulated rig and emns recordings, as NumPy arrays and pandas DataFrames.

Everything here is computed by the same native library as the ``emns`` command, through
the same functions: the numbers, the defaults and the error messages are the command's.
Units are SI and stated in every name or docstring (m, A, T, T/m, N·m, N, s, rad).
Positions are in the eMNS frame W; gradients are packed as MPEM's 5-vector
``[dBx/dx, dBx/dy, dBx/dz, dBy/dy, dBy/dz]``.

First cell of a notebook::

    import emns
    octomag = emns.FieldModel.system("octomag")
    A = octomag.actuation_matrix([[0.0, 0.0, 0.0], [0.0, 0.0, 0.01]])   # (2, 8, 8)
    run = emns.simulate("octomag-2x3d", paradigm="torque", duration_s=20)
    run.ticks.plot(x="t", y=["a.alpha", "a.beta"])

``from emns import mag_manip as mm`` is a drop-in for MSRL's ``mag_manip`` (see its module
documentation for the few differences, all of them clear errors where ``mag_manip``
crashes).
"""

from __future__ import annotations

import json as _json
import os as _os
from dataclasses import dataclass, field as _field
from pathlib import Path as _Path
from typing import TYPE_CHECKING, Any, Callable, Iterable, Iterator, Mapping, Sequence, Union

import numpy as _np
from numpy.typing import ArrayLike, NDArray

from . import _emns
from ._emns import RunError, ScriptError

if TYPE_CHECKING:  # pragma: no cover
    import pandas

__version__: str = _emns.__version__

__all__ = [
    "FieldModel",
    "Allocation",
    "allocate",
    "LqrPlane",
    "LqrDesign",
    "lqr",
    "Simulation",
    "simulate",
    "Recording",
    "workspace_map",
    "feasibility_margin",
    "ScriptRun",
    "run_script",
    "sweep",
    "RunError",
    "ScriptError",
    "paths",
]

PathLike = Union[str, "_os.PathLike[str]"]
F64 = NDArray[_np.float64]


def paths() -> str:
    """Where emns finds calibrations, the stdlib and experiments, and in which order
    (flag > environment > checkout > bundled), and where its stores live — what
    ``emns paths`` prints."""
    return str(_emns._paths_report())


# --- field models -------------------------------------------------------------------


def _points(points: ArrayLike) -> tuple[F64, bool]:
    """``(M, 3)`` float64 C-contiguous (no copy when it already is), and whether the caller
    gave one point ``(3,)``."""
    p = _np.ascontiguousarray(points, dtype=_np.float64)
    if p.ndim == 1:
        if p.shape != (3,):
            raise ValueError(
                f"points: shape {p.shape} — expected (3,) or (M, 3) positions in m"
            )
        return p.reshape(1, 3), True
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points: shape {p.shape} — expected (3,) or (M, 3) positions in m")
    return p, False


def _currents(currents: ArrayLike, n_coils: int) -> F64:
    c = _np.ascontiguousarray(currents, dtype=_np.float64)
    if c.ndim == 1:
        if c.shape != (n_coils,):
            raise ValueError(
                f"currents: shape {c.shape} — expected ({n_coils},) or (M, {n_coils}) in A, "
                "one per coil of this model"
            )
        return c.reshape(1, n_coils)
    if c.ndim != 2:
        raise ValueError(
            f"currents: shape {c.shape} — expected ({n_coils},) or (M, {n_coils}) in A"
        )
    return c


class FieldModel:
    """An eMNS field model: each coil a sum of MPEM multipole sources (per ampere), plus
    the calibration's constant background if it has one. Every method is vectorised over
    points: give ``(M, 3)`` positions (m) — or one ``(3,)`` position for single-point
    results — and currents ``(N,)`` for all points or ``(M, N)`` per point (A)."""

    __slots__ = ("_m",)

    def __init__(self, native: Any) -> None:
        self._m = native

    @classmethod
    def from_file(cls, path: PathLike) -> "FieldModel":
        """Load an MSRL MPEM calibration (``.yaml``) or an emns system file (``.toml``).
        A malformed file raises ``ValueError`` naming the file, line and key; a missing one
        ``FileNotFoundError``."""
        return cls(_emns.FieldModel.from_file(_os.fspath(path)))

    @classmethod
    def system(cls, name: str) -> "FieldModel":
        """A bundled (or installed) system by name: ``"octomag"``, ``"navion"``,
        ``"octomag-nominal"``, ``"navion-nominal"``."""
        return cls(_emns.FieldModel.system(name))

    @property
    def n_coils(self) -> int:
        """Number of coils N (columns of the actuation matrix)."""
        return int(self._m.n_coils)

    @property
    def name(self) -> str:
        """The system's name as the calibration states it."""
        return str(self._m.name)

    @property
    def coil_names(self) -> list[str]:
        """Coil names in column order."""
        return list(self._m.coil_names)

    @property
    def model_hash(self) -> str:
        """FNV-1a hash of the model's parameters (hex): the hash recordings store."""
        return str(self._m.model_hash)

    @property
    def source(self) -> str:
        """Where the model came from (a file or a system)."""
        return str(self._m.source)

    @property
    def workspace_m(self) -> list[list[float]] | None:
        """The calibrated box ``[[xmin, xmax], [ymin, ymax], [zmin, zmax]]`` (m), or None."""
        w = self._m.workspace_m
        return None if w is None else [list(r) for r in w]

    def actuation_matrix(self, points: ArrayLike) -> F64:
        """``A(p)`` (T/A, T/(m·A)): ``(M, 8, N)`` for ``(M, 3)`` points, ``(8, N)`` for one.
        Rows ``[bx, by, bz, dBx/dx, dBx/dy, dBx/dz, dBy/dy, dBy/dz]`` per ampere."""
        p, one = _points(points)
        a: F64 = self._m._actuation_matrix(p)
        return a[0] if one else a

    def field_gradient5(self, points: ArrayLike, currents: ArrayLike) -> F64:
        """``[b; g5]`` (T, T/m) at the points for the currents, background included:
        ``(M, 8)``, or ``(8,)`` for one point."""
        p, one = _points(points)
        fg: F64 = self._m._field_gradient5(p, _currents(currents, self.n_coils))
        return fg[0] if one else fg

    def field(self, points: ArrayLike, currents: ArrayLike) -> F64:
        """Field ``b`` (T) at the points for the currents (A), background included:
        ``(M, 3)``, or ``(3,)`` for one point."""
        fg = self.field_gradient5(points, currents)
        return fg[..., :3].copy()

    def gradient(self, points: ArrayLike, currents: ArrayLike) -> F64:
        """Full gradient ``∂b_i/∂x_j`` (T/m) at the points — symmetric and traceless:
        ``(M, 3, 3)``, or ``(3, 3)`` for one point."""
        p, one = _points(points)
        g: F64 = self._m._gradient(p, _currents(currents, self.n_coils))
        return g[0] if one else g

    def offset(self, points: ArrayLike) -> F64:
        """The constant background ``[b; g5]`` (T, T/m) — zero when the calibration has
        none: ``(M, 8)``, or ``(8,)`` for one point."""
        p, one = _points(points)
        o: F64 = self._m._offset(p)
        return o[0] if one else o

    def in_workspace(self, points: ArrayLike) -> NDArray[_np.bool_]:
        """Whether each point lies in the calibrated box (all True when none is stated)."""
        p, one = _points(points)
        w: NDArray[_np.bool_] = self._m._in_workspace(p)
        return w[:1] if one else w

    def __repr__(self) -> str:
        return str(self._m.__repr__())


# --- allocation ---------------------------------------------------------------------


@dataclass(frozen=True)
class Allocation:
    """Currents for the agents' tasks, as ``emns allocate --json`` reports them.

    Per-agent arrays have one row per agent: ``torque_nm`` (K, 3) N·m, ``force_n`` (K, 3)
    N, ``torque_pivot_nm`` (K, 3) N·m, ``field_t`` (K, 3) T, ``gradient_t_per_m`` (K, 5)
    T/m (MPEM packing)."""

    currents_a: F64
    unconstrained_currents_a: F64
    saturated: NDArray[_np.bool_]
    infeasible: bool
    norm2_a: float
    norm_inf_a: float
    condition_number: float
    rank: int
    residual: float
    residual_relative: float
    torque_nm: F64
    force_n: F64
    torque_pivot_nm: F64
    field_t: F64
    gradient_t_per_m: F64
    strategy: str
    saturation_policy: str
    field_model: str
    max_current_a: F64
    raw: dict[str, Any] = _field(repr=False)


def allocate(
    request: Union[Mapping[str, Any], PathLike, None] = None, **keys: Any
) -> Allocation:
    """Currents for the agents' tasks with a strategy and a saturation policy — the request
    keys of ``emns allocate`` (``calibration`` | ``system``, ``strategy``,
    ``max_current_a``, ``saturation``, ``agents``), given as a dict, as keywords, or as
    the path of a request file.

    >>> emns.allocate(system="octomag", strategy="one_step", agents=[{"magnet": [0, 0, 0],
    ...     "lever_m": 0.0205, "moment_am2": 0.1, "torque_body_nm": [1e-3, 0]}]).currents_a
    """
    if isinstance(request, (str, _os.PathLike)):
        if keys:
            raise TypeError("allocate: give a request file or request keys, not both")
        origin = _Path(request)
        try:
            text = origin.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise FileNotFoundError(
                f"{origin}: cannot read the request: no such file — check the path"
            ) from None
    else:
        body: dict[str, Any] = dict(request or {})
        body.update(keys)
        text = _json.dumps(body, default=_jsonable)
        origin = _Path.cwd() / "<request>"
    v: dict[str, Any] = _emns._allocate(text, _os.fspath(origin))
    agents = v["agents"]

    def rows(key: str, width: int) -> F64:
        return _np.array([a[key] for a in agents], dtype=_np.float64).reshape(len(agents), width)

    return Allocation(
        currents_a=_np.array(v["currents_a"], dtype=_np.float64),
        unconstrained_currents_a=_np.array(v["unconstrained_currents_a"], dtype=_np.float64),
        saturated=_np.array(v["saturated"], dtype=bool),
        infeasible=bool(v["infeasible"]),
        norm2_a=float(v["norm2_a"]),
        norm_inf_a=float(v["norm_inf_a"]),
        condition_number=float(v["condition_number"]),
        rank=int(v["rank"]),
        residual=float(v["residual"]),
        residual_relative=float(v["residual_relative"]),
        torque_nm=rows("torque_nm", 3),
        force_n=rows("force_n", 3),
        torque_pivot_nm=rows("torque_pivot_nm", 3),
        field_t=rows("field_t", 3),
        gradient_t_per_m=rows("gradient_t_per_m", 5),
        strategy=str(v["strategy"]),
        saturation_policy=str(v["saturation_policy"]),
        field_model=str(v["field_model"]),
        max_current_a=_np.array(v["max_current_a"], dtype=_np.float64),
        raw=v,
    )


def _jsonable(x: Any) -> Any:
    """NumPy arrays and scalars in a request become JSON lists and numbers."""
    if isinstance(x, _np.ndarray):
        return x.tolist()
    if isinstance(x, _np.generic):
        return x.item()
    if isinstance(x, _os.PathLike):
        return _os.fspath(x)
    raise TypeError(f"{type(x).__name__} is not a JSON value of an allocation request")


# --- LQR ----------------------------------------------------------------------------


@dataclass(frozen=True)
class LqrPlane:
    """One plane's design (α or β; they are equal, the joints being symmetric). State
    ``x = [actuator angle, pendulum angle, actuator rate, pendulum rate]`` (rad, rad/s);
    ``u = −K x (+ k_i ∫(setpoint − actuator angle))`` in N·m (torque paradigm) or rad
    (field paradigm)."""

    A: F64
    B: F64
    Ad: F64
    Bd: F64
    Q: F64
    R: F64
    K: F64
    k_i: float
    closed_loop_eigenvalues: NDArray[_np.complex128]
    spectral_radius: float
    spectral_radius_with_integrator: float


@dataclass(frozen=True)
class LqrDesign:
    """``emns lqr --json`` as arrays: the parameters and the α and β planes."""

    parameters: dict[str, Any]
    alpha: LqrPlane
    beta: LqrPlane


def _plane(p: Mapping[str, Any]) -> LqrPlane:
    eig = _np.array([complex(re, im) for re, im in p["closed_loop_eigenvalues"]])
    return LqrPlane(
        A=_np.array(p["A"], dtype=_np.float64),
        B=_np.array(p["B"], dtype=_np.float64),
        Ad=_np.array(p["Ad"], dtype=_np.float64),
        Bd=_np.array(p["Bd"], dtype=_np.float64),
        Q=_np.array(p["Q"], dtype=_np.float64),
        R=_np.array(p["R"], dtype=_np.float64),
        K=_np.array(p["K"], dtype=_np.float64),
        k_i=float(p["k_i"]),
        closed_loop_eigenvalues=eig,
        spectral_radius=float(p["spectral_radius"]),
        spectral_radius_with_integrator=float(p["spectral_radius_with_integrator"]),
    )


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _num(x: Any) -> str:
    """A number as the command line takes it, losslessly (Python's repr round-trips)."""
    if isinstance(x, (bool, _np.bool_)):
        raise TypeError("a number is expected, not a bool")
    return repr(float(x)) if not isinstance(x, (int, _np.integer)) else str(int(x))


def _nums(v: Union[float, Iterable[float]]) -> str:
    if isinstance(v, str):
        return v
    if isinstance(v, Iterable):
        return ",".join(_num(x) for x in v)
    return _num(v)


def lqr(
    agent: str | None = None,
    *,
    setup: str | None = None,
    paradigm: str | None = None,
    rate_hz: float | None = None,
    q: Sequence[float] | None = None,
    r: float | None = None,
    field_t: float = 0.025,
) -> LqrDesign:
    """The linear plane models of an agent and their LQR(I) design at a rate — ``emns lqr``.

    ``agent``: a shipped agent name or a path; or ``setup``: its ``[control]`` weights apply
    and its system gives the rate. ``paradigm``: ``"torque"`` or ``"field"`` (field
    magnitude ``field_t`` in T). ``q``: the four state weights (q_α, q_φ, q_α̇, q_φ̇);
    ``r``: the torque-equivalent input weight (per (N·m)²)."""
    argv: list[str] = []
    if agent is not None:
        argv += ["--agent", _os.fspath(agent)]
    if setup is not None:
        argv += ["--setup", setup]
    if paradigm is not None:
        argv += ["--paradigm", paradigm]
    if rate_hz is not None:
        argv += ["--rate-hz", _num(rate_hz)]
    if q is not None:
        argv += ["--q", _nums(q)]
    if r is not None:
        argv += ["--r", _num(r)]
    argv += ["--field-t", _num(field_t)]
    v = _emns._lqr(argv)
    return LqrDesign(
        parameters=dict(v["parameters"]),
        alpha=_plane(v["planes"]["alpha"]),
        beta=_plane(v["planes"]["beta"]),
    )


# --- simulated runs -----------------------------------------------------------------


def _frame(columns: list[str], values: F64) -> "pandas.DataFrame":
    try:
        import pandas
    except ImportError:  # pragma: no cover - the message is the point
        raise ImportError(
            "emns: tick tables are pandas DataFrames — `pip install pandas` (or ask for "
            "`.tick_array` and `.tick_columns`)"
        ) from None
    df = pandas.DataFrame(values, columns=columns, copy=False)
    return df


@dataclass(frozen=True)
class Simulation:
    """One closed-loop run on the simulated rig, as ``emns simulate`` reports it.

    ``ticks``: a DataFrame with the ``--csv`` columns (``t`` s; per agent ``NAME.alpha …
    NAME.theta`` true angles rad, ``NAME.meas_*`` measured rad, ``NAME.tau_x, tau_y`` N·m
    or ``NAME.u_alpha, u_beta`` rad; per coil ``coilK.i_cmd``, ``coilK.i`` A and
    ``coilK.sat`` 0/1; ``i_cmd`` the commanded current, ``i`` the drivers' actual output).
    ``summary``: the text the command prints; ``outcome``: the judged numbers (per agent
    upright, RMS and max angles; ``p98_largest_current_a``/``max_largest_current_a`` of the
    actual currents, ``p98_largest_command_a``/``max_largest_command_a`` of the commanded
    ones); ``safety``: one line per safety event; ``recording``: the recording's report
    (with ``record=``)."""

    summary: str
    upright: bool
    outcome: dict[str, Any]
    safety: list[str]
    preflight: list[str]
    stop: str | None
    recording: str | None
    tick_columns: list[str]
    tick_array: F64 = _field(repr=False)

    @property
    def ticks(self) -> "pandas.DataFrame":
        """The ticks as a pandas DataFrame (the array is shared, not copied)."""
        return _frame(self.tick_columns, self.tick_array)


def _simulation(d: Mapping[str, Any]) -> Simulation:
    return Simulation(
        summary=str(d["summary"]),
        upright=bool(d["upright"]),
        outcome=dict(d["outcome"]),
        safety=list(d["safety"]),
        preflight=list(d["preflight"]),
        stop=d["stop"],
        recording=d["recording"],
        tick_columns=list(d.get("columns", [])),
        tick_array=d.get("ticks", _np.zeros((0, 0))),
    )


def simulate(
    setup: str,
    *,
    paradigm: str = "torque",
    duration_s: float,
    seed: int = 1,
    calibration: PathLike | None = None,
    true_calibration: PathLike | None = None,
    field_t: float = 0.025,
    allocation: str | None = None,
    saturation: str = "report",
    release_at: Union[float, Sequence[float]] = 0.5,
    integrator_until: float | None = None,
    no_integrator: bool = False,
    tilt_deg: Sequence[float] | None = None,
    offset_deg: Sequence[float] | None = None,
    noise_rad: float = 1e-4,
    latency_s: float = 0.005,
    push: Sequence[str] = (),
    move_pivot: Sequence[str] = (),
    judge_from: float | None = None,
    driver_delay_periods: int = 0,
    no_interaction: bool = False,
    csv: PathLike | None = None,
    record: PathLike | None = None,
    record_encoding: str | None = None,
    keep_ticks: bool = True,
    progress: bool | None = None,
) -> Simulation:
    """Run a setup's closed loop on the simulated rig — ``emns simulate`` with the same
    options (``duration_s`` is ``--duration``; pushes ``"agent:t:τx,τy:dur"`` and pivot
    moves ``"agent:x,y,z:speed"`` as for the command; angles in degrees where the flag is).

    The run holds no Python lock; Ctrl-C (KeyboardInterrupt) ramps it down exactly as the
    command's Ctrl-C does (coils to zero, the recording finalized) and is re-raised — the
    ticks computed so far are discarded. A run that stops early (a safety stop) raises
    ``RunError``; its ``result`` attribute holds the Simulation. Bad options raise
    ``ValueError`` with the command's message. A progress bar (run time in s of
    ``duration_s``) shows when tqdm is installed and ``progress`` is not False."""
    argv = ["--setup", setup, "--paradigm", paradigm, "--duration", _num(duration_s)]
    argv += ["--seed", str(int(seed)), "--field-t", _num(field_t)]
    argv += ["--saturation", saturation, "--release-at", _nums(release_at)]
    argv += ["--noise-rad", _num(noise_rad), "--latency-s", _num(latency_s)]
    argv += ["--driver-delay-periods", str(int(driver_delay_periods))]
    for name, value in (
        ("calibration", calibration),
        ("true_calibration", true_calibration),
        ("csv", csv),
        ("record", record),
    ):
        if value is not None:
            argv += [_flag(name), _os.fspath(value)]
    if allocation is not None:
        argv += ["--allocation", allocation]
    if integrator_until is not None:
        argv += ["--integrator-until", _num(integrator_until)]
    if no_integrator:
        argv += ["--no-integrator"]
    if tilt_deg is not None:
        argv += ["--tilt-deg", _nums(tilt_deg)]
    if offset_deg is not None:
        argv += ["--offset-deg", _nums(offset_deg)]
    for p in push:
        argv += ["--push", p]
    for m in move_pivot:
        argv += ["--move-pivot", m]
    if judge_from is not None:
        argv += ["--judge-from", _num(judge_from)]
    if no_interaction:
        argv += ["--no-interaction"]
    if record_encoding is not None:
        argv += ["--record-encoding", record_encoding]
    bar = _progress_bar(round(float(duration_s), 3), progress, "s", "simulate")
    try:
        d = _emns._simulate(argv, keep_ticks, _run_time_to(bar))
    except RunError as e:
        result = getattr(e, "result", None)
        if result is not None:
            setattr(e, "result", _simulation(result))
        raise
    finally:
        if bar is not None:
            bar.close()
    return _simulation(d)


def _run_time_to(bar: Any) -> Callable[[float], None] | None:
    """The progress callback of a run: the bar follows the run time (s)."""
    if bar is None:
        return None
    return lambda t_s: _bar_to(bar, round(t_s, 3))


# --- recordings ---------------------------------------------------------------------


class Recording:
    """An emns recording (MCAP, JSON or protobuf encoded; a split recording's parts) read
    on demand: the header at once, ticks and channels when asked, only the chunks a window
    needs — a one-hour recording opens in bounded memory.

    >>> rec = emns.Recording("run.mcap")
    >>> rec.ticks(from_s=10, to_s=20).plot(x="t", y="a.alpha")
    """

    def __init__(self, path: Union[PathLike, Sequence[PathLike]]) -> None:
        if isinstance(path, (str, _os.PathLike)):
            self._paths = [_os.fspath(path)]
        else:
            self._paths = [_os.fspath(p) for p in path]
        self._info: dict[str, Any] = _emns._recording_info(self._paths)

    @property
    def name(self) -> str:
        """The file, or the first and last part of a split recording."""
        return str(self._info["name"])

    @property
    def channels(self) -> list[dict[str, Any]]:
        """Per channel: ``topic``, ``schema``, ``message_encoding``, ``messages``."""
        return list(self._info["channels"])

    @property
    def topics(self) -> list[str]:
        """The recorded topics."""
        return [c["topic"] for c in self._info["channels"]]

    @property
    def metadata(self) -> dict[str, dict[str, str]]:
        """Metadata records by name (``emns.run``: provenance and setup; ``emns.end``: how
        the run ended)."""
        return dict(self._info["metadata"])

    @property
    def agents(self) -> list[str]:
        """Agent names (setup order)."""
        return list(self._info["agents"])

    @property
    def time_span_s(self) -> tuple[float, float]:
        """First and last log time (s of run time)."""
        t0, t1 = self._info["time_span_s"]
        return float(t0), float(t1)

    @property
    def complete(self) -> bool:
        """The file was closed properly (``emns recover`` repairs one that was not)."""
        return bool(self._info["complete"])

    @property
    def damage(self) -> str | None:
        """Why reading stops before the end of the file, if it does."""
        d = self._info["damage"]
        return None if d is None else str(d)

    def channel(
        self, topic: str, from_s: float | None = None, to_s: float | None = None
    ) -> list[dict[str, Any]]:
        """The decoded messages of one channel (records as dicts), optionally within a
        run-time window (s, inclusive)."""
        return list(_emns._recording_channel(self._paths, topic, from_s, to_s))

    def events(self) -> list[dict[str, Any]]:
        """The ``/events`` channel (preflight, releases, script events…)."""
        return self.channel("/events") if "/events" in self.topics else []

    def expectations(self) -> list[dict[str, Any]]:
        """The script's ``/expectations`` (passed, message, where)."""
        return self.channel("/expectations") if "/expectations" in self.topics else []

    def tick_array(
        self, from_s: float | None = None, to_s: float | None = None
    ) -> tuple[list[str], F64]:
        """The ticks within a run-time window as ``(columns, array (T, C))``."""
        cols, arr = _emns._recording_ticks(self._paths, from_s, to_s)
        return list(cols), arr

    def ticks(
        self, from_s: float | None = None, to_s: float | None = None
    ) -> "pandas.DataFrame":
        """The ticks within a run-time window (s, inclusive) as a DataFrame with the
        ``emns export`` columns (those of ``emns simulate --csv``)."""
        cols, arr = self.tick_array(from_s, to_s)
        return _frame(cols, arr)

    def iter_ticks(
        self, chunk_s: float = 60.0, from_s: float | None = None, to_s: float | None = None
    ) -> Iterator["pandas.DataFrame"]:
        """The ticks in consecutive windows of ``chunk_s`` seconds of run time, each a
        DataFrame (windows ``[t, t + chunk_s)``, the last one up to ``to_s`` inclusive): a
        whole recording of any length, processed in the memory of one window.

        >>> peak_a = max(df["coil0.i"].abs().max() for df in rec.iter_ticks(chunk_s=120))"""
        if not chunk_s > 0:
            raise ValueError(f"chunk_s = {chunk_s}: a window length in s, > 0")
        t0, t1 = self.time_span_s
        start = t0 if from_s is None else max(float(from_s), t0)
        end = t1 if to_s is None else min(float(to_s), t1)
        # each window is read with a margin (under a period) and cut on the ticks' own
        # times, so no tick falls between two windows or into both
        margin_s = 1e-3
        first = True
        while start <= end:
            stop = start + chunk_s
            last = stop > end
            cols, arr = self.tick_array(max(start - margin_s, 0.0), end if last else stop + margin_s)
            keep = _np.ones(arr.shape[0], dtype=bool)
            if arr.shape[0]:
                if not first or from_s is not None:
                    keep &= arr[:, 0] >= start
                if not last:
                    keep &= arr[:, 0] < stop
            yield _frame(cols, arr[keep])
            if last:
                return
            start, first = stop, False

    def __repr__(self) -> str:
        t0, t1 = self.time_span_s
        return f"Recording({self.name!r}, {len(self.channels)} channels, {t0:.3f}–{t1:.3f} s)"


# --- workspace maps -----------------------------------------------------------------


def _map_argv(
    system: str | None,
    calibration: PathLike | None,
    paradigm: str,
    moment_am2: float,
    lever_m: float,
    tau_max_nm: float,
    field_t: float,
    i_max_a: float | None,
    second_agent_m: Sequence[float] | None,
) -> list[str]:
    argv = ["--paradigm", paradigm, "--moment", _num(moment_am2), "--lever", _num(lever_m)]
    argv += ["--tau-max", _num(tau_max_nm), "--field-t", _num(field_t), "--quiet"]
    if system is not None:
        argv += ["--system", system]
    if calibration is not None:
        argv += ["--calibration", _os.fspath(calibration)]
    if i_max_a is not None:
        argv += ["--i-max", _num(i_max_a)]
    if second_agent_m is not None:
        argv += ["--second-agent", _nums(second_agent_m)]
    return argv


def _progress_bar(total: float | None, show: bool | None, unit: str, desc: str) -> Any:
    """A tqdm bar when tqdm is installed (and ``show`` is not False), else None."""
    if show is False:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm(total=total, unit=unit, desc=desc, leave=False)


def _bar_to(bar: Any, value: float, total: float | None = None) -> None:
    """Move a bar (or nothing) to ``value`` (of ``total`` when given)."""
    if bar is None:
        return
    if total is not None:
        bar.total = total
    bar.n = value
    bar.refresh()


def workspace_map(
    *,
    system: str | None = None,
    calibration: PathLike | None = None,
    paradigm: str,
    line: Union[str, tuple[Sequence[float], Sequence[float], int], None] = None,
    grid: Sequence[float] | None = None,
    step: float | None = None,
    moment_am2: float = 1.8,
    lever_m: float = 0.033,
    tau_max_nm: float = 0.01,
    field_t: float = 0.025,
    i_max_a: float | None = None,
    second_agent_m: Sequence[float] | None = None,
    progress: bool | None = None,
) -> "pandas.DataFrame":
    """The feasibility margin over a line or a grid — ``emns workspace`` as a DataFrame with
    its CSV columns ``px, py, pz`` (m) and ``fm_a`` (A): FM_τ (``paradigm="torque"``: a
    moment ``moment_am2`` at ``lever_m`` from its pivot, torques up to ``tau_max_nm``) or
    FM_b (``"field"``: fields of ``field_t``), under the system's current limits or
    ``i_max_a``.

    ``line``: ``((x0, y0, z0), (x1, y1, z1), N)`` or the flag's text; ``grid``: ``(xmin,
    xmax, ymin, ymax, zmin, zmax)`` with ``step`` (m). A progress bar shows when tqdm is
    installed; Ctrl-C stops the map (KeyboardInterrupt, nothing returned)."""
    argv = _map_argv(system, calibration, paradigm, moment_am2, lever_m, tau_max_nm,
                     field_t, i_max_a, second_agent_m)
    if line is not None:
        if isinstance(line, str):
            argv += ["--line", line]
        else:
            p0, p1, n = line
            argv += ["--line", f"{_nums(p0)}:{_nums(p1)}:{int(n)}"]
    if grid is not None:
        argv += ["--grid", _nums(grid)]
    if step is not None:
        argv += ["--step", _num(step)]
    bar = _progress_bar(0, progress, "pt", "feasibility margin")

    def tick(done: int, total: int) -> None:
        _bar_to(bar, done, total)

    try:
        pts, fm = _emns._workspace(argv, None, tick)
    finally:
        if bar is not None:
            bar.close()
    data = _np.column_stack([pts, fm])
    return _frame(["px", "py", "pz", "fm_a"], data)


def feasibility_margin(
    points: ArrayLike,
    *,
    system: str | None = None,
    calibration: PathLike | None = None,
    paradigm: str,
    moment_am2: float = 1.8,
    lever_m: float = 0.033,
    tau_max_nm: float = 0.01,
    field_t: float = 0.025,
    i_max_a: float | None = None,
    second_agent_m: Sequence[float] | None = None,
) -> F64:
    """The feasibility margin (A) at each of ``points`` (M, 3) or one point (3,) — the
    numbers of ``workspace_map`` (same options) at positions of your choosing."""
    p, one = _points(points)
    argv = _map_argv(system, calibration, paradigm, moment_am2, lever_m, tau_max_nm,
                     field_t, i_max_a, second_agent_m)
    # the map's own points are not used: any one-point line defines the model and limits
    argv += ["--line", "0,0,0:0,0,0:2"]
    _, fm = _emns._workspace(argv, p, None)
    out: F64 = fm
    return out[:1] if one else out


# --- scripts ------------------------------------------------------------------------


@dataclass(frozen=True)
class ScriptRun:
    """A scripted run on the simulated rig, as ``emns script`` reports it.

    ``expectations``: per ``expect``/``check`` call ``passed``, ``at`` (file:line),
    ``message``; ``reports``: what the script ``report``-ed; ``parameters``: the declared
    parameters and their values; ``preflights``: the lines of every preflight of the run
    (the envelope of what the coils had to do); ``log``: the run log; ``safety``: one line
    per safety event; ``ticks``: the ``--csv`` columns as a DataFrame."""

    exit_code: int
    passed: bool
    expectations: list[dict[str, Any]]
    reports: dict[str, Any]
    parameters: dict[str, str]
    preflights: list[list[str]]
    log: list[str]
    safety: list[str]
    end_s: float
    coils_at_zero: bool
    recording: str | None
    error: str | None
    tick_columns: list[str]
    tick_array: F64 = _field(repr=False)

    @property
    def ticks(self) -> "pandas.DataFrame":
        """Every tick as a DataFrame (``keep_ticks=True``)."""
        return _frame(self.tick_columns, self.tick_array)


def _script_run(d: Mapping[str, Any]) -> ScriptRun:
    ex = list(d["expectations"])
    return ScriptRun(
        exit_code=int(d["exit_code"]),
        passed=int(d["exit_code"]) == 0,
        expectations=ex,
        reports=dict(d["reports"]),
        parameters=dict(d["parameters"]),
        preflights=[list(p) for p in d["preflights"]],
        log=list(d["log"]),
        safety=list(d["safety"]),
        end_s=float(d["end_s"]),
        coils_at_zero=bool(d["coils_at_zero"]),
        recording=d["recording"],
        error=d["error"],
        tick_columns=list(d.get("columns", [])),
        tick_array=d.get("ticks", _np.zeros((0, 0))),
    )


def run_script(
    path: PathLike,
    params: Mapping[str, Any] | None = None,
    *,
    seed: int = 1,
    setup: str | None = None,
    calibration: PathLike | None = None,
    true_calibration: PathLike | None = None,
    perturb: str | None = None,
    record: PathLike | None = None,
    record_encoding: str | None = None,
    max_duration_s: float | None = None,
    keep_ticks: bool = True,
    progress: bool | None = None,
) -> ScriptRun:
    """Run an experiment script on the simulated rig — ``emns script`` with ``params`` as
    its ``--set name=value`` overrides, ``perturb`` as ``--perturb-true`` (e.g.
    ``"gain=0.03,shift_mm=1,seed=4"``).

    Failed expectations are a result (``passed`` False, ``exit_code`` 1); a script error
    raises ``ScriptError`` (``file``, ``line``, and ``result``: the ScriptRun); a safety
    stop raises ``RunError`` (``result``). Ctrl-C aborts the script as the command's does —
    the coils ramp to zero, the recording is finalized — and raises KeyboardInterrupt (a
    second Ctrl-C zeroes the coils at once). A progress bar of the run time (s; of
    ``max_duration_s`` when given) shows when tqdm is installed and ``progress`` is not
    False."""
    argv = [_os.fspath(path), "--quiet", "--seed", str(int(seed))]
    for k, v in (params or {}).items():
        argv += ["--set", f"{k}={v}"]
    for flag, value in (
        ("--setup", setup),
        ("--calibration", calibration),
        ("--true-calibration", true_calibration),
        ("--record", record),
    ):
        if value is not None:
            argv += [flag, _os.fspath(value)]
    if perturb is not None:
        argv += ["--perturb-true", perturb]
    if record_encoding is not None:
        argv += ["--record-encoding", record_encoding]
    if max_duration_s is not None:
        argv += ["--max-duration", _num(max_duration_s)]
    bar = _progress_bar(max_duration_s, progress, "s", _Path(path).name)
    try:
        d = _emns._run_script(argv, keep_ticks, _run_time_to(bar))
    except (ScriptError, RunError) as e:
        result = getattr(e, "result", None)
        if result is not None:
            setattr(e, "result", _script_run(result))
        raise
    finally:
        if bar is not None:
            bar.close()
    return _script_run(d)


# --- sweeps -------------------------------------------------------------------------


class sweep:
    """Studies of ``emns sweep``: ``sweep.run(plan, out, jobs)`` runs a plan's runs into a
    folder (resumable; what the command prints goes to stdout), ``sweep.read(out)`` gives
    its table (``results.parquet``) as a DataFrame."""

    @staticmethod
    def run(
        plan: PathLike,
        out: PathLike,
        jobs: int | None = None,
        progress: bool | None = None,
    ) -> None:
        """Run the plan's runs not yet in ``out`` on ``jobs`` threads (default: every core).
        A progress bar (runs) shows when tqdm is installed and ``progress`` is not False.
        Ctrl-C starts no new run, lets the running ones finish — every finished run is kept,
        the same call resumes — and raises KeyboardInterrupt."""
        argv = ["run", _os.fspath(plan), "--out", _os.fspath(out), "--quiet"]
        if jobs is not None:
            argv += ["--jobs", str(int(jobs))]
        bar = _progress_bar(None, progress, "run", "sweep")
        try:
            _emns._sweep(argv, None if bar is None else lambda done, todo: _bar_to(bar, done, todo))
        finally:
            if bar is not None:
                bar.close()

    @staticmethod
    def read(out: PathLike) -> "pandas.DataFrame":
        import pandas

        path = _Path(out) / "results.parquet"
        if not path.exists():
            raise FileNotFoundError(f"{path}: no study table — run `emns.sweep.run(plan, {str(out)!r})` first")
        return pandas.read_parquet(path)
