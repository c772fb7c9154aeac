//! Fresh run seeds from the operating system's entropy, for the edges only: the CLI's
//! `--seed random` and the page's `newSeed()`. The core never draws OS entropy: every run is
//! its seed, so a drawn seed is shown and recorded, and typing it back repeats the run.
//!
//! Seeds are drawn in [0, 2⁵³ − 1], the whole numbers a JS number holds exactly, so any drawn
//! seed can be typed into the page (its seed check stops at 2⁵³ − 1) and into the CLI, and
//! means the same run in both. `getrandom` picks the OS source natively and the browser's
//! `crypto.getRandomValues` in wasm (its `wasm_js` backend, Cargo.toml).

/// The largest seed drawn: 2⁵³ − 1 (JS's `Number.MAX_SAFE_INTEGER`).
pub const MAX_SEED: u64 = (1 << 53) - 1;

/// A seed drawn from the OS's entropy, uniform in [0, [`MAX_SEED`]]. An OS (or browser) source
/// that fails is an error naming it, never a panic.
pub fn draw() -> Result<u64, String> {
    let bits =
        getrandom::u64().map_err(|e| format!("could not draw a seed from the operating system's entropy: {e}"))?;
    Ok(seed_from_bits(bits))
}

/// 64 random bits → a seed in [0, [`MAX_SEED`]]: the top 53 bits, so every seed is equally
/// likely (no modulo bias).
pub fn seed_from_bits(bits: u64) -> u64 {
    bits >> 11
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_bits_map_onto_every_seed_from_0_to_2_pow_53_minus_1_evenly() {
        assert_eq!(seed_from_bits(0), 0);
        assert_eq!(seed_from_bits(u64::MAX), MAX_SEED);
        assert_eq!(MAX_SEED, 9_007_199_254_740_991);
        // Each seed takes exactly 2¹¹ bit patterns: the first and last of seed 1.
        assert_eq!(seed_from_bits(1 << 11), 1);
        assert_eq!(seed_from_bits((2 << 11) - 1), 1);
        assert_eq!(seed_from_bits((1 << 11) - 1), 0);
        for bits in [1u64 << 63, 0xDEAD_BEEF_CAFE_F00D, u64::MAX - 1, 12345] {
            let s = seed_from_bits(bits);
            assert!(s <= MAX_SEED);
            // A JS number holds it exactly: the page and the CLI mean the same seed.
            assert_eq!(s as f64 as u64, s);
        }
    }

    #[test]
    fn drawn_seeds_are_in_range_and_differ() {
        let seeds: Vec<u64> = (0..20).map(|_| draw().expect("the OS's entropy")).collect();
        assert!(seeds.iter().all(|&s| s <= MAX_SEED));
        assert!(seeds.iter().any(|&s| s != seeds[0]), "20 draws all equal: {seeds:?}");
    }
}
