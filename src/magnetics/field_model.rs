//! A field model: the coils of an eMNS, each a list of MPEM sources, plus an optional
//! constant background (`Offset` pseudo-coil). Evaluates the actuation matrix `A(p)`.
//!
//! Invariants: 1 ≤ coils ≤ [`MAX_COILS`]; every source has a unit direction and finite
//! coefficients (checked by the loaders); `actuation_matrix` never allocates.

use super::mpem::{pack, FieldGradient, Source, MAX_COILS};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// Actuation matrix `A(p)`: 8 rows `[bx, by, bz, gxx, gxy, gxz, gyy, gyz]` per ampere, one
/// column per coil (columns `n..MAX_COILS` are zero). Units: T/A and T/(m·A).
pub type ActuationMatrix = SMatrix<f64, 8, MAX_COILS>;

/// One coil: a name and its sources (per ampere).
#[derive(Clone, Debug, PartialEq)]
pub struct Coil {
    /// Coil name as in the calibration (`Coil_0`, …).
    pub name: String,
    /// The coil's multipole sources; the coil's field is their sum.
    pub sources: Vec<Source>,
}

/// The field model of an eMNS.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldModel {
    /// System name as in the calibration (`System_Name`) or system file.
    pub name: String,
    /// Coils in column order of `A(p)`.
    pub coils: Vec<Coil>,
    /// Sources of the constant background field (not per ampere; added once).
    pub offset: Vec<Source>,
    /// Calibrated box `[[xmin, xmax], [ymin, ymax], [zmin, zmax]]` (m), if the file states it.
    pub workspace_m: Option<[[f64; 2]; 3]>,
}

impl FieldModel {
    /// Number of coils (columns of `A(p)`).
    pub fn n_coils(&self) -> usize {
        self.coils.len()
    }

    /// Field (T/A) and full gradient (T/m/A) of coil `j` at `p` (W frame, m).
    pub fn coil_field_and_gradient(&self, j: usize, p: &[f64; 3]) -> (Vector3<f64>, Matrix3<f64>) {
        sum_sources(&self.coils[j].sources, p)
    }

    /// `A(p)`: the 8×n actuation matrix at `p` (columns beyond `n_coils()` are zero).
    pub fn actuation_matrix(&self, p: &[f64; 3]) -> ActuationMatrix {
        let mut a = ActuationMatrix::zeros();
        for (j, coil) in self.coils.iter().enumerate() {
            let (b, g) = sum_sources(&coil.sources, p);
            let col = pack(&b, &g);
            for (k, v) in col.iter().enumerate() {
                a[(k, j)] = *v;
            }
        }
        a
    }

    /// The constant background `[b; g5]` (T, T/m) of the `Offset` pseudo-coil at `p`
    /// (zero when the model has none). The total field is `A(p) i + offset(p)`.
    pub fn offset_field_gradient(&self, p: &[f64; 3]) -> FieldGradient {
        if self.offset.is_empty() {
            return [0.0; 8];
        }
        let (b, g) = sum_sources(&self.offset, p);
        pack(&b, &g)
    }

    /// Total field (T) and full gradient (T/m) at `p` for currents `i` (A).
    pub fn field_at(&self, p: &[f64; 3], currents_a: &[f64]) -> (Vector3<f64>, Matrix3<f64>) {
        let (mut b, mut g) = sum_sources(&self.offset, p);
        for (coil, &i) in self.coils.iter().zip(currents_a) {
            let (bj, gj) = sum_sources(&coil.sources, p);
            b += i * bj;
            g += i * gj;
        }
        (b, g)
    }
}

fn sum_sources(sources: &[Source], p: &[f64; 3]) -> (Vector3<f64>, Matrix3<f64>) {
    let mut b = Vector3::zeros();
    let mut g = Matrix3::zeros();
    for s in sources {
        let (bs, gs) = s.field_and_gradient(p);
        b += bs;
        g += gs;
    }
    (b, g)
}

/// FNV-1a hash of a field model's parameters (hex), for provenance checks.
pub fn model_hash(m: &FieldModel) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: f64| {
        for b in v.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for c in m
        .coils
        .iter()
        .flat_map(|c| c.sources.iter())
        .chain(m.offset.iter())
    {
        c.position_m
            .iter()
            .chain(&c.direction)
            .chain(&c.coefficients)
            .for_each(|v| eat(*v));
    }
    format!("{h:016x}")
}
