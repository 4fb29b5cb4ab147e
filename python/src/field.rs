//! `emns.FieldModel`: an MPEM field model (a calibration file or a bundled system) evaluated
//! over many points at once. Points come in as an `(M, 3)` array (m, W frame), currents as
//! `(N,)` or `(M, N)` (A); the results are new arrays handed to NumPy without a copy. The
//! loops run with the interpreter released (`py.detach`), so other Python threads go on.
//!
//! Invariants: shapes are checked before any work, with a `ValueError` naming the argument,
//! its shape and the expected one (never an abort of the interpreter, unlike `mag_manip`);
//! every number equals what `emns field`/`A(p)` computes for the same point (one model, one
//! evaluation: `FieldModel::actuation_matrix`, `FieldModel::field_at`).

use crate::errors::value_error;
use emns::magnetics::field_model::model_hash;
use emns::magnetics::mpem::pack;
use emns::magnetics::FieldModel as Model;
use numpy::ndarray::{Array1, Array2, Array3, ArrayView2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2};
use pyo3::prelude::*;
use std::path::PathBuf;

/// An eMNS field model: coils of MPEM sources and an optional constant background.
#[pyclass(module = "emns._emns", name = "FieldModel", frozen)]
pub struct FieldModel {
    pub model: Model,
    /// Where it came from (a file, or `system NAME`).
    pub source: String,
}

/// Points as `[x, y, z]` rows, checked: finite, three columns.
fn point_rows(points: &ArrayView2<'_, f64>) -> PyResult<Vec<[f64; 3]>> {
    if points.ncols() != 3 {
        return Err(value_error(format!(
            "points: shape {:?} — expected (M, 3) positions in m",
            points.shape()
        )));
    }
    let mut out = Vec::with_capacity(points.nrows());
    for (m, r) in points.rows().into_iter().enumerate() {
        let p = [r[0], r[1], r[2]];
        if p.iter().any(|v| !v.is_finite()) {
            return Err(value_error(format!(
                "points[{m}] = {p:?}: not a finite position (m)"
            )));
        }
        out.push(p);
    }
    Ok(out)
}

/// Currents per point: one row for every point, or one row per point.
fn current_rows(
    currents: &ArrayView2<'_, f64>,
    n_points: usize,
    n_coils: usize,
) -> PyResult<Vec<f64>> {
    let (rows, cols) = (currents.nrows(), currents.ncols());
    if cols != n_coils || !(rows == 1 || rows == n_points) {
        return Err(value_error(format!(
            "currents: shape {:?} — expected ({n_coils},) or ({n_points}, {n_coils}) in A, one per coil of this model",
            if rows == 1 { vec![cols] } else { vec![rows, cols] }
        )));
    }
    if let Some(v) = currents.iter().find(|v| !v.is_finite()) {
        return Err(value_error(format!(
            "currents: {v} is not a finite current (A)"
        )));
    }
    Ok(currents.iter().copied().collect())
}

impl FieldModel {
    /// `[b; g5]` (T, T/m) at every point for its currents (row `m` or the one row).
    fn field_gradient5_rows(&self, points: &[[f64; 3]], currents: &[f64]) -> Vec<[f64; 8]> {
        let n = self.model.n_coils();
        let per_point = currents.len() > n;
        points
            .iter()
            .enumerate()
            .map(|(m, p)| {
                let i = if per_point {
                    &currents[m * n..(m + 1) * n]
                } else {
                    currents
                };
                let (b, g) = self.model.field_at(p, i);
                pack(&b, &g)
            })
            .collect()
    }
}

