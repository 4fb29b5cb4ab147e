//! Streaming min/max decimation of a time series for plots: at most [`BUCKETS`] buckets,
//! each keeping its lowest and highest point, so a plot of any recording's length holds a
//! few thousand points per series and still shows every spike. Until `2 · BUCKETS` points
//! arrive nothing is dropped (short recordings plot exactly as before); then the points go
//! into equal-time buckets whose width doubles (neighbours merge) whenever the series
//! outgrows them. Non-finite values are not kept.

/// Buckets per series (about two per pixel of a 1600-pixel-wide figure).
pub const BUCKETS: usize = 2048;

#[derive(Clone, Copy, Debug)]
struct Bucket {
    lo: (f64, f64),
    hi: (f64, f64),
}

impl Bucket {
    fn of(p: (f64, f64)) -> Bucket {
        Bucket { lo: p, hi: p }
    }
    fn add(&mut self, p: (f64, f64)) {
        if p.1 < self.lo.1 {
            self.lo = p;
        }
        if p.1 > self.hi.1 {
            self.hi = p;
        }
    }
    fn merge(a: Option<Bucket>, b: Option<Bucket>) -> Option<Bucket> {
        match (a, b) {
            (Some(mut a), Some(b)) => {
                a.add(b.lo);
                a.add(b.hi);
                Some(a)
            }
            (a, None) => a,
            (None, b) => b,
        }
    }
}

/// A series being decimated.
#[derive(Clone, Debug, Default)]
pub struct Decimator {
    raw: Vec<(f64, f64)>,
    t0: f64,
    width_s: f64,
    buckets: Vec<Option<Bucket>>,
}

impl Decimator {
    /// Add a point (time in s, value).
    pub fn push(&mut self, t: f64, y: f64) {
        if !(t.is_finite() && y.is_finite()) {
            return;
        }
        if self.buckets.is_empty() {
            self.raw.push((t, y));
            if self.raw.len() >= 2 * BUCKETS {
                self.start_buckets();
            }
            return;
        }
        self.bucket(t, y);
    }

    fn start_buckets(&mut self) {
        let t0 = self.raw.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let t1 = self
            .raw
            .iter()
            .map(|p| p.0)
            .fold(f64::NEG_INFINITY, f64::max);
        self.t0 = t0;
        self.width_s = ((t1 - t0) / BUCKETS as f64).max(1e-9);
        self.buckets = vec![None; BUCKETS];
        for (t, y) in std::mem::take(&mut self.raw) {
            self.bucket(t, y);
        }
    }

    fn bucket(&mut self, t: f64, y: f64) {
        let mut k = ((t - self.t0) / self.width_s).max(0.0) as usize;
        while k >= BUCKETS {
            // twice as wide: neighbours merge, the upper half is free again
            let old = std::mem::replace(&mut self.buckets, vec![None; BUCKETS]);
            for i in 0..BUCKETS / 2 {
                self.buckets[i] = Bucket::merge(old[2 * i], old[2 * i + 1]);
            }
            self.width_s *= 2.0;
            k = ((t - self.t0) / self.width_s).max(0.0) as usize;
        }
        match &mut self.buckets[k] {
            Some(b) => b.add((t, y)),
            slot => *slot = Some(Bucket::of((t, y))),
        }
    }

    /// The kept points in time order.
    pub fn points(self) -> Vec<(f64, f64)> {
        if self.buckets.is_empty() {
            return self.raw;
        }
        let mut out = Vec::with_capacity(2 * BUCKETS);
        for b in self.buckets.into_iter().flatten() {
            let (a, c) = if b.lo.0 <= b.hi.0 {
                (b.lo, b.hi)
            } else {
                (b.hi, b.lo)
            };
            out.push(a);
            if c != a {
                out.push(c);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_series_are_kept_whole_and_long_ones_keep_their_extremes() {
        let mut d = Decimator::default();
        for i in 0..100 {
            d.push(i as f64, (i % 7) as f64);
        }
        d.push(100.0, f64::NAN);
        assert_eq!(d.points().len(), 100);
        // an hour at 200 Hz with one spike
        let mut d = Decimator::default();
        for i in 0..720_000 {
            let t = i as f64 * 0.005;
            let y = if i == 400_123 { 25.0 } else { (t * 0.7).sin() };
            d.push(t, y);
        }
        let p = d.points();
        assert!(p.len() <= 2 * BUCKETS, "{}", p.len());
        assert!(p
            .iter()
            .any(|&(t, y)| y == 25.0 && (t - 400_123.0 * 0.005).abs() < 1e-9));
        assert!(p.windows(2).all(|w| w[0].0 <= w[1].0), "time order");
        let lo = p.iter().map(|q| q.1).fold(f64::INFINITY, f64::min);
        assert!(lo < -0.9999, "{lo}");
        assert!(p.last().is_some_and(|q| q.0 > 3599.0));
    }
}
