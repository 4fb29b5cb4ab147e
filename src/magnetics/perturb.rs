//! Model error for the simulated rig: a "true" field model derived from a calibration by
//! per-coil gain errors and per-coil rigid shifts (every source of a coil moves together —
//! the MSRL fits have near-cancelling source pairs, e.g. OctoMag coil 3's two sources 2 cm
//! from the centre, so moving sources independently is not a physical error).
//!
//! Coil k: gain `1 + σ_g z_k` on every coefficient, shift `σ_s (z_x, z_y, z_z)` (per axis,
//! m) on every source position, z ~ N(0, 1) from one seeded ChaCha8 stream in coil order
//! (gain, then x, y, z). Deterministic for a seed; the offset background is unchanged.

use super::FieldModel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A perturbation of a field model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perturbation {
    /// σ of the relative per-coil gain error (e.g. 0.03 = 3 %).
    pub gain_sigma: f64,
    /// σ of the per-coil rigid shift, per axis (m).
    pub shift_sigma_m: f64,
    /// Seed of the draws.
    pub seed: u64,
}

impl Perturbation {
    /// Parse `gain=0.03,shift_mm=1,seed=7` (any subset; defaults 0, 0, 1).
    pub fn parse(text: &str) -> Result<Perturbation, String> {
        let mut p = Perturbation {
            gain_sigma: 0.0,
            shift_sigma_m: 0.0,
            seed: 1,
        };
        for part in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| format!("{part:?}: write key=value (gain, shift_mm, seed)"))?;
            let bad = || format!("{part:?}: {v:?} is not a number");
            match k.trim() {
                "gain" => p.gain_sigma = v.trim().parse().map_err(|_| bad())?,
                "shift_mm" => {
                    p.shift_sigma_m = v.trim().parse::<f64>().map_err(|_| bad())? * 1e-3
                }
                "seed" => p.seed = v.trim().parse().map_err(|_| bad())?,
                other => {
                    return Err(format!(
                        "unknown key `{other}` — use gain (relative σ), shift_mm (σ per axis, mm), seed"
                    ))
                }
            }
        }
        let gain_ok = p.gain_sigma.is_finite() && (0.0..0.5).contains(&p.gain_sigma);
        let shift_ok = p.shift_sigma_m.is_finite() && (0.0..0.05).contains(&p.shift_sigma_m);
        if !(gain_ok && shift_ok) {
            return Err(format!(
                "gain σ {} must be in [0, 0.5) and shift σ {} mm in [0, 50)",
                p.gain_sigma,
                p.shift_sigma_m * 1e3
            ));
        }
        Ok(p)
    }

    /// The perturbed model.
    pub fn apply(&self, model: &FieldModel) -> FieldModel {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        // standard normal draws by Box–Muller
        let mut z = || -> f64 {
            let u1: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
            let u2: f64 = rng.gen::<f64>();
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        };
        let mut out = model.clone();
        out.name = format!("{} (perturbed: {})", model.name, self.describe());
        for coil in &mut out.coils {
            let gain = 1.0 + self.gain_sigma * z();
            let shift = [
                self.shift_sigma_m * z(),
                self.shift_sigma_m * z(),
                self.shift_sigma_m * z(),
            ];
            for s in &mut coil.sources {
                for c in &mut s.coefficients {
                    *c *= gain;
                }
                for (p, d) in s.position_m.iter_mut().zip(shift) {
                    *p += d;
                }
            }
        }
        out
    }

    /// `gain σ 3 %, shift σ 1.0 mm, seed 7`.
    pub fn describe(&self) -> String {
        format!(
            "gain σ {:.1} %, shift σ {:.1} mm per axis, seed {}",
            100.0 * self.gain_sigma,
            1e3 * self.shift_sigma_m,
            self.seed
        )
    }
}

/// `model` with every coil's field × `factor` (a calibration whose gains are all off by the
/// same amount, e.g. 0.9: the true coils are 10 % weaker than the controller believes).
pub fn scaled(model: &FieldModel, factor: f64) -> FieldModel {
    let mut out = model.clone();
    out.name = format!("{} (every coil × {factor})", model.name);
    for coil in &mut out.coils {
        for s in &mut coil.sources {
            for c in &mut s.coefficients {
                *c *= factor;
            }
        }
    }
    out
}
