"""A drop-in for MSRL's ``mag_manip`` (PyPI ``mag-manip`` 3.0.0) on emns's field model.

Replace ``from mag_manip import mag_manip as mm`` by ``from emns import mag_manip as mm``:
the class names, the camelCase methods and the column-vector shapes are ``mag_manip``'s —
``computeFieldFromCurrents`` returns ``(3, 1)``, ``getActuationMatrix`` ``(8, N)``, a batch
of positions is ``(3, M)`` — and the numbers are the same (checked in CI against
``mag_manip`` itself to 1e-10 relative over the golden points and 10 000 random points and
currents per bundled calibration). The field model is emns's MPEM evaluation
(``emns.FieldModel``); the backward models solve with the SVD as ``mag_manip`` does
(minimum-norm least squares, the same singular-value thresholds).

Provided: ``ForwardModelMPEM``, ``BackwardModelMPEML2``, ``ForwardModelFactory``
(``"mpem"``), ``BackwardModelFactory`` (``"mpem_L2"``) and the free functions of
``helpers.h`` and ``dipole_interactions.h``. Not provided (``AttributeError`` on use, or
the factories' ``RuntimeError``): the saturation, RBF, thin-plate-spline, vector-field and
NLS models — emns has no such models.

Where ``mag_manip`` crashes or misbehaves, this module raises a clear exception instead:

- wrong lengths or shapes (``mag_manip`` aborts the whole interpreter on, e.g., a
  currents array of the wrong length in some calls): ``ValueError`` naming the argument,
  its shape and the expected one;
- Python lists and tuples (``mag_manip``: "not known as a NumPy array"): accepted;
- a cached backward call before ``setCachedPosition`` (``mag_manip`` aborts on an Eigen
  assertion): ``RuntimeError``, as its forward model does;
- non-finite positions or currents: ``ValueError``;
- ``BackwardModelMPEML2.computeCurrentsFromFieldGradient5s`` takes any number of
  positions (``mag_manip`` 3.0.0 refuses every batch but one of exactly three: its check
  reads ``gradients.cols() != 3``);
- a calibration with a constant background (the C-Mag's ``Offset`` pseudo-coil): the
  background is added once, as the reference MPEM does (``mag_manip`` 3.0.0 scales it by a
  value it does not initialise, so its results vary between calls and processes).
"""

from __future__ import annotations

import os as _os
from typing import Union

import numpy as _np
from numpy.typing import ArrayLike, NDArray

from . import FieldModel as _FieldModel

__all__ = [
    "ForwardModel",
    "BackwardModel",
    "ForwardModelMPEM",
    "BackwardModelMPEML2",
    "ForwardModelFactory",
    "BackwardModelFactory",
    "torqueOnDipole",
    "forceOnDipole",
    "gradient5VecToGradientMat",
    "gradientMatToGradient5Vec",
    "directedGradient3Mat",
    "skewSymmetric",
    "isSkewSymmetric",
    "fromSkewSymmetric",
    "alignedGradientFromMat",
    "alignedGradientFromGrad5",
    "alignedGradient",
]

F64 = NDArray[_np.float64]
PathLike = Union[str, "_os.PathLike[str]"]

# the threshold of getActuationMatrixInverse in mag_manip (backward_model_linear_L2.cpp):
# float epsilon × max(rows, cols) × the largest singular value
_FLOAT_EPS = float(_np.finfo(_np.float32).eps)
# Eigen's JacobiSVD::solve default: double epsilon × min(rows, cols) × the largest one
_DOUBLE_EPS = float(_np.finfo(_np.float64).eps)


def _vec(x: ArrayLike, n: int, what: str) -> F64:
    """A length-``n`` vector from ``(n,)``, ``(n, 1)``, ``(1, n)``, a list or a tuple."""
    v = _np.asarray(x, dtype=_np.float64)
    if v.size != n or (v.ndim == 2 and 1 not in v.shape) or v.ndim > 2:
        raise ValueError(f"{what}: shape {v.shape} — expected ({n},) or ({n}, 1)")
    v = v.reshape(n)
    if not _np.all(_np.isfinite(v)):
        raise ValueError(f"{what}: {v} has a value that is not finite")
    return v


def _cols(x: ArrayLike, rows: int, what: str) -> F64:
    """A ``(rows, M)`` batch (one column per point, as ``mag_manip``)."""
    v = _np.asarray(x, dtype=_np.float64)
    if v.ndim == 1 and v.shape == (rows,):
        v = v.reshape(rows, 1)
    if v.ndim != 2 or v.shape[0] != rows:
        raise ValueError(
            f"{what}: shape {v.shape} — expected ({rows}, M): one column per position"
        )
    if not _np.all(_np.isfinite(v)):
        raise ValueError(f"{what}: a value is not finite")
    return v


