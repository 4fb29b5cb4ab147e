//! A schedule repeated period after period with a learned feed-forward (`emns/ilc`): the
//! feed-forward table looked up each tick by the schedule's phase, a new table taking effect
//! only at a period's start, and each period's tracking error kept as a *trial* — the error
//! of one whole period run with one table from its first tick to its last.
//!
//! Invariants: the tick path ([`PeriodicTrack::before_tick`], [`PeriodicTrack::after_tick`])
//! does not allocate (the buffers are made when tracking starts, a finished period's buffer is
//! swapped, not copied); a period that began before the table in force (or was paused, or
//! skipped a tick) is not a trial; the error is `α_SP − α`, `β_SP − β` with the measured angles
//! corrected by the gravity offset (what the controller sees), rad.

/// A finished trial.
#[derive(Clone, Debug, PartialEq)]
pub struct Trial {
    /// Which period of the schedule (0 = the first).
    pub period: u64,
    /// The feed-forward table in force throughout (0 = none yet, then 1, 2, … in the order
    /// they were given).
    pub version: u64,
    /// Per tick of the period, the error `(α_SP − α, β_SP − β)` (rad).
    pub error_rad: Vec<[f64; 2]>,
    /// Run time at the period's last tick (s).
    pub end_s: f64,
}

/// The learned part of one agent's periodic schedule.
#[derive(Clone, Debug)]
pub struct PeriodicTrack {
    /// Ticks per period.
    pub ticks: usize,
    /// The feed-forward in force, per tick of the period (units of u).
    table: Vec<[f64; 2]>,
    /// The next table (applied at the next period's start), its version and how many
    /// periods it runs before its trials count.
    pending: Option<(Vec<[f64; 2]>, u64, usize)>,
    /// Periods the table in force still runs before its trials count.
    settling: usize,
    version: u64,
    /// Versions given so far.
    issued: u64,
    /// The period being run: its index, the version it started with, ticks seen.
    period: Option<(u64, u64, usize)>,
    /// This tick's phase (set before the tick).
    phase: usize,
    buffer: Vec<[f64; 2]>,
    /// The buffer the first finished period swaps with (later: the previous trial's).
    spare: Vec<[f64; 2]>,
    last: Option<Trial>,
}

impl PeriodicTrack {
    /// A periodic schedule of `ticks` per period, without feed-forward.
    pub fn new(ticks: usize) -> PeriodicTrack {
        PeriodicTrack {
            ticks,
            table: vec![[0.0; 2]; ticks],
            pending: None,
            settling: 0,
            version: 0,
            issued: 0,
            period: None,
            phase: 0,
            buffer: vec![[0.0; 2]; ticks],
            spare: vec![[0.0; 2]; ticks],
            last: None,
        }
    }

    /// Queue a table for the next period's start, its trials counted after `settle_periods`
    /// periods with it (the loop's transient from the change); returns its version. The caller
    /// checked its length and values.
    pub fn queue(&mut self, table: Vec<[f64; 2]>, settle_periods: usize) -> u64 {
        self.issued += 1;
        self.pending = Some((table, self.issued, settle_periods));
        self.issued
    }

    /// The feed-forward for tick `tick` since the schedule started (its phase is
    /// `tick mod ticks`); a new period takes the queued table.
    pub fn before_tick(&mut self, tick: u64) -> [f64; 2] {
        let n = self.ticks as u64;
        let phase = (tick % n) as usize;
        let period = tick / n;
        if phase == 0 {
            if let Some((t, v, settle)) = self.pending.take() {
                self.table = t;
                self.version = v;
                self.settling = settle;
            }
            self.period = if self.settling > 0 {
                self.settling -= 1;
                None
            } else {
                Some((period, self.version, 0))
            };
        }
        match &mut self.period {
            // a tick skipped (a paused schedule's clock stood still): not a whole trial
            Some((p, _, seen)) if *p != period || *seen != phase => self.period = None,
            _ => {}
        }
        self.phase = phase;
        self.table[phase]
    }

    /// Record this tick's error (rad); at the period's last tick a whole period becomes the
    /// last trial.
    pub fn after_tick(&mut self, error_rad: [f64; 2], time_s: f64) {
        let Some((period, version, seen)) = &mut self.period else {
            return;
        };
        self.buffer[self.phase] = error_rad;
        *seen += 1;
        if *seen == self.ticks {
            let (period, version) = (*period, *version);
            let mut done = match self.last.take() {
                Some(t) => t.error_rad,
                None => std::mem::take(&mut self.spare),
            };
            std::mem::swap(&mut done, &mut self.buffer);
            self.last = Some(Trial {
                period,
                version,
                error_rad: done,
                end_s: time_s,
            });
            self.period = None;
        }
    }

    /// The last finished trial.
    pub fn last_trial(&self) -> Option<&Trial> {
        self.last.as_ref()
    }

    /// The version in force and the latest given.
    pub fn versions(&self) -> (u64, u64) {
        (self.version, self.issued)
    }

    /// Ticks until the period being run ends (0: it ended with the last tick; before the
    /// first tick, the whole first period but its first tick).
    pub fn ticks_left(&self) -> usize {
        self.ticks - 1 - self.phase
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_takes_effect_at_the_next_period_and_a_trial_is_one_whole_period() {
        let mut p = PeriodicTrack::new(4);
        let mut seen = Vec::new();
        for tick in 0..16u64 {
            if tick == 5 {
                assert_eq!(p.queue(vec![[1.0, 2.0]; 4], 0), 1);
            }
            let ff = p.before_tick(tick);
            seen.push(ff[0]);
            p.after_tick([tick as f64, 0.0], tick as f64);
            if tick % 4 == 3 {
                let t = p.last_trial().expect("a trial").clone();
                assert_eq!(t.period, tick / 4);
                assert_eq!(t.error_rad[0][0], (tick - 3) as f64);
                assert_eq!(t.version, if tick >= 11 { 1 } else { 0 });
            }
        }
        // queued during period 1, in force from period 2 (tick 8)
        assert_eq!(&seen[..8], &[0.0; 8]);
        assert_eq!(&seen[8..], &[1.0; 8]);
    }

    #[test]
    fn a_settling_table_counts_only_after_its_settling_periods() {
        let mut p = PeriodicTrack::new(2);
        p.queue(vec![[1.0, 0.0]; 2], 2);
        let mut trials = Vec::new();
        for tick in 0..8u64 {
            p.before_tick(tick);
            p.after_tick([0.0; 2], tick as f64);
            if let Some(t) = p.last_trial() {
                trials.push((t.period, t.version));
            }
        }
        trials.dedup();
        assert_eq!(trials, vec![(2, 1), (3, 1)]);
    }

    #[test]
    fn a_period_joined_late_or_with_a_skipped_tick_is_not_a_trial() {
        let mut p = PeriodicTrack::new(4);
        for tick in 2..4u64 {
            p.before_tick(tick);
            p.after_tick([0.0; 2], 0.0);
        }
        assert!(p.last_trial().is_none(), "period 0 joined at its 3rd tick");
        for tick in [4u64, 5, 5, 6, 7] {
            p.before_tick(tick);
            p.after_tick([0.0; 2], 0.0);
        }
        assert!(
            p.last_trial().is_none(),
            "a tick repeated (the clock stood still)"
        );
        for tick in 8..12u64 {
            p.before_tick(tick);
            p.after_tick([0.0; 2], 0.0);
        }
        assert_eq!(p.last_trial().map(|t| t.period), Some(2));
    }
}
