//! The total field of a model at fixed coil currents, for the simulator's RK4 stages: every
//! point-dipole source (order-1 exterior term) has its strength and its coil's current
//! folded into one moment vector `m = b₁ · i · ẑ`, stored as arrays, so a stage costs one
//! pass over the sources instead of one per coil plus a 3×3 scale-add per coil. Sources with
//! higher orders (and the `Offset` background) keep the general path, weighted by their
//! current. [`FoldedField::field_and_force`] gives the field and the force on one magnet
//! without forming the gradient (what the simulator's RK4 stages need).
//!
//! Invariants: [`FoldedField::field_at`] equals [`FieldModel::field_at`] at the currents of
//! the last [`FoldedField::set_currents`] up to rounding (summation order; tested to 1e-13
//! of the summed magnitudes on the MSRL calibrations), `field_and_force` equals its `G m`;
//! the portable and the AVX kernel agree bit for bit (same per-lane operations, no FMA), so
//! a seed gives the same recording on every x86-64; nothing allocates after construction.

use super::mpem::{Family, Source};
use super::FieldModel;
use nalgebra::{Matrix3, Vector3};

/// Dipoles evaluated side by side. The arithmetic is written per lane on plain arrays, so
/// every build computes the same IEEE operations in the same order (one seed, one
/// recording, on any x86-64): the compiler vectorises the lanes as two SSE2 registers, or as
/// one AVX register in the copy compiled for AVX (no FMA: contraction would change rounding).
const LANES: usize = 4;
/// Where padding dipoles (zero moment) sit (m): far from any workspace, never singular.
const PAD_POSITION_M: f64 = 1.0e3;

type Lane = [f64; LANES];

/// Which current weights a source: a coil's, or none (the constant background).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Weight {
    Coil(usize),
    Background,
}

/// A field model's sources at fixed currents.
#[derive(Clone, Debug)]
pub struct FoldedField {
    /// Point dipoles, structure of arrays: `b₁ ẑ` per ampere (T·m³/A).
    unit_moment: [Vec<f64>; 3],
    dipole_weight: Vec<Weight>,
    /// The same positions and the folded moments `b₁ i ẑ` (T·m³) of the last
    /// `set_currents`, in lanes: `[x, y, z, mx, my, mz]` per group of four dipoles.
    lanes: Vec<[Lane; 6]>,
    /// Sources with higher orders, their weight and its present value.
    general: Vec<(Source, Weight, f64)>,
    /// The machine runs the AVX copy of the dipole kernels (same results, wider registers).
    avx: bool,
}

impl FoldedField {
    /// The sources of `model`, with all currents zero.
    pub fn new(model: &FieldModel) -> FoldedField {
        let mut f = FoldedField {
            unit_moment: Default::default(),
            dipole_weight: Vec::new(),
            lanes: Vec::new(),
            general: Vec::new(),
            avx: kernels::avx_available(),
        };
        let mut pos: [Vec<f64>; 3] = Default::default();
        let all = model
            .coils
            .iter()
            .enumerate()
            .flat_map(|(j, c)| c.sources.iter().map(move |s| (s, Weight::Coil(j))))
            .chain(model.offset.iter().map(|s| (s, Weight::Background)));
        for (s, w) in all {
            if s.family == Family::Exterior && s.coefficients.len() == 1 {
                for k in 0..3 {
                    pos[k].push(s.position_m[k]);
                    f.unit_moment[k].push(s.coefficients[0] * s.direction[k]);
                }
                f.dipole_weight.push(w);
            } else {
                f.general.push((s.clone(), w, 0.0));
            }
        }
        // pad to whole lanes: zero moments far away (their field is exactly 0)
        while !f.dipole_weight.len().is_multiple_of(LANES) {
            for k in 0..3 {
                pos[k].push(PAD_POSITION_M);
                f.unit_moment[k].push(0.0);
            }
            f.dipole_weight.push(Weight::Background);
        }
        f.lanes = (0..f.dipole_weight.len() / LANES)
            .map(|g| {
                let mut lane = [[0.0; LANES]; 6];
                for k in 0..3 {
                    lane[k].copy_from_slice(&pos[k][g * LANES..(g + 1) * LANES]);
                }
                lane
            })
            .collect();
        f.set_currents(&[]);
        f
    }

