//! Helpers for the crate's unit tests only (compiled with `cfg(test)`).

/// A seeded stream of uniform numbers in [−1, 1) (Knuth's 64-bit LCG, top 53 bits):
/// reproducible random inputs for property tests, without a dependency.
pub(crate) fn uniform_pm1(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
