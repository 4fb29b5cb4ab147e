//! Fixed-capacity dense matrices and an allocation-free SVD pseudo-inverse.
//!
//! nalgebra's SVD is allocation-free only for compile-time dimensions, but the task matrix
//! of an allocation has run-time shape (2 rows per agent for torque tasks, 3–8 for field
//! tasks; 3 or 8 coils). [`Mat`] stores up to [`MAX_ROWS`]×[`MAX_COLS`] entries inline and
//! [`Mat::pinv_into`] computes the Moore–Penrose pseudo-inverse by one-sided (Hestenes)
//! Jacobi SVD, which is accurate to high relative precision and needs no heap.
//!
//! Invariant: entries outside `rows × cols` are never read.

use crate::magnetics::MAX_COILS;

/// Maximum rows of a task matrix (e.g. two agents × 8 field/gradient rows).
pub const MAX_ROWS: usize = 16;
/// Maximum columns (coils).
pub const MAX_COLS: usize = if MAX_COILS > MAX_ROWS {
    MAX_COILS
} else {
    MAX_ROWS
};

/// A dense `rows × cols` matrix with inline storage (row-major).
#[derive(Clone, Debug, PartialEq)]
pub struct Mat {
    data: [[f64; MAX_COLS]; MAX_COLS],
    rows: usize,
    cols: usize,
}

impl Default for Mat {
    fn default() -> Self {
        Mat::zeros(0, 0)
    }
}

/// What the SVD of the last pseudo-inverse found.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SvdInfo {
    /// Numerical rank: singular values above `rcond · σ_max`.
    pub rank: usize,
    /// Largest singular value.
    pub sigma_max: f64,
    /// Smallest of the `min(rows, cols)` singular values (0 when rank-deficient).
    pub sigma_min: f64,
    /// `σ_max / σ_min` over the `min(rows, cols)` singular values (∞ if rank-deficient).
    pub condition_number: f64,
}

impl Mat {
    /// A zero matrix of the given shape. Panics (a programming error) if the shape exceeds
    /// the capacity; callers check user-controlled shapes first.
    pub fn zeros(rows: usize, cols: usize) -> Mat {
        assert!(
            rows <= MAX_COLS && cols <= MAX_COLS,
            "Mat capacity exceeded"
        );
        Mat {
            data: [[0.0; MAX_COLS]; MAX_COLS],
            rows,
            cols,
        }
    }

