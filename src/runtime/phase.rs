//! Locking the real-time tick's phase to the motion capture's frames.
//!
//! The tick runs on a fixed grid `start + k·T`; frames arrive every T too, at some phase φ
//! of that grid. Read at the next deadline, a frame waits (T − φ) on average T/2, up to a
//! whole period: latency straight out of the controller's delay margin (the 2×3D
//! controller loses every run from 20 ms of total delay). The lab's own controller steps on
//! each Vicon frame. [`PhaseLock`] keeps the period and moves the grid instead: from the
//! arrival times of the last [`WINDOW`] frames (kernel receive stamps on UDP, the
//! subscriber's on ROS) it estimates a late quantile of their phase and slews the grid, at
//! most [`MAX_STEP_NS`] per tick, until each deadline falls `margin` after it — the tick
//! starts as the frame of its period has arrived.
//!
//! Phases are circular (a frame at 4.9 ms and one at 0.1 ms of a 5-ms grid are 0.2 ms
//! apart): they are unwrapped around their circular mean before the quantile is taken. A
//! frame that does not come adds no sample — the grid keeps its phase and the staleness
//! ladder judges the gap as without the lock; until [`MIN_SAMPLES`] frames are seen the
//! grid is not moved. Arrivals spread over more than half a period (no phase to lock to)
//! leave it alone too.
//!
//! Invariants: no allocation (a fixed ring); the grid moves at most `MAX_STEP_NS` per tick,
//! so a period stays within T ± 2 %.

/// Frames the phase estimate is taken over.
pub const WINDOW: usize = 64;
/// Frames seen before the grid is moved.
pub const MIN_SAMPLES: usize = 16;
/// Largest move of the grid per tick (ns): 100 µs, 2 % of a 200-Hz period.
pub const MAX_STEP_NS: i64 = 100_000;
/// The quantile of the arrival phases the deadline follows: high, so that a tick rarely
/// misses its frame by a period (at 0.9 the ROS path had a p99 of 9 ms).
const QUANTILE: f64 = 0.98;

/// The phase lock of one real-time loop.
#[derive(Clone, Debug)]
pub struct PhaseLock {
    period_ns: i64,
    margin_ns: i64,
    ring: [i64; WINDOW],
    n: usize,
    head: usize,
    last_arrival_ns: u64,
    /// The shift still to apply (ns, of the grid; positive: later deadlines).
    pending_ns: i64,
    /// Total shift applied (ns), for the report.
    pub shifted_ns: i64,
}

impl PhaseLock {
    /// A lock for a grid of `period_s`, deadlines `margin_s` after the frames' late quantile.
    pub fn new(period_s: f64, margin_s: f64) -> PhaseLock {
        PhaseLock {
            period_ns: (period_s * 1e9).round().max(1.0) as i64,
            margin_ns: (margin_s * 1e9).round() as i64,
            ring: [0; WINDOW],
            n: 0,
            head: 0,
            last_arrival_ns: 0,
            pending_ns: 0,
            shifted_ns: 0,
        }
    }

    /// A frame arrived at `arrival_ns` (CLOCK_MONOTONIC) on the grid whose deadlines are at
    /// `grid_ns + k·T`; the same arrival twice counts once.
    pub fn observe(&mut self, arrival_ns: u64, grid_ns: u64) {
        if arrival_ns == self.last_arrival_ns || arrival_ns == 0 {
            return;
        }
        self.last_arrival_ns = arrival_ns;
        let phase = (arrival_ns as i64 - grid_ns as i64).rem_euclid(self.period_ns);
        self.ring[self.head] = phase;
        self.head = (self.head + 1) % WINDOW;
        self.n = (self.n + 1).min(WINDOW);
        if self.n >= MIN_SAMPLES {
            self.pending_ns = self.target_shift_ns().unwrap_or(0);
        }
    }