    /// Fold the currents `currents_a` (A, one per coil; missing coils count as zero): only
    /// the moment lanes change, the positions were laid out at construction.
    pub fn set_currents(&mut self, currents_a: &[f64]) {
        let weight = |w: Weight| match w {
            Weight::Coil(j) => currents_a.get(j).copied().unwrap_or(0.0),
            Weight::Background => 1.0,
        };
        for (g, lane) in self.lanes.iter_mut().enumerate() {
            let w: Lane = std::array::from_fn(|l| weight(self.dipole_weight[g * LANES + l]));
            for k in 0..3 {
                let unit = &self.unit_moment[k][g * LANES..(g + 1) * LANES];
                for l in 0..LANES {
                    lane[3 + k][l] = unit[l] * w[l];
                }
            }
        }
        for (_, w, value) in self.general.iter_mut() {
            *value = weight(*w);
        }
    }

    /// Total field (T) and full gradient (T/m) at `p` (m) for the folded currents.
    pub fn field_at(&self, p: &[f64; 3]) -> (Vector3<f64>, Matrix3<f64>) {
        let acc = kernels::field_and_gradient(&self.lanes, p, self.avx);
        let sum = |k: usize| reduce(&acc[k]);
        let mut bv = Vector3::new(sum(0), sum(1), sum(2));
        let (xx, xy, xz, yy, yz, zz) = (sum(3), sum(4), sum(5), sum(6), sum(7), sum(8));
        let mut g = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        for (src, _, w) in &self.general {
            if *w != 0.0 {
                let (bs, gs) = src.field_and_gradient(p);
                bv += *w * bs;
                g += *w * gs;
            }
        }
        (bv, g)
    }

    /// Total field (T) at `p` (m) and the force (N) on a point dipole of moment `m` (A·m²)
    /// there, `F = ∇(m·B) = G m`, for the folded currents: what the simulator needs at each
    /// RK4 stage, without forming the gradient (three sums instead of six, no 3×3 product).
    pub fn field_and_force(&self, p: &[f64; 3], m: &[f64; 3]) -> (Vector3<f64>, Vector3<f64>) {
        let acc = kernels::field_and_force(&self.lanes, p, m, self.avx);
        let sum = |k: usize| reduce(&acc[k]);
        let mut bv = Vector3::new(sum(0), sum(1), sum(2));
        let mut f = Vector3::new(sum(3), sum(4), sum(5));
        let mv = Vector3::new(m[0], m[1], m[2]);
        for (src, _, w) in &self.general {
            if *w != 0.0 {
                let (bs, gs) = src.field_and_gradient(p);
                bv += *w * bs;
                f += *w * (gs * mv);
            }
        }
        (bv, f)
    }
}

/// The lanes' sum in a fixed order (the same on every build).
fn reduce(a: &Lane) -> f64 {
    (a[0] + a[1]) + (a[2] + a[3])
}

/// The dipole sums, once in portable code and once compiled for AVX; both are the same
/// per-lane arithmetic (`#[inline(always)]` bodies), so they agree bit for bit.
mod kernels {
    use super::{Lane, LANES};

