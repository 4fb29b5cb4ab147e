"""``emns.mag_manip`` side by side with MSRL's own ``mag_manip`` (PyPI ``mag-manip`` 3.0.0,
the SWIG wrapper of the C++ MPEM library): every drop-in method returns what ``mag_manip``
returns — same shapes, values within 1e-10 of the result's magnitude — over the golden
points of ``reference/mpem`` and 10 000 random points and currents per bundled calibration.

The C-Mag calibration has a constant background (its ``Offset`` pseudo-coil). In
``mag_manip`` 3.0.0 that background is scaled by a value it does not initialise: the same
call gives the field with the background, without it, or with a fraction of it, from one
process (or call) to the next (seen here in 2026-12). The reference C++ MPEM adds it once
(``reference/mpem/README.md``; emns is checked against those golden values in
``test_api.py``). So the C-Mag comparison here runs on the file without its ``Offset`` entry
— the eight coils, compared exactly — and ``test_the_cmag_background_is_added_once`` checks
that emns's full model is that plus the golden background.

``mag_manip`` imports only with NumPy < 2, so CI runs this file in a second virtual
environment (``.ci/python_check.sh``) with ``EMNS_REQUIRE_MAG_MANIP=1``: there a missing
``mag_manip`` fails the run instead of skipping it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest

if os.environ.get("EMNS_REQUIRE_MAG_MANIP") == "1":
    from mag_manip import mag_manip as theirs
else:
    theirs = pytest.importorskip("mag_manip.mag_manip")

from emns import mag_manip as ours

ROOT = Path(__file__).resolve().parents[2]
CALIBRATIONS = {
    "octomag": ROOT / "calibrations/msrl/OctoMag_Calibration.yaml",
    "navion": ROOT / "calibrations/msrl/Navion_2-1_Calibration_25-05-2022.yaml",
    "cmag": ROOT / "calibrations/msrl/C_Mag_Calibration_06-25-2015.yaml",
}
GOLDEN = {
    "octomag": ["octomag_mpem_golden.csv", "octomag_mpem_golden_holdout.csv"],
    "navion": ["navion_2-1_mpem_golden.csv", "navion_2-1_mpem_golden_holdout.csv"],
    "cmag": ["cmag_2015_offset_mpem_golden.csv"],
}
RANDOM_POINTS = 10_000
RTOL = 1e-10


def close(a: np.ndarray, b: np.ndarray, what: str) -> None:
    """Same shape; per column (one point's result) within RTOL of that column's size."""
    assert a.shape == b.shape, f"{what}: shape {a.shape} vs mag_manip {b.shape}"
    a2 = a.reshape(a.shape[0], -1) if a.ndim > 1 else a.reshape(-1, 1)
    b2 = b.reshape(b.shape[0], -1) if b.ndim > 1 else b.reshape(-1, 1)
    scale = np.maximum(np.abs(b2).max(axis=0), 1e-300)
    err = (np.abs(a2 - b2).max(axis=0) / scale).max()
    assert err <= RTOL, f"{what}: relative difference {err:.3e} > {RTOL}"


def golden_points(name: str) -> np.ndarray:
    rows = []
    for f in GOLDEN[name]:
        data = np.genfromtxt(ROOT / "reference/mpem" / f, delimiter=",", names=True)
        rows.append(np.column_stack([data["px"], data["py"], data["pz"]]))
    return np.vstack(rows)


def random_points(cal: Any, n: int, rng: np.random.Generator) -> np.ndarray:
    """Points in (and a little beyond) the calibrated box."""
    ws = np.array(_workspace(cal))
    lo, hi = ws[:, 0], ws[:, 1]
    pad = 0.1 * (hi - lo)
    return rng.uniform(lo - pad, hi + pad, size=(n, 3))


def _workspace(path: Path) -> list[list[float]]:
    import emns

    ws = emns.FieldModel.from_file(path).workspace_m
    assert ws is not None
    return ws


def without_offset(path: Path, out: Path) -> Path:
    """The calibration without its ``Offset`` pseudo-coil (list entry and block)."""
    kept, skipping = [], False
    for line in path.read_text().splitlines(keepends=True):
        if line.strip() == "- Offset":
            continue
        if line.startswith("Offset:"):
            skipping = True
            continue
        if skipping and line[:1].strip():
            skipping = False
        if not skipping:
            kept.append(line)
    out.write_text("".join(kept))
    return out


@pytest.fixture(scope="session")
def cmag_coils_only(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return without_offset(CALIBRATIONS["cmag"], tmp_path_factory.mktemp("cal") / "cmag_coils.yaml")


def test_the_cmag_background_is_added_once(cmag_coils_only: Path) -> None:
    import emns

    full = emns.FieldModel.from_file(CALIBRATIONS["cmag"])
    coils = emns.FieldModel.from_file(cmag_coils_only)
    pts = golden_points("cmag")
    rng = np.random.default_rng(11)
    cur = rng.uniform(-8, 8, size=(len(pts), full.n_coils))
    np.testing.assert_array_equal(full.actuation_matrix(pts), coils.actuation_matrix(pts))
    assert not np.any(coils.offset(pts)) and np.all(np.abs(full.offset(pts)).max(axis=1) > 0)
    np.testing.assert_allclose(
        full.field_gradient5(pts, cur),
        coils.field_gradient5(pts, cur) + full.offset(pts),
        rtol=1e-12,
        atol=1e-15,
    )


@pytest.fixture(params=sorted(CALIBRATIONS))
def models(
    request: pytest.FixtureRequest, cmag_coils_only: Path
) -> tuple[str, Any, Any, Any, Any]:
    name = request.param
    path = str(cmag_coils_only if name == "cmag" else CALIBRATIONS[name])
    fo, ft = ours.ForwardModelMPEM(), theirs.ForwardModelMPEM()
    bo, bt = ours.BackwardModelMPEML2(), theirs.BackwardModelMPEML2()
    for m in (fo, ft, bo, bt):
        m.setCalibrationFile(path)
    return name, fo, ft, bo, bt


def test_descriptions_match(models: tuple[str, Any, Any, Any, Any]) -> None:
    name, fo, ft, bo, bt = models
    assert fo.isValid() and ft.isValid()
    assert fo.getNumCoils() == ft.getNumCoils() == bo.getNumCoils() == bt.getNumCoils()
    assert fo.getName() == ft.getName() == bo.getName() == bt.getName()
    assert not ours.ForwardModelMPEM().isValid() and not theirs.ForwardModelMPEM().isValid()


def test_forward_batches_over_golden_and_random_points(
    models: tuple[str, Any, Any, Any, Any],
) -> None:
    name, fo, ft, _, _ = models
    rng = np.random.default_rng(20261221)
    n = fo.getNumCoils()
    pts = np.vstack([golden_points(name), random_points(CALIBRATIONS[name], RANDOM_POINTS, rng)])
    # (3, M) batches, as mag_manip takes them, each with its own random currents (its
    # batch forms take one current vector); mag_manip needs about 7 ms per point for a
    # gradient, so the 10 000 points go through computeFieldGradient5sFromCurrents (field
    # and gradient: the whole forward result) and computeFieldsFromCurrents, and every
    # tenth batch through computeGradient5sFromCurrents as well
    for k, chunk in enumerate(np.array_split(pts, 10)):
        positions = np.ascontiguousarray(chunk.T)
        currents = rng.uniform(-8.0, 8.0, size=n)
        methods = ["computeFieldsFromCurrents", "computeFieldGradient5sFromCurrents"]
        if k == 0:
            methods.append("computeGradient5sFromCurrents")
        for method in methods:
            close(
                getattr(fo, method)(positions, currents),
                getattr(ft, method)(positions, currents),
                f"{name} {method} (batch {k})",
            )
    # (mag_manip takes about 7 ms per single-point call: every 50th point)
    for m in range(0, pts.shape[0], 50):
        p = pts[m]
        c = rng.uniform(-8.0, 8.0, size=n)
        for method, args in (
            ("getActuationMatrix", (p,)),
            ("getFieldActuationMatrix", (p,)),
            ("computeFieldFromCurrents", (p, c)),
            ("computeGradient5FromCurrents", (p, c)),
            ("computeFieldGradient5FromCurrents", (p, c)),
        ):
            close(getattr(fo, method)(*args), getattr(ft, method)(*args), f"{name} {method}")
        assert fo.pointInWorkspace(p) == ft.pointInWorkspace(p), f"{name} pointInWorkspace {p}"


def test_forward_cached_forms(models: tuple[str, Any, Any, Any, Any]) -> None:
    name, fo, ft, _, _ = models
    rng = np.random.default_rng(7)
    n = fo.getNumCoils()
    for p in random_points(CALIBRATIONS[name], 50, rng):
        fo.setCachedPosition(p)
        ft.setCachedPosition(p)
        close(fo.getCachedPosition(), ft.getCachedPosition(), "getCachedPosition")
        c = rng.uniform(-8.0, 8.0, size=n)
        for method in (
            "computeFieldFromCurrentsCached",
            "computeGradient5FromCurrentsCached",
            "computeFieldGradient5FromCurrentsCached",
        ):
            close(getattr(fo, method)(c), getattr(ft, method)(c), f"{name} {method}")


def test_backward_model_over_random_points(models: tuple[str, Any, Any, Any, Any]) -> None:
    name, _, _, bo, bt = models
    rng = np.random.default_rng(99)
    pts = random_points(CALIBRATIONS[name], 2_000, rng)
    fields = rng.uniform(-0.02, 0.02, size=(pts.shape[0], 3))
    grads = rng.uniform(-0.2, 0.2, size=(pts.shape[0], 5))
    dipoles = rng.normal(size=(pts.shape[0], 3))
    grad3 = rng.uniform(-0.2, 0.2, size=(pts.shape[0], 3))
    calls: list[tuple[str, Callable[[int], tuple[Any, ...]]]] = [
        ("getActuationMatrixInverse", lambda m: (pts[m],)),
        ("getFieldActuationMatrixInverse", lambda m: (pts[m],)),
        ("computeCurrentsFromField", lambda m: (pts[m], fields[m])),
        ("computeCurrentsFromFieldGradient5", lambda m: (pts[m], fields[m], grads[m])),
        (
            "computeCurrentsFromFieldDipoleGradient3",
            lambda m: (pts[m], fields[m], dipoles[m], grad3[m]),
        ),
    ]
    for m in range(0, pts.shape[0], 10):
        for method, args in calls:
            close(
                getattr(bo, method)(*args(m)),
                getattr(bt, method)(*args(m)),
                f"{name} {method} at {pts[m]}",
            )
    sl = slice(0, 200)
    P, F, G, D, G3 = (np.ascontiguousarray(x[sl].T) for x in (pts, fields, grads, dipoles, grad3))
    close(bo.computeCurrentsFromFields(P, F), bt.computeCurrentsFromFields(P, F), "Fields")
    # mag_manip's computeCurrentsFromFieldGradient5s accepts exactly 3 positions (its
    # check reads `gradients.cols() != 3`, backward_model.cpp): batches of three there,
    # the whole batch against its single-point form
    for k in range(0, P.shape[1] - 2, 3):
        c = slice(k, k + 3)
        close(
            bo.computeCurrentsFromFieldGradient5s(P[:, c], F[:, c], G[:, c]),
            bt.computeCurrentsFromFieldGradient5s(P[:, c], F[:, c], G[:, c]),
            "FieldGradient5s",
        )
    whole = bo.computeCurrentsFromFieldGradient5s(P, F, G)
    for k in range(P.shape[1]):
        close(
            whole[:, k : k + 1],
            bt.computeCurrentsFromFieldGradient5(P[:, k], F[:, k], G[:, k]),
            "FieldGradient5s (any batch size)",
        )
    close(
        bo.computeCurrentsFromFieldDipoleGradient3s(P, F, D, G3),
        bt.computeCurrentsFromFieldDipoleGradient3s(P, F, D, G3),
        "FieldDipoleGradient3s",
    )


def test_backward_cached_forms(models: tuple[str, Any, Any, Any, Any]) -> None:
    name, _, _, bo, bt = models
    rng = np.random.default_rng(3)
    for p in random_points(CALIBRATIONS[name], 30, rng):
        d = rng.normal(size=3)
        f, g, g3 = rng.uniform(-0.02, 0.02, 3), rng.uniform(-0.2, 0.2, 5), rng.uniform(-0.2, 0.2, 3)
        for m in (bo, bt):
            m.setCachedPositionDipole(p, d)
        close(bo.getCachedPosition(), bt.getCachedPosition(), "getCachedPosition")
        close(bo.getCachedDipole(), bt.getCachedDipole(), "getCachedDipole")
        close(bo.computeCurrentsFromFieldCached(f), bt.computeCurrentsFromFieldCached(f), "FieldCached")
        close(
            bo.computeCurrentsFromFieldGradient5Cached(f, g),
            bt.computeCurrentsFromFieldGradient5Cached(f, g),
            "FieldGradient5Cached",
        )
        close(
            bo.computeCurrentsFromFieldDipoleGradient3Cached(f, g3),
            bt.computeCurrentsFromFieldDipoleGradient3Cached(f, g3),
            "FieldDipoleGradient3Cached",
        )


def test_factories_and_free_functions() -> None:
    path = str(CALIBRATIONS["octomag"])
    fo = ours.ForwardModelFactory().create("mpem", path)
    ft = theirs.ForwardModelFactory().create("mpem", path)
    bo = ours.BackwardModelFactory().create("mpem_L2", path)
    bt = theirs.BackwardModelFactory().create("mpem_L2", path)
    p, c = np.array([0.01, -0.02, 0.005]), np.linspace(-5, 5, 8)
    close(fo.computeFieldFromCurrents(p, c), ft.computeFieldFromCurrents(p, c), "factory fwd")
    f = np.array([0.01, 0.0, -0.005])
    close(bo.computeCurrentsFromField(p, f), bt.computeCurrentsFromField(p, f), "factory bwd")
    for bad in (lambda: ours.ForwardModelFactory().create("rbf", path),
                lambda: ours.BackwardModelFactory().create("nls", path)):
        with pytest.raises(RuntimeError, match="Unrecognized"):
            bad()
    rng = np.random.default_rng(5)
    for _ in range(200):
        v, w, g5 = rng.normal(size=3), rng.normal(size=3), rng.normal(size=5)
        gm = theirs.gradient5VecToGradientMat(g5)
        sk = theirs.skewSymmetric(v)
        for fn, args in (
            ("torqueOnDipole", (v, w)),
            ("forceOnDipole", (v, g5)),
            ("gradient5VecToGradientMat", (g5,)),
            ("gradientMatToGradient5Vec", (gm,)),
            ("directedGradient3Mat", (v,)),
            ("skewSymmetric", (v,)),
            ("fromSkewSymmetric", (sk,)),
            ("alignedGradientFromMat", (v, gm)),
            ("alignedGradientFromGrad5", (v, g5)),
            ("alignedGradient", (v, g5)),
        ):
            close(getattr(ours, fn)(*args), getattr(theirs, fn)(*args), fn)
        for m in (sk, gm, np.zeros((3, 3))):
            assert ours.isSkewSymmetric(m) == theirs.isSkewSymmetric(m)
