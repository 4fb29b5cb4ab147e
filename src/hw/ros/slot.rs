//! The hand-over between ROS threads and the tick: a single-writer seqlock slot that never
//! blocks or allocates the reader.

use std::sync::atomic::{AtomicU64, Ordering};

/// A latest-value slot for `N` numbers: one writer, any number of readers, no locks (a
/// sequence lock: odd while writing; a reader retries until it saw an even, unchanged one).
pub struct Slot<const N: usize> {
    seq: AtomicU64,
    data: [AtomicU64; N],
}

impl<const N: usize> Default for Slot<N> {
    fn default() -> Self {
        Slot {
            seq: AtomicU64::new(0),
            data: std::array::from_fn(|_| AtomicU64::new(0)),
        }
    }
}

impl<const N: usize> Slot<N> {
    /// Publish a new value (single writer).
    pub fn write(&self, v: &[f64; N]) {
        let s = self.seq.load(Ordering::Relaxed);
        self.seq.store(s + 1, Ordering::Release);
        std::sync::atomic::fence(Ordering::Release);
        for (d, x) in self.data.iter().zip(v) {
            d.store(x.to_bits(), Ordering::Relaxed);
        }
        self.seq.store(s + 2, Ordering::Release);
    }

    /// The newest value and its version (0: never written).
    pub fn read(&self) -> ([f64; N], u64) {
        loop {
            let s1 = self.seq.load(Ordering::Acquire);
            if s1 % 2 == 1 {
                std::hint::spin_loop();
                continue;
            }
            let v: [f64; N] =
                std::array::from_fn(|i| f64::from_bits(self.data[i].load(Ordering::Relaxed)));
            std::sync::atomic::fence(Ordering::Acquire);
            if self.seq.load(Ordering::Relaxed) == s1 {
                return (v, s1 / 2);
            }
        }
    }
}

/// A pose slot: the newest and the previous sample, each `[stamp_unix_s, arrival_mono_s,
/// qw, qx, qy, qz]` (the tick pairs an agent's two bodies by capture stamp).
pub type PoseSlot = Slot<12>;
/// A currents slot: `[n, i_0 … i_15]`.
pub type CurrentsSlot = Slot<17>;
