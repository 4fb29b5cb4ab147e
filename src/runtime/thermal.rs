//! Every coil's I²t level rebuilt from a run's currents with the safety monitor's own model
//! ([`super::safety::i2t_step`]) — for a recording, which keeps only the highest level.
//!
//! Invariant: the levels start at zero with the run, so they are known only when the
//! trace starts at the run's first ticks; otherwise (or when the coil count does not match
//! the setup) they stay NaN, never a guess.

/// Every coil's I²t level through a run, tick by tick from the currents (fractions of the
/// budget).
pub struct ThermalTrace {
    /// Per coil (τ s, i_cont² A²); empty without a setup.
    coils: Vec<(f64, f64)>,
    period_s: f64,
    /// Every coil's level (fraction of the budget; NaN where unknown).
    pub levels: [f64; crate::magnetics::mpem::MAX_COILS],
    started: bool,
}

impl ThermalTrace {
    /// The trace of `setup`'s coils (levels unknown — NaN — without a setup).
    pub fn new(setup: Option<&crate::config::setup::Setup>) -> ThermalTrace {
        let coils = setup.map_or_else(Vec::new, |s| {
            s.system
                .coils
                .iter()
                .map(|c| (c.thermal_time_constant_s, c.continuous_current_a.powi(2)))
                .take(crate::magnetics::mpem::MAX_COILS)
                .collect()
        });
        ThermalTrace {
            period_s: setup.map_or(f64::NAN, |s| 1.0 / s.system.control_rate_hz),
            coils,
            levels: [f64::NAN; crate::magnetics::mpem::MAX_COILS],
            started: false,
        }
    }

    /// The tick at `t_s` with these commanded currents.
    pub fn step(&mut self, t_s: f64, currents_a: &[f64]) {
        if !self.started {
            self.started = true;
            // the levels start at zero with the run: known only from its first ticks on
            if currents_a.len() != self.coils.len()
                || t_s.partial_cmp(&(1.5 * self.period_s)) != Some(std::cmp::Ordering::Less)
            {
                return;
            }
            self.levels[..self.coils.len()].fill(0.0);
        }
        if currents_a.len() != self.coils.len() {
            self.levels.fill(f64::NAN);
            return;
        }
        for ((l, (tau_s, budget)), i) in self.levels.iter_mut().zip(&self.coils).zip(currents_a) {
            *l = super::safety::i2t_step(*l, *i, self.period_s, *tau_s, *budget);
        }
    }
}
