//! What the examples share: the profiling workload.

/// Deterministic pseudo-random Bitmask gaits (letters held 5, 4, 5, 4...
/// updates) alternating with a periodic two-phase gait that stays up.
pub fn workload(runs: usize) -> Vec<Vec<u8>> {
    let mut state: u64 = 12345;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) as u32
    };
    (0..runs)
        .map(|r| {
            if r % 2 == 0 {
                (0..1350)
                    .map(|k| if (k / 6) % 2 == 0 { 9 } else { 6 })
                    .collect()
            } else {
                let len = 20 + (next() % 21) as usize;
                let letters: Vec<u8> = (0..len).map(|_| (next() % 16) as u8).collect();
                (0..1350).map(|k| letters[(2 * k / 9) % len]).collect()
            }
        })
        .collect()
}