    /// Reshape to `rows × cols` and zero the used block (no allocation).
    pub fn reset(&mut self, rows: usize, cols: usize) {
        assert!(
            rows <= MAX_COLS && cols <= MAX_COLS,
            "Mat capacity exceeded"
        );
        self.rows = rows;
        self.cols = cols;
        for r in self.data.iter_mut().take(rows) {
            r[..cols].fill(0.0);
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Entry `(r, c)`.
    #[inline]
    pub fn get(&self, r: usize, c: usize) -> f64 {
        self.data[r][c]
    }

    /// Set entry `(r, c)`.
    #[inline]
    pub fn set(&mut self, r: usize, c: usize, v: f64) {
        self.data[r][c] = v;
    }

    /// Row `r` as a slice of length `cols`.
    #[inline]
    pub fn row(&self, r: usize) -> &[f64] {
        &self.data[r][..self.cols]
    }

    /// `y = self · x` (`x.len() ≥ cols`, `y.len() ≥ rows`).
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        for (r, yr) in y.iter_mut().enumerate().take(self.rows) {
            *yr = self.data[r][..self.cols]
                .iter()
                .zip(x)
                .map(|(a, b)| a * b)
                .sum();
        }
    }

    /// `y = selfᵀ · x` (`x.len() ≥ rows`, `y.len() ≥ cols`).
    pub fn mul_t_vec(&self, x: &[f64], y: &mut [f64]) {
        y[..self.cols].fill(0.0);
        for (r, &xr) in x.iter().enumerate().take(self.rows) {
            for (yc, a) in y.iter_mut().zip(&self.data[r][..self.cols]) {
                *yc += a * xr;
            }
        }
    }

    /// `out = self · other`.
    pub fn mul_into(&self, other: &Mat, out: &mut Mat) {
        debug_assert_eq!(self.cols, other.rows);
        out.reset(self.rows, other.cols);
        for r in 0..self.rows {
            for k in 0..self.cols {
                let a = self.data[r][k];
                if a == 0.0 {
                    continue;
                }
                for c in 0..other.cols {
                    out.data[r][c] += a * other.data[k][c];
                }
            }
        }
    }

    /// Largest absolute entry-sum over rows: `max_k Σ_j |self_kj|` (the ∞→∞ operator norm).
    pub fn max_abs_row_sum(&self) -> f64 {
        (0..self.rows)
            .map(|r| self.row(r).iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    /// Moore–Penrose pseudo-inverse into `out` (`cols × rows`), singular values below
    /// `rcond · σ_max` treated as zero. Returns rank and conditioning.
    ///
    /// One-sided Jacobi on `W = selfᵀ` (columns = rows of self): rotations `V` make the
    /// columns of `W V` orthogonal, so `selfᵀ = U Σ Vᵀ` with `U Σ = W V`, and
    /// `self^† = U Σ⁻¹ Vᵀ = Σ_j w_j v_jᵀ / σ_j²` (sum over kept `j`).
    pub fn pinv_into(&self, rcond: f64, out: &mut Mat) -> SvdInfo {
        let (r, n) = (self.rows, self.cols);
        out.reset(n, r);
        if r == 0 || n == 0 {
            return SvdInfo::default();
        }
        // w[j] = row j of self (length n); v = I_r.
        let mut w = [[0.0f64; MAX_COLS]; MAX_COLS];
        let mut v = [[0.0f64; MAX_COLS]; MAX_COLS];
        for j in 0..r {
            w[j][..n].copy_from_slice(&self.data[j][..n]);
            v[j][j] = 1.0;
        }
        let eps = f64::EPSILON;
        for _sweep in 0..60 {
            let mut rotated = false;
            for p in 0..r {
                for q in (p + 1)..r {
                    let (mut a, mut b, mut g) = (0.0, 0.0, 0.0);
                    for k in 0..n {
                        a += w[p][k] * w[p][k];
                        b += w[q][k] * w[q][k];
                        g += w[p][k] * w[q][k];
                    }
                    if g == 0.0 || g.abs() <= eps * (a * b).sqrt() {
                        continue;
                    }
                    rotated = true;
                    let zeta = (b - a) / (2.0 * g);
                    let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                    let c = 1.0 / (1.0 + t * t).sqrt();
                    let s = c * t;
                    for k in 0..n {
                        let (wp, wq) = (w[p][k], w[q][k]);
                        w[p][k] = c * wp - s * wq;
                        w[q][k] = s * wp + c * wq;
                    }
                    for k in 0..r {
                        let (vp, vq) = (v[p][k], v[q][k]);
                        v[p][k] = c * vp - s * vq;
                        v[q][k] = s * vp + c * vq;
                    }
                }
            }
            if !rotated {
                break;
            }
        }
        // v[j] holds column j of V (as a row of the array): v[j][i] = V_ij.
        let mut sig = [0.0f64; MAX_COLS];
        for j in 0..r {
            sig[j] = w[j][..n].iter().map(|x| x * x).sum::<f64>().sqrt();
        }
        let smax = sig[..r].iter().cloned().fold(0.0, f64::max);
        let tol = rcond * smax;
        let mut rank = 0;
        for j in 0..r {
            if sig[j] > tol && sig[j] > 0.0 {
                rank += 1;
                let inv2 = 1.0 / (sig[j] * sig[j]);
                for k in 0..n {
                    let wk = w[j][k] * inv2;
                    if wk == 0.0 {
                        continue;
                    }
                    for i in 0..r {
                        out.data[k][i] += wk * v[j][i];
                    }
                }
            }
        }
        // the min(r, n) largest singular values define the conditioning
        let m = r.min(n);
        let mut sorted = sig;
        sorted[..r].sort_by(|a, b| b.partial_cmp(a).unwrap_or(std::cmp::Ordering::Equal));
        let smin = if rank >= m { sorted[m - 1] } else { 0.0 };
        SvdInfo {
            rank,
            sigma_max: smax,
            sigma_min: smin,
            condition_number: if smin > 0.0 {
                smax / smin
            } else {
                f64::INFINITY
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;
    use rand::{Rng, SeedableRng};

    fn random(rows: usize, cols: usize, rng: &mut impl Rng) -> (Mat, DMatrix<f64>) {
        let mut m = Mat::zeros(rows, cols);
        let d = DMatrix::from_fn(rows, cols, |_, _| rng.gen_range(-1.0..1.0));
        for r in 0..rows {
            for c in 0..cols {
                m.set(r, c, d[(r, c)]);
            }
        }
        (m, d)
    }

    #[test]
    fn pinv_matches_nalgebra_on_random_shapes() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for &(r, c) in &[
            (2, 8),
            (3, 8),
            (4, 8),
            (6, 8),
            (8, 8),
            (8, 3),
            (3, 3),
            (16, 8),
            (1, 5),
        ] {
            let (m, d) = random(r, c, &mut rng);
            let mut p = Mat::default();
            let info = m.pinv_into(1e-12, &mut p);
            let pd = d.clone().pseudo_inverse(1e-12).expect("pinv");
            assert_eq!(info.rank, r.min(c));
            for i in 0..c {
                for j in 0..r {
                    assert!((p.get(i, j) - pd[(i, j)]).abs() < 1e-10, "{r}x{c}");
                }
            }
            let sv = d.singular_values();
            let (mx, mn) = (sv.max(), sv.min());
            assert!((info.condition_number - mx / mn).abs() < 1e-8 * mx / mn);
        }
    }

    #[test]
    fn rank_deficient_rows_are_cut() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        let (mut m, _) = random(3, 8, &mut rng);
        for c in 0..8 {
            let v = m.get(0, c) + 2.0 * m.get(1, c);
            m.set(2, c, v);
        }
        let mut p = Mat::default();
        let info = m.pinv_into(1e-10, &mut p);
        assert_eq!(info.rank, 2);
        assert!(info.condition_number.is_infinite());
        // Penrose condition A P A = A
        let mut ap = Mat::default();
        m.mul_into(&p, &mut ap);
        let mut apa = Mat::default();
        ap.mul_into(&m, &mut apa);
        for r in 0..3 {
            for c in 0..8 {
                assert!((apa.get(r, c) - m.get(r, c)).abs() < 1e-12);
            }
        }
    }
}