def _col(v: F64) -> F64:
    return _np.ascontiguousarray(v, dtype=_np.float64).reshape(-1, 1)


def _solve(a: F64, b: F64) -> F64:
    """Minimum-norm least-squares solution of ``a x = b`` by the SVD, as Eigen's
    ``JacobiSVD::solve`` (singular values below ε·min(m, n)·σ_max count as zero)."""
    u, s, vt = _np.linalg.svd(a, full_matrices=False)
    tol = _DOUBLE_EPS * min(a.shape) * (s[0] if s.size else 0.0)
    inv = _np.where(s > tol, 1.0 / _np.where(s > tol, s, 1.0), 0.0)
    x: F64 = vt.T @ (inv * (u.T @ b))
    return x


def _pinv(a: F64) -> F64:
    """``getActuationMatrixInverse``'s pseudo-inverse (float-epsilon threshold)."""
    u, s, vt = _np.linalg.svd(a, full_matrices=False)
    tol = _FLOAT_EPS * max(a.shape) * (abs(s[0]) if s.size else 0.0)
    inv = _np.where(_np.abs(s) > tol, 1.0 / _np.where(_np.abs(s) > tol, s, 1.0), 0.0)
    out: F64 = vt.T @ (inv[:, None] * u.T)
    return out


class _Calibrated:
    """The calibration file both model kinds hold."""

    def __init__(self) -> None:
        self._model: _FieldModel | None = None

    def setCalibrationFile(self, filename: PathLike) -> None:
        """Load an MPEM calibration (YAML). A missing file raises ``FileNotFoundError``, a
        malformed one ``ValueError`` naming the line and key (``mag_manip``:
        ``RuntimeError("Invalid file …")``)."""
        self._model = _FieldModel.from_file(filename)

    def isValid(self) -> bool:
        """A calibration is loaded."""
        return self._model is not None

    def _m(self) -> _FieldModel:
        if self._model is None:
            raise RuntimeError("Calibration not set")
        return self._model

    def getNumCoils(self) -> int:
        """Number of coils."""
        return self._m().n_coils

    def getName(self) -> str:
        """The calibration's ``System_Name``."""
        return self._m().name

    def pointInWorkspace(self, position: ArrayLike) -> bool:
        """Whether the position (m) lies in the calibrated box."""
        return bool(self._m().in_workspace(_vec(position, 3, "position"))[0])

    def getActuationMatrix(self, position: ArrayLike) -> F64:
        """``A(p)`` (8, N): field (T/A) and gradient-5 (T/(m·A)) per ampere."""
        return self._m().actuation_matrix(_vec(position, 3, "position"))

    def getFieldActuationMatrix(self, position: ArrayLike) -> F64:
        """The field rows of ``A(p)`` (3, N)."""
        return self.getActuationMatrix(position)[:3].copy()


class ForwardModel(_Calibrated):
    """Currents → field and gradient (``mag_manip::ForwardModel``)."""

    def __init__(self) -> None:
        super().__init__()
        self._cached: F64 | None = None

    def _currents(self, currents: ArrayLike) -> F64:
        return _vec(currents, self.getNumCoils(), "currents")

    def computeFieldGradient5FromCurrents(self, position: ArrayLike, currents: ArrayLike) -> F64:
        """``[b; g5]`` (8, 1) in T and T/m."""
        p = _vec(position, 3, "position")
        return _col(self._m().field_gradient5(p, self._currents(currents)))

    def computeFieldFromCurrents(self, position: ArrayLike, currents: ArrayLike) -> F64:
        """Field (3, 1) in T."""
        return self.computeFieldGradient5FromCurrents(position, currents)[:3].copy()

    def computeGradient5FromCurrents(self, position: ArrayLike, currents: ArrayLike) -> F64:
        """Gradient-5 (5, 1) in T/m."""
        return self.computeFieldGradient5FromCurrents(position, currents)[3:].copy()

    def computeFieldGradient5sFromCurrents(self, positions: ArrayLike, currents: ArrayLike) -> F64:
        """``[b; g5]`` at each position column: (8, M)."""
        p = _cols(positions, 3, "positions")
        fg = self._m().field_gradient5(p.T, self._currents(currents))
        return _np.ascontiguousarray(fg.T)

    def computeFieldsFromCurrents(self, positions: ArrayLike, currents: ArrayLike) -> F64:
        """Fields (3, M) in T."""
        return self.computeFieldGradient5sFromCurrents(positions, currents)[:3].copy()

    def computeGradient5sFromCurrents(self, positions: ArrayLike, currents: ArrayLike) -> F64:
        """Gradient-5s (5, M) in T/m."""
        return self.computeFieldGradient5sFromCurrents(positions, currents)[3:].copy()

    def setCachedPosition(self, position: ArrayLike) -> None:
        """Keep ``A(p)`` of a position for the ``…Cached`` calls."""
        p = _vec(position, 3, "position")
        self._cached = p
        self._cached_a = self._m().actuation_matrix(p)
        self._cached_offset = self._m().offset(p)

    def getCachedPosition(self) -> F64:
        """The cached position (3, 1) (empty (0, 1) when none)."""
        return _col(self._cached if self._cached is not None else _np.zeros(0))

    def _cache(self) -> F64:
        if self._cached is None:
            raise RuntimeError("Cached function was called but data was not cached")
        return self._cached_a

    def computeFieldGradient5FromCurrentsCached(self, currents: ArrayLike) -> F64:
        """``[b; g5]`` (8, 1) at the cached position."""
        a = self._cache()
        return _col(a @ self._currents(currents) + self._cached_offset)

    def computeFieldFromCurrentsCached(self, currents: ArrayLike) -> F64:
        """Field (3, 1) at the cached position."""
        return self.computeFieldGradient5FromCurrentsCached(currents)[:3].copy()

    def computeGradient5FromCurrentsCached(self, currents: ArrayLike) -> F64:
        """Gradient-5 (5, 1) at the cached position."""
        return self.computeFieldGradient5FromCurrentsCached(currents)[3:].copy()