    /// Where the deadlines should move (ns, wrapped into (−T/2, T/2]): from phase 0 of the
    /// grid to the frames' late quantile + margin. `None` without a phase to lock to.
    fn target_shift_ns(&self) -> Option<i64> {
        let t = self.period_ns as f64;
        let v = &self.ring[..self.n];
        let (s, c) = v.iter().fold((0.0, 0.0), |(s, c), &p| {
            let a = std::f64::consts::TAU * p as f64 / t;
            (s + a.sin(), c + a.cos())
        });
        let n = self.n as f64;
        // concentration: arrivals spread over the whole period have none
        if (s * s + c * c).sqrt() / n < 0.5 {
            return None;
        }
        let centre = s.atan2(c).rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * t;
        let mut unwrapped = [0.0f64; WINDOW];
        for (u, &p) in unwrapped.iter_mut().zip(v) {
            let mut d = p as f64 - centre;
            d -= t * (d / t).round();
            *u = centre + d;
        }
        let u = &mut unwrapped[..self.n];
        u.sort_by(f64::total_cmp);
        let late = u[((QUANTILE * (self.n - 1) as f64).round() as usize).min(self.n - 1)];
        let want = (late + self.margin_ns as f64).rem_euclid(t);
        let shift = if want > t / 2.0 { want - t } else { want };
        Some(shift.round() as i64)
    }

    /// This tick's move of the grid (ns; bounded by [`MAX_STEP_NS`]). The caller shifts its
    /// deadlines by it; the arrivals' phases are taken on the moved grid from then on.
    pub fn step_ns(&mut self) -> i64 {
        let step = self.pending_ns.clamp(-MAX_STEP_NS, MAX_STEP_NS);
        if step != 0 {
            self.pending_ns -= step;
            self.shifted_ns += step;
            // the samples were taken on the old grid: on the new one they are `step` earlier
            for p in self.ring[..self.n].iter_mut() {
                *p = (*p - step).rem_euclid(self.period_ns);
            }
        }
        step
    }

    /// Whether the deadlines follow the frames (enough samples, a phase to lock to, the
    /// remaining error under a tenth of a period).
    pub fn locked(&self) -> bool {
        self.n >= MIN_SAMPLES
            && self
                .target_shift_ns()
                .is_some_and(|s| s.abs() < self.period_ns / 10)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Frames every 5 ms at phase `phase_ns` of a grid starting at `grid0`, with ±`jit` ns:
    /// the loop ticks on its grid, observes, shifts; returns the final grid start and lock.
    fn converge(phase_ns: i64, jit: i64, ticks: usize) -> (i64, PhaseLock) {
        let t = 5_000_000i64;
        let mut lock = PhaseLock::new(0.005, 0.0003);
        let mut grid = 1_000_000_000i64;
        let mut seed = 1u64;
        for k in 0..ticks as i64 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let j = ((seed >> 33) as i64 % (2 * jit + 1)) - jit;
            let arrival = 1_000_000_000 + k * t + phase_ns + j;
            lock.observe(arrival as u64, grid as u64);
            grid += lock.step_ns();
        }
        (grid, lock)
    }

    #[test]
    fn the_deadlines_move_to_just_after_the_frames_and_stay() {
        for phase in [500_000i64, 2_500_000, 4_900_000] {
            let (grid, lock) = converge(phase, 100_000, 2000);
            // deadline phase relative to the frames: margin after their 98 % quantile
            let d = (grid - 1_000_000_000 - phase).rem_euclid(5_000_000);
            assert!(
                (300_000..=500_000).contains(&d),
                "phase {phase}: deadline {d} ns after the frames"
            );
            assert!(lock.locked(), "phase {phase}");
        }
    }

    #[test]
    fn each_move_is_bounded_and_scattered_frames_leave_the_grid_alone() {
        let mut lock = PhaseLock::new(0.005, 0.0003);
        for k in 0..64u64 {
            lock.observe(1_000_000 + k * 5_000_000 + 2_500_000, 0);
            assert!(lock.step_ns().abs() <= MAX_STEP_NS);
        }
        // arrivals uniformly spread over the period: nothing to lock to
        let mut lock = PhaseLock::new(0.005, 0.0003);
        for k in 0..64u64 {
            lock.observe(1 + k * 5_000_000 + (k * 1_234_567) % 5_000_000, 0);
        }
        assert_eq!(lock.step_ns(), 0);
        assert!(!lock.locked());
    }
}
