//! The largest coil current of each tick over a run, commanded and actual, and their p98
//! and maximum: what `emns simulate`, `emns sweep`, the preflight envelope and the
//! reproduction report give. Two numbers because they differ: the *commanded* current is
//! what the amplifiers are told (after the safety filter) — what a limit on the amplifiers
//! sees; the *actual* current is the drivers' output (measured on hardware, the driver model
//! in simulation) — what heats the coils and makes the field. They part in fast transients
//! (the drivers lag): the 2×3D circles command 1.95 A where the drivers reach 1.49 A. Where
//! nothing measures the currents (ROS without a measured topic or `GetActCurrents`) the
//! commands stand in for the actual ones and `currents_measured` says so.
//!
//! Memory: two numbers per pushed tick, reserved at construction.

use super::sample::TickSample;

/// The p98 and maximum of the largest |coil current| per tick, commanded and actual (A).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurrentPeaks {
    /// p98 of the largest |actual current| (drivers' output; A).
    pub actual_p98_a: f64,
    /// Max of the largest |actual current| (A).
    pub actual_max_a: f64,
    /// p98 of the largest |commanded current| (A).
    pub command_p98_a: f64,
    /// Max of the largest |commanded current| (A).
    pub command_max_a: f64,
    /// The actual currents were measured at every pushed tick (false: the commands stood in
    /// at some tick).
    pub currents_measured: bool,
}

/// Per tick the largest |actual| and |commanded| coil current.
#[derive(Clone, Debug)]
pub struct PeakTrace {
    actual_a: Vec<f64>,
    command_a: Vec<f64>,
    measured: bool,
}

impl PeakTrace {
    /// An empty trace with room for `ticks` ticks.
    pub fn with_capacity(ticks: usize) -> PeakTrace {
        PeakTrace {
            actual_a: Vec::with_capacity(ticks),
            command_a: Vec::with_capacity(ticks),
            measured: true,
        }
    }

    /// Take one tick.
    pub fn push(&mut self, r: &TickSample) {
        self.actual_a.push(r.peak_measured_a());
        self.command_a.push(r.peak_command_a());
        self.measured &= r.currents_measured;
    }

    /// Ticks taken.
    pub fn len(&self) -> usize {
        self.actual_a.len()
    }

    /// No tick taken.
    pub fn is_empty(&self) -> bool {
        self.actual_a.is_empty()
    }

    /// p98 and maximum of both (0 for an empty trace).
    pub fn peaks(&self) -> CurrentPeaks {
        let stats = |v: &[f64]| {
            let mut s = v.to_vec();
            s.sort_by(f64::total_cmp);
            (
                percentile_sorted(&s, 0.98),
                s.last().copied().unwrap_or(0.0),
            )
        };
        let (actual_p98_a, actual_max_a) = stats(&self.actual_a);
        let (command_p98_a, command_max_a) = stats(&self.command_a);
        CurrentPeaks {
            actual_p98_a,
            actual_max_a,
            command_p98_a,
            command_max_a,
            currents_measured: self.measured,
        }
    }
}

/// The `q` quantile of an ascending slice (the element at ⌊len·q⌋; 0 when empty).
pub fn percentile_sorted(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let i = ((v.len() as f64 * q) as usize).min(v.len() - 1);
    v[i]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tick(actual: [f64; 2], command: [f64; 2], measured: bool) -> TickSample {
        let mut s = TickSample {
            n_coils: 2,
            currents_measured: measured,
            ..TickSample::default()
        };
        s.meas_a[..2].copy_from_slice(&actual);
        s.cmd_a[..2].copy_from_slice(&command);
        s
    }

    #[test]
    fn both_peaks_come_from_their_own_currents() {
        let mut t = PeakTrace::with_capacity(100);
        for k in 0..100 {
            let x = k as f64 / 100.0;
            // actual lags and stays below the command; signs do not matter
            t.push(&tick([0.5 * x, -0.2], [-x, 0.1], true));
        }
        let p = t.peaks();
        assert_eq!(p.actual_max_a, 0.495);
        assert_eq!(p.command_max_a, 0.99);
        assert_eq!(p.command_p98_a, 0.98);
        assert_eq!(p.actual_p98_a, 0.49);
        assert!(p.currents_measured);
        t.push(&tick([0.0; 2], [0.0; 2], false));
        assert!(!t.peaks().currents_measured);
    }

    #[test]
    fn an_empty_trace_gives_zeros() {
        let p = PeakTrace::with_capacity(0).peaks();
        assert_eq!((p.actual_max_a, p.command_p98_a), (0.0, 0.0));
    }
}