class ForwardModelMPEM(ForwardModel):
    """The MPEM forward model (``mag_manip::ForwardModelMPEM``)."""


class BackwardModel(_Calibrated):
    """Field (and gradient) → currents (``mag_manip::BackwardModel``)."""

    def __init__(self) -> None:
        super().__init__()
        self._cached: F64 | None = None
        self._dipole: F64 | None = None

    def getActuationMatrixInverse(self, position: ArrayLike) -> F64:
        """The pseudo-inverse of ``A(p)`` (N, 8)."""
        return _pinv(self.getActuationMatrix(position))

    def getFieldActuationMatrixInverse(self, position: ArrayLike) -> F64:
        """The pseudo-inverse of the field rows (N, 3)."""
        return _pinv(self.getFieldActuationMatrix(position))

    @staticmethod
    def _dipole_rows(a: F64, dipole: F64) -> F64:
        """Field rows over directed-gradient rows (6, N)."""
        return _np.vstack([a[:3], directedGradient3Mat(dipole) @ a[3:]])

    def computeCurrentsFromField(self, position: ArrayLike, field: ArrayLike) -> F64:
        """Minimum-norm currents (N, 1) for a field (T)."""
        a = self.getFieldActuationMatrix(position)
        return _col(_solve(a, _vec(field, 3, "field")))

    def computeCurrentsFromFieldGradient5(
        self, position: ArrayLike, field: ArrayLike, gradient: ArrayLike
    ) -> F64:
        """Currents (N, 1) for a field (T) and gradient-5 (T/m)."""
        a = self.getActuationMatrix(position)
        b = _np.concatenate([_vec(field, 3, "field"), _vec(gradient, 5, "gradient")])
        return _col(_solve(a, b))

    def computeCurrentsFromFieldDipoleGradient3(
        self, position: ArrayLike, field: ArrayLike, dipole: ArrayLike, gradient: ArrayLike
    ) -> F64:
        """Currents (N, 1) for a field (T) and the gradient along a dipole (T/m)."""
        a = self.getActuationMatrix(position)
        m = self._dipole_rows(a, _vec(dipole, 3, "dipole"))
        b = _np.concatenate([_vec(field, 3, "field"), _vec(gradient, 3, "gradient")])
        return _col(_solve(m, b))

    def _batch(self, positions: ArrayLike) -> F64:
        p = _cols(positions, 3, "positions")
        return p

    def computeCurrentsFromFields(self, positions: ArrayLike, fields: ArrayLike) -> F64:
        """Currents (N, M) for fields (3, M) at positions (3, M)."""
        p = self._batch(positions)
        f = _cols(fields, 3, "fields")
        if f.shape[1] != p.shape[1]:
            raise ValueError(f"fields: {f.shape[1]} columns for {p.shape[1]} positions")
        a = self._m().actuation_matrix(p.T)
        return _np.column_stack([_solve(a[k, :3], f[:, k]) for k in range(p.shape[1])])

    def computeCurrentsFromFieldGradient5s(
        self, positions: ArrayLike, fields: ArrayLike, gradients: ArrayLike
    ) -> F64:
        """Currents (N, M) for fields (3, M) and gradient-5s (5, M)."""
        p = self._batch(positions)
        f = _cols(fields, 3, "fields")
        g = _cols(gradients, 5, "gradients")
        if not f.shape[1] == g.shape[1] == p.shape[1]:
            raise ValueError("positions, fields and gradients need the same number of columns")
        a = self._m().actuation_matrix(p.T)
        rhs = _np.vstack([f, g])
        return _np.column_stack([_solve(a[k], rhs[:, k]) for k in range(p.shape[1])])

    def computeCurrentsFromFieldDipoleGradient3s(
        self,
        positions: ArrayLike,
        fields: ArrayLike,
        dipoles: ArrayLike,
        gradients: ArrayLike,
    ) -> F64:
        """Currents (N, M) for fields (3, M), dipoles (3, M) and directed gradients (3, M)."""
        p = self._batch(positions)
        f = _cols(fields, 3, "fields")
        d = _cols(dipoles, 3, "dipoles")
        g = _cols(gradients, 3, "gradients")
        if not f.shape[1] == d.shape[1] == g.shape[1] == p.shape[1]:
            raise ValueError(
                "positions, fields, dipoles and gradients need the same number of columns"
            )
        a = self._m().actuation_matrix(p.T)
        return _np.column_stack(
            [
                _solve(self._dipole_rows(a[k], d[:, k]), _np.concatenate([f[:, k], g[:, k]]))
                for k in range(p.shape[1])
            ]
        )

    def setCachedPosition(self, position: ArrayLike) -> None:
        """Keep ``A(p)`` for the ``…Cached`` calls."""
        p = _vec(position, 3, "position")
        self._cached_a = self.getActuationMatrix(p)
        self._cached = p

    def setCachedPositionDipole(self, position: ArrayLike, dipole: ArrayLike) -> None:
        """Keep ``A(p)`` and a dipole direction for the directed-gradient cached call."""
        self._dipole = _vec(dipole, 3, "dipole")
        self.setCachedPosition(position)

    def getCachedPosition(self) -> F64:
        """The cached position (3, 1) (empty when none)."""
        return _col(self._cached if self._cached is not None else _np.zeros(0))

    def getCachedDipole(self) -> F64:
        """The cached dipole (3, 1) (empty when none)."""
        return _col(self._dipole if self._dipole is not None else _np.zeros(0))

    def _cache(self) -> F64:
        if self._cached is None:
            raise RuntimeError(
                "Cached function was called but data was not cached — call setCachedPosition first"
            )
        return self._cached_a

    def computeCurrentsFromFieldCached(self, field: ArrayLike) -> F64:
        """Currents (N, 1) for a field at the cached position."""
        return _col(_solve(self._cache()[:3], _vec(field, 3, "field")))

    def computeCurrentsFromFieldGradient5Cached(self, field: ArrayLike, gradient: ArrayLike) -> F64:
        """Currents (N, 1) for a field and gradient-5 at the cached position."""
        b = _np.concatenate([_vec(field, 3, "field"), _vec(gradient, 5, "gradient")])
        return _col(_solve(self._cache(), b))

    def computeCurrentsFromFieldDipoleGradient3Cached(
        self, field: ArrayLike, gradient: ArrayLike
    ) -> F64:
        """Currents (N, 1) for a field and directed gradient at the cached position and
        dipole."""
        a = self._cache()
        if self._dipole is None:
            raise RuntimeError(
                "Cached function was called but data was not cached — call setCachedPositionDipole first"
            )
        b = _np.concatenate([_vec(field, 3, "field"), _vec(gradient, 3, "gradient")])
        return _col(_solve(self._dipole_rows(a, self._dipole), b))


