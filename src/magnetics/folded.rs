//! The total field of a model at fixed coil currents, for the simulator's RK4 stages: every
//! point-dipole source (order-1 exterior term) has its strength and its coil's current
//! folded into one moment vector `m = b₁ · i · ẑ`, stored as arrays, so a stage costs one
//! pass over the sources instead of one per coil plus a 3×3 scale-add per coil. Sources with
//! higher orders (and the `Offset` background) keep the general path, weighted by their
//! current.
//!
//! Invariants: [`FoldedField::field_at`] equals [`FieldModel::field_at`] at the currents of
//! the last [`FoldedField::set_currents`] up to rounding (summation order; tested to 1e-13
//! of the summed magnitudes on the MSRL calibrations); nothing allocates after construction.

use super::mpem::{Family, Source};
use super::FieldModel;
use nalgebra::{Matrix3, Vector3};
use wide::f64x2 as f64x4;

/// Dipoles evaluated side by side (`wide::f64x4`: one AVX or two SSE2 registers).
const LANES: usize = 2;
/// Where padding dipoles (zero moment) sit (m): far from any workspace, never singular.
const PAD_POSITION_M: f64 = 1.0e3;

/// Which current weights a source: a coil's, or none (the constant background).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Weight {
    Coil(usize),
    Background,
}

/// A field model's sources at fixed currents.
#[derive(Clone, Debug)]
pub struct FoldedField {
    /// Point dipoles, structure of arrays: positions (m) and `b₁ ẑ` per ampere (T·m³/A).
    pos: [Vec<f64>; 3],
    unit_moment: [Vec<f64>; 3],
    dipole_weight: Vec<Weight>,
    /// The same positions and the folded moments `b₁ i ẑ` (T·m³) of the last
    /// `set_currents`, in SIMD lanes: `[x, y, z, mx, my, mz]` per group of four dipoles.
    lanes: Vec<[f64x4; 6]>,
    /// Sources with higher orders, their weight and its present value.
    general: Vec<(Source, Weight, f64)>,
}

impl FoldedField {
    /// The sources of `model`, with all currents zero.
    pub fn new(model: &FieldModel) -> FoldedField {
        let mut f = FoldedField {
            pos: Default::default(),
            unit_moment: Default::default(),
            dipole_weight: Vec::new(),
            lanes: Vec::new(),
            general: Vec::new(),
        };
        let all = model
            .coils
            .iter()
            .enumerate()
            .flat_map(|(j, c)| c.sources.iter().map(move |s| (s, Weight::Coil(j))))
            .chain(model.offset.iter().map(|s| (s, Weight::Background)));
        for (s, w) in all {
            if s.family == Family::Exterior && s.coefficients.len() == 1 {
                for k in 0..3 {
                    f.pos[k].push(s.position_m[k]);
                    f.unit_moment[k].push(s.coefficients[0] * s.direction[k]);
                }
                f.dipole_weight.push(w);
            } else {
                f.general.push((s.clone(), w, 0.0));
            }
        }
        // pad to whole lanes: zero moments far away (their field is exactly 0)
        while f.dipole_weight.len() % LANES != 0 {
            for k in 0..3 {
                f.pos[k].push(PAD_POSITION_M);
                f.unit_moment[k].push(0.0);
            }
            f.dipole_weight.push(Weight::Background);
        }
        let zero = f64x4::splat(0.0);
        f.lanes = vec![[zero; 6]; f.dipole_weight.len() / LANES];
        f.set_currents(&[]);
        f
    }

    /// Fold the currents `currents_a` (A, one per coil; missing coils count as zero).
    pub fn set_currents(&mut self, currents_a: &[f64]) {
        let weight = |w: Weight| match w {
            Weight::Coil(j) => currents_a.get(j).copied().unwrap_or(0.0),
            Weight::Background => 1.0,
        };
        for (g, lane) in self.lanes.iter_mut().enumerate() {
            let at = |v: &[f64], l: usize| v[g * LANES + l];
            for k in 0..3 {
                lane[k] = f64x4::new(std::array::from_fn(|l| at(&self.pos[k], l)));
                lane[3 + k] = f64x4::new(std::array::from_fn(|l| {
                    at(&self.unit_moment[k], l) * weight(self.dipole_weight[g * LANES + l])
                }));
            }
        }
        for (_, w, value) in self.general.iter_mut() {
            *value = weight(*w);
        }
    }

    /// Total field (T) and full gradient (T/m) at `p` (m) for the folded currents.
    pub fn field_at(&self, p: &[f64; 3]) -> (Vector3<f64>, Matrix3<f64>) {
        // b and the six distinct entries of the symmetric gradient, summed over the dipoles
        // in lanes of four (the arrays are padded with zero moments, which add exactly 0):
        // b = (3 (m·u) u − m)/R³, G = 3/R⁴ [u mᵀ + m uᵀ + (m·u) I − 5 (m·u) u uᵀ]
        let zero = f64x4::splat(0.0);
        let mut acc = [zero; 9];
        let (x, y, z) = (f64x4::splat(p[0]), f64x4::splat(p[1]), f64x4::splat(p[2]));
        let (one, two, three, five) = (
            f64x4::splat(1.0),
            f64x4::splat(2.0),
            f64x4::splat(3.0),
            f64x4::splat(5.0),
        );
        for [cx, cy, cz, m0, m1, m2] in &self.lanes {
            let (rx, ry, rz) = (x - *cx, y - *cy, z - *cz);
            let inv_r = one / (rx * rx + ry * ry + rz * rz).sqrt();
            let (ux, uy, uz) = (rx * inv_r, ry * inv_r, rz * inv_r);
            let (m0, m1, m2) = (*m0, *m1, *m2);
            let mu = m0 * ux + m1 * uy + m2 * uz;
            let inv_r3 = inv_r * inv_r * inv_r;
            let mu3 = three * mu;
            acc[0] += inv_r3 * (mu3 * ux - m0);
            acc[1] += inv_r3 * (mu3 * uy - m1);
            acc[2] += inv_r3 * (mu3 * uz - m2);
            let k = three * inv_r3 * inv_r;
            let mu5 = five * mu;
            acc[3] += k * (two * ux * m0 + mu - mu5 * ux * ux);
            acc[4] += k * (ux * m1 + m0 * uy - mu5 * ux * uy);
            acc[5] += k * (ux * m2 + m0 * uz - mu5 * ux * uz);
            acc[6] += k * (two * uy * m1 + mu - mu5 * uy * uy);
            acc[7] += k * (uy * m2 + m1 * uz - mu5 * uy * uz);
            acc[8] += k * (two * uz * m2 + mu - mu5 * uz * uz);
        }
        let sum = |k: usize| acc[k].reduce_add();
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::magnetics::system::find_system;
    use crate::magnetics::yaml::load_mpem_yaml;

    fn check(model: &FieldModel) {
        let mut folded = FoldedField::new(model);
        let mut seed = 99u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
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
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("calibrations/msrl");
        let mut n = 0;
        for e in std::fs::read_dir(&dir).expect("calibrations/msrl") {
            let path = e.expect("entry").path();
            if path.extension().and_then(|x| x.to_str()) == Some("yaml") {
                check(&load_mpem_yaml(&path).expect("loads"));
                n += 1;
            }
        }
        assert!(n >= 3, "{n} calibrations in {}", dir.display());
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