    /// Whether this CPU runs the AVX copy.
    pub fn avx_available() -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            std::arch::is_x86_feature_detected!("avx")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    }

    /// One group of four dipoles: offsets `r = p − c`, `1/R`, unit vectors `u`, `s·u` and
    /// `1/R³`, per lane.
    #[inline(always)]
    fn geometry(src: &[Lane; 6], p: &[f64; 3]) -> ([Lane; 3], Lane, Lane) {
        let mut u = [[0.0; LANES]; 3];
        let mut su = [0.0; LANES];
        let mut inv_r = [0.0; LANES];
        for l in 0..LANES {
            let (rx, ry, rz) = (p[0] - src[0][l], p[1] - src[1][l], p[2] - src[2][l]);
            inv_r[l] = 1.0 / (rx * rx + ry * ry + rz * rz).sqrt();
            u[0][l] = rx * inv_r[l];
            u[1][l] = ry * inv_r[l];
            u[2][l] = rz * inv_r[l];
            su[l] = src[3][l] * u[0][l] + src[4][l] * u[1][l] + src[5][l] * u[2][l];
        }
        (u, su, inv_r)
    }

    /// `b = (3 (s·u) u − s)/R³`, `G = 3/R⁴ [u sᵀ + s uᵀ + (s·u) I − 5 (s·u) u uᵀ]` summed
    /// per lane: `[bx, by, bz, Gxx, Gxy, Gxz, Gyy, Gyz, Gzz]`.
    #[inline(always)]
    fn gradient_body(lanes: &[[Lane; 6]], p: &[f64; 3]) -> [Lane; 9] {
        let mut acc = [[0.0; LANES]; 9];
        for src in lanes {
            let (u, su, inv_r) = geometry(src, p);
            for l in 0..LANES {
                let (ux, uy, uz) = (u[0][l], u[1][l], u[2][l]);
                let (s0, s1, s2) = (src[3][l], src[4][l], src[5][l]);
                let mu = su[l];
                let inv_r3 = inv_r[l] * inv_r[l] * inv_r[l];
                let mu3 = 3.0 * mu;
                acc[0][l] += inv_r3 * (mu3 * ux - s0);
                acc[1][l] += inv_r3 * (mu3 * uy - s1);
                acc[2][l] += inv_r3 * (mu3 * uz - s2);
                let k = 3.0 * inv_r3 * inv_r[l];
                let mu5 = 5.0 * mu;
                acc[3][l] += k * (2.0 * ux * s0 + mu - mu5 * ux * ux);
                acc[4][l] += k * (ux * s1 + s0 * uy - mu5 * ux * uy);
                acc[5][l] += k * (ux * s2 + s0 * uz - mu5 * ux * uz);
                acc[6][l] += k * (2.0 * uy * s1 + mu - mu5 * uy * uy);
                acc[7][l] += k * (uy * s2 + s1 * uz - mu5 * uy * uz);
                acc[8][l] += k * (2.0 * uz * s2 + mu - mu5 * uz * uz);
            }
        }
        acc
    }

    /// `b` as above and `G m = 3/R⁴ [u (s·m) + s (u·m) + (s·u) m − 5 (s·u)(u·m) u]` summed
    /// per lane: `[bx, by, bz, Fx, Fy, Fz]`. Written in the offset `r = R u` and powers of
    /// `1/R` (fewer products than through `u`): `b = (3 (s·r) r/R² − s)/R³`,
    /// `G m = 3/R⁵ [r (s·m − 5 (s·r)(r·m)/R²) + s (r·m) + (s·r) m]`.
    #[inline(always)]
    fn force_body(lanes: &[[Lane; 6]], p: &[f64; 3], m: &[f64; 3]) -> [Lane; 6] {
        let mut acc = [[0.0; LANES]; 6];
        for src in lanes {
            for l in 0..LANES {
                let (rx, ry, rz) = (p[0] - src[0][l], p[1] - src[1][l], p[2] - src[2][l]);
                let (s0, s1, s2) = (src[3][l], src[4][l], src[5][l]);
                let inv_r = 1.0 / (rx * rx + ry * ry + rz * rz).sqrt();
                let inv_r2 = inv_r * inv_r;
                let inv_r3 = inv_r2 * inv_r;
                let sr = s0 * rx + s1 * ry + s2 * rz;
                let rm = rx * m[0] + ry * m[1] + rz * m[2];
                let sm = s0 * m[0] + s1 * m[1] + s2 * m[2];
                let t = 3.0 * sr * inv_r2;
                acc[0][l] += inv_r3 * (t * rx - s0);
                acc[1][l] += inv_r3 * (t * ry - s1);
                acc[2][l] += inv_r3 * (t * rz - s2);
                let k = 3.0 * inv_r3 * inv_r2;
                let w = sm - 5.0 * sr * rm * inv_r2;
                acc[3][l] += k * (rx * w + s0 * rm + sr * m[0]);
                acc[4][l] += k * (ry * w + s1 * rm + sr * m[1]);
                acc[5][l] += k * (rz * w + s2 * rm + sr * m[2]);
            }
        }
        acc
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn gradient_avx(lanes: &[[Lane; 6]], p: &[f64; 3]) -> [Lane; 9] {
        gradient_body(lanes, p)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn force_avx(lanes: &[[Lane; 6]], p: &[f64; 3], m: &[f64; 3]) -> [Lane; 6] {
        force_body(lanes, p, m)
    }

    /// The gradient sums; `avx` only where [`avx_available`] said so.
    pub fn field_and_gradient(lanes: &[[Lane; 6]], p: &[f64; 3], avx: bool) -> [Lane; 9] {
        #[cfg(target_arch = "x86_64")]
        if avx {
            // SAFETY: `avx` is true only when the CPU reported AVX at construction.
            return unsafe { gradient_avx(lanes, p) };
        }
        let _ = avx;
        gradient_body(lanes, p)
    }

    /// The force sums; `avx` only where [`avx_available`] said so.
    pub fn field_and_force(
        lanes: &[[Lane; 6]],
        p: &[f64; 3],
        m: &[f64; 3],
        avx: bool,
    ) -> [Lane; 6] {
        #[cfg(target_arch = "x86_64")]
        if avx {
            // SAFETY: `avx` is true only when the CPU reported AVX at construction.
            return unsafe { force_avx(lanes, p, m) };
        }
        let _ = avx;
        force_body(lanes, p, m)
    }

    #[cfg(test)]
    pub(super) fn force_portable(lanes: &[[Lane; 6]], p: &[f64; 3], m: &[f64; 3]) -> [Lane; 6] {
        force_body(lanes, p, m)
    }

    #[cfg(test)]
    pub(super) fn gradient_portable(lanes: &[[Lane; 6]], p: &[f64; 3]) -> [Lane; 9] {
        gradient_body(lanes, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::discovery::find_system;
    use crate::magnetics::yaml::load_mpem_yaml;

    fn check(model: &FieldModel) {
        let mut folded = FoldedField::new(model);
        let mut rnd = crate::testing::uniform_pm1(99);
        for _ in 0..200 {
            let currents: Vec<f64> = (0..model.n_coils()).map(|_| 10.0 * rnd()).collect();
            folded.set_currents(&currents);
            let p = [0.04 * rnd(), 0.04 * rnd(), 0.04 * rnd()];
            let (b0, g0) = model.field_at(&p, &currents);
            let (b1, g1) = folded.field_at(&p);
            // rounding scale: the sum of the sources' magnitudes that cancel in the total
            let (mut scale_b, mut scale_g) = (1e-12, 1e-12);
            for (coil, i) in model.coils.iter().zip(&currents) {
                for src in &coil.sources {
                    let (bs, gs) = src.field_and_gradient(&p);
                    scale_b += i.abs() * bs.norm();
                    scale_g += i.abs() * gs.norm();
                }
            }
            assert!(
                (b1 - b0).norm() <= 1e-13 * scale_b,
                "{}: b {b1} vs {b0}",
                model.name
            );
            assert!(
                (g1 - g0).norm() <= 1e-13 * scale_g,
                "{}: G {g1} vs {g0}",
                model.name
            );
            // the force on a magnet of 0.1 A·m² pointing anywhere: G m without G
            let m = [0.1 * rnd(), 0.1 * rnd(), 0.1 * rnd()];
            let (b2, f2) = folded.field_and_force(&p, &m);
            let f0 = g0 * Vector3::new(m[0], m[1], m[2]);
            assert!((b2 - b0).norm() <= 1e-13 * scale_b, "{}: b", model.name);
            assert!(
                (f2 - f0).norm() <= 1e-13 * scale_g * 0.2,
                "{}: F {f2} vs {f0}",
                model.name
            );
            // the kernel this machine runs equals the portable one bit for bit
            let lanes = &folded.lanes;
            let same = |a: &[Lane], b: &[Lane]| {
                a.iter()
                    .flatten()
                    .map(|x| x.to_bits())
                    .eq(b.iter().flatten().map(|x| x.to_bits()))
            };
            assert!(same(
                &kernels::field_and_force(lanes, &p, &m, folded.avx),
                &kernels::force_portable(lanes, &p, &m)
            ));
            assert!(same(
                &kernels::field_and_gradient(lanes, &p, folded.avx),
                &kernels::gradient_portable(lanes, &p)
            ));
        }
    }

    #[test]
    fn equals_the_model_on_every_shipped_system() {
        for name in ["octomag", "navion"] {
            check(&find_system(name).expect("ships").field);
        }
    }

    #[test]
    fn equals_the_model_on_the_msrl_calibrations() {
        // the shipped copies (dipole-only and higher-order sources, Offset backgrounds)
        let mut n = 0;
        for name in crate::bundled::list("calibrations/msrl") {
            if name.ends_with(".yaml") {
                let path = crate::bundled::path("calibrations/msrl").join(name);
                check(&load_mpem_yaml(&path).expect("loads"));
                n += 1;
            }
        }
        assert!(n >= 3, "{n} bundled calibrations");
    }

    #[test]
    fn zero_currents_leave_only_the_background() {
        let model = find_system("octomag").expect("ships").field;
        let folded = FoldedField::new(&model);
        let (b, g) = folded.field_at(&[0.001, 0.002, -0.003]);
        let (b0, g0) = model.field_at(&[0.001, 0.002, -0.003], &[0.0; 8]);
        assert!((b - b0).norm() <= 1e-15 && (g - g0).norm() <= 1e-15);
    }
}