class BackwardModelMPEML2(BackwardModel):
    """The MPEM backward model, minimum-norm (L2) currents (``mag_manip::BackwardModelMPEML2``)."""


class ForwardModelFactory:
    """``create("mpem", calibration_file)`` → a calibrated ``ForwardModelMPEM``."""

    def create(self, type: str, filename: PathLike) -> ForwardModel:
        if type != "mpem":
            raise RuntimeError(
                f"Unrecognized forward model type {type!r} — emns provides 'mpem' only"
            )
        m = ForwardModelMPEM()
        m.setCalibrationFile(filename)
        return m


class BackwardModelFactory:
    """``create("mpem_L2", calibration_file)`` → a calibrated ``BackwardModelMPEML2``."""

    def create(self, type: str, filename: PathLike) -> BackwardModel:
        if type != "mpem_L2":
            raise RuntimeError(
                f"Unrecognized backward model type {type!r} — emns provides 'mpem_L2' only"
            )
        m = BackwardModelMPEML2()
        m.setCalibrationFile(filename)
        return m


# --- free functions (helpers.h, dipole_interactions.h) ------------------------------


def gradientMatToGradient5Vec(grad_mat: ArrayLike) -> F64:
    """3×3 gradient → the 5-vector ``[g00, g01, g02, g11, g12]`` (5, 1)."""
    g = _np.asarray(grad_mat, dtype=_np.float64)
    if g.shape != (3, 3):
        raise ValueError(f"grad_mat: shape {g.shape} — expected (3, 3)")
    return _col(_np.array([g[0, 0], g[0, 1], g[0, 2], g[1, 1], g[1, 2]]))