#[pymethods]
impl FieldModel {
    /// Load an MSRL MPEM calibration (YAML) or an emns system file (TOML).
    #[staticmethod]
    #[pyo3(signature = (path))]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<FieldModel> {
        let (model, source) = py
            .detach(|| emns_facade::load_model_file(&path))
            .map_err(crate::errors::calibration_error)?;
        Ok(FieldModel { model, source })
    }

    /// A bundled or installed system by name (`octomag`, `navion`, …: `emns paths` lists
    /// where they are found).
    #[staticmethod]
    #[pyo3(signature = (name))]
    fn system(name: &str) -> PyResult<FieldModel> {
        let s =
            emns::config::discovery::find_system(name).map_err(crate::errors::calibration_error)?;
        let source = s.field_description();
        Ok(FieldModel {
            model: s.field,
            source,
        })
    }

    /// Number of coils (columns of the actuation matrix).
    #[getter]
    fn n_coils(&self) -> usize {
        self.model.n_coils()
    }

    /// The system's name as the calibration states it.
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }

    /// The coil names in column order.
    #[getter]
    fn coil_names(&self) -> Vec<String> {
        self.model.coils.iter().map(|c| c.name.clone()).collect()
    }

    /// Where the model came from.
    #[getter]
    fn source(&self) -> String {
        self.source.clone()
    }

    /// FNV-1a hash of the model's parameters (hex; the hash recordings store).
    #[getter]
    fn model_hash(&self) -> String {
        model_hash(&self.model)
    }

    /// The calibrated box `[[xmin, xmax], [ymin, ymax], [zmin, zmax]]` (m), or None.
    #[getter]
    fn workspace_m(&self) -> Option<[[f64; 2]; 3]> {
        self.model.workspace_m
    }

    /// Actuation matrices `A(p)` at `points` (M, 3): an array (M, 8, N) whose rows are
    /// `[bx, by, bz, dBx/dx, dBx/dy, dBx/dz, dBy/dy, dBy/dz]` per ampere (T/A, T/(m·A)).
    fn _actuation_matrix<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let pts = point_rows(&points.as_array())?;
        let n = self.model.n_coils();
        let model = &self.model;
        let out = py.detach(|| {
            let mut v = Vec::with_capacity(pts.len() * 8 * n);
            for p in &pts {
                let a = model.actuation_matrix(p);
                for r in 0..8 {
                    for c in 0..n {
                        v.push(a[(r, c)]);
                    }
                }
            }
            v
        });
        let arr = Array3::from_shape_vec((pts.len(), 8, n), out)
            .map_err(|e| value_error(e.to_string()))?;
        Ok(arr.into_pyarray(py))
    }

    /// The constant background `[b; g5]` (T, T/m) at `points` (M, 3) → (M, 8); zero
    /// when the model has none.
    fn _offset<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let pts = point_rows(&points.as_array())?;
        let v: Vec<f64> = pts
            .iter()
            .flat_map(|p| self.model.offset_field_gradient(p))
            .collect();
        let arr =
            Array2::from_shape_vec((pts.len(), 8), v).map_err(|e| value_error(e.to_string()))?;
        Ok(arr.into_pyarray(py))
    }

    /// Field and gradient `[b; g5]` (T, T/m) at `points` (M, 3) for `currents` (1 or M
    /// rows of N, A), background included → (M, 8).
    fn _field_gradient5<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'py, f64>,
        currents: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let pts = point_rows(&points.as_array())?;
        let cur = current_rows(&currents.as_array(), pts.len(), self.model.n_coils())?;
        let rows = py.detach(|| self.field_gradient5_rows(&pts, &cur));
        let v: Vec<f64> = rows.into_iter().flatten().collect();
        let arr =
            Array2::from_shape_vec((pts.len(), 8), v).map_err(|e| value_error(e.to_string()))?;
        Ok(arr.into_pyarray(py))
    }

    /// Full gradient matrices (T/m) at `points` for `currents` → (M, 3, 3), symmetric and
    /// traceless (Maxwell in free space).
    fn _gradient<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'py, f64>,
        currents: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let pts = point_rows(&points.as_array())?;
        let n = self.model.n_coils();
        let cur = current_rows(&currents.as_array(), pts.len(), n)?;
        let per_point = cur.len() > n;
        let model = &self.model;
        let v = py.detach(|| {
            let mut v = Vec::with_capacity(pts.len() * 9);
            for (m, p) in pts.iter().enumerate() {
                let i = if per_point {
                    &cur[m * n..(m + 1) * n]
                } else {
                    &cur[..]
                };
                let (_, g) = model.field_at(p, i);
                for r in 0..3 {
                    for c in 0..3 {
                        v.push(g[(r, c)]);
                    }
                }
            }
            v
        });
        let arr =
            Array3::from_shape_vec((pts.len(), 3, 3), v).map_err(|e| value_error(e.to_string()))?;
        Ok(arr.into_pyarray(py))
    }

    /// Whether each point lies in the calibrated box (True everywhere when the file states
    /// none) → (M,) booleans.
    fn _in_workspace<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let pts = point_rows(&points.as_array())?;
        let inside = |p: &[f64; 3]| match &self.model.workspace_m {
            None => true,
            Some(ws) => (0..3).all(|k| p[k] >= ws[k][0] && p[k] <= ws[k][1]),
        };
        Ok(Array1::from_iter(pts.iter().map(inside)).into_pyarray(py))
    }

    fn __repr__(&self) -> String {
        format!(
            "FieldModel({:?}, {} coils, hash {}, from {})",
            self.model.name,
            self.model.n_coils(),
            model_hash(&self.model),
            self.source
        )
    }
}

/// Loading a model file the way the command line does.
mod emns_facade {
    use emns::magnetics::{CalibrationError, FieldModel};
    use std::path::Path;

    /// A calibration YAML (MSRL MPEM) or a system TOML → its field model and a description.
    pub fn load_model_file(path: &Path) -> Result<(FieldModel, String), CalibrationError> {
        let is_toml = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
        if is_toml {
            let s = emns::magnetics::system::System::load(path)?;
            let d = s.field_description();
            return Ok((s.field, d));
        }
        let m = emns::magnetics::yaml::load_mpem_yaml(path)?;
        Ok((m, format!("calibration {}", path.display())))
    }
}