def gradient5VecToGradientMat(grad5_vec: ArrayLike) -> F64:
    """The 5-vector → the symmetric, traceless 3×3 gradient."""
    v = _vec(grad5_vec, 5, "grad5_vec")
    return _np.array(
        [[v[0], v[1], v[2]], [v[1], v[3], v[4]], [v[2], v[4], -v[0] - v[3]]]
    )


def directedGradient3Mat(v: ArrayLike) -> F64:
    """(3, 5): the gradient-5 → the gradient along ``v`` (``G v``)."""
    d = _vec(v, 3, "v")
    return _np.array(
        [
            [d[0], d[1], d[2], 0.0, 0.0],
            [0.0, d[0], 0.0, d[1], d[2]],
            [-d[2], 0.0, d[0], -d[2], d[1]],
        ]
    )


def skewSymmetric(v: ArrayLike) -> F64:
    """``S(v)`` with ``S(v) b = v × b``."""
    a = _vec(v, 3, "v")
    return _np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def isSkewSymmetric(m: ArrayLike) -> bool:
    """``mᵀ ≈ −m`` (Eigen's ``isApprox``: relative 1e-12 of the norms)."""
    a = _np.asarray(m, dtype=_np.float64)
    if a.shape != (3, 3):
        raise ValueError(f"m: shape {a.shape} — expected (3, 3)")
    x, y = a.T, -a
    return bool(_np.linalg.norm(x - y) <= 1e-12 * min(_np.linalg.norm(x), _np.linalg.norm(y)))


def fromSkewSymmetric(m: ArrayLike) -> F64:
    """The vector of a skew-symmetric matrix (3, 1) (not checked, as in ``mag_manip``)."""
    a = _np.asarray(m, dtype=_np.float64)
    if a.shape != (3, 3):
        raise ValueError(f"m: shape {a.shape} — expected (3, 3)")
    return _col(_np.array([-a[1, 2], a[0, 2], a[1, 0]]))


def alignedGradientFromMat(dipole: ArrayLike, gradient: ArrayLike) -> F64:
    """The gradient along the dipole's direction ``G m̂`` (3, 1), from the 3×3 gradient."""
    d = _vec(dipole, 3, "dipole")
    g = _np.asarray(gradient, dtype=_np.float64)
    if g.shape != (3, 3):
        raise ValueError(f"gradient: shape {g.shape} — expected (3, 3)")
    return _col(g @ (d / _np.linalg.norm(d)))


def alignedGradientFromGrad5(dipole: ArrayLike, gradient: ArrayLike) -> F64:
    """The gradient along the dipole's direction (3, 1), from the gradient-5."""
    d = _vec(dipole, 3, "dipole")
    return _col(directedGradient3Mat(d / _np.linalg.norm(d)) @ _vec(gradient, 5, "gradient"))


def alignedGradient(dipole: ArrayLike, gradient: ArrayLike) -> F64:
    """Deprecated in ``mag_manip``: ``alignedGradientFromGrad5``."""
    return alignedGradientFromGrad5(dipole, gradient)


def torqueOnDipole(moment: ArrayLike, field: ArrayLike) -> F64:
    """``τ = m × b`` (3, 1) in N·m for a moment (A·m²) in a field (T)."""
    return _col(_np.cross(_vec(moment, 3, "moment"), _vec(field, 3, "field")))


def forceOnDipole(moment: ArrayLike, gradient5: ArrayLike) -> F64:
    """``f = ∇(m·b)`` (3, 1) in N for a moment (A·m²) in a gradient-5 (T/m)."""
    m = _vec(moment, 3, "moment")
    norm = float(_np.linalg.norm(m))
    hat = m / norm if norm > 0 else m
    return _col(norm * (directedGradient3Mat(hat) @ _vec(gradient5, 5, "gradient5")))

