//! The crate's random numbers, shared by the environment, the networks and the learners: one
//! generator (xoshiro256**, seeded through SplitMix64) and the two draws built on it (a uniform
//! float and a standard normal). Pure integer arithmetic plus `libm`, so the same seed gives the
//! same bits natively and in wasm. The environment adds numpy-shaped draws on top
//! (`env::rng::Draws`).

/// SplitMix64's increment (the golden ratio in 64 bits).
const SPLITMIX_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// One SplitMix64 output for the state `x` (the state is advanced by the increment first).
/// Also a good 64-bit mixer: seeds derived from a run seed and a counter go through it.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(SPLITMIX_GAMMA);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// 2⁻⁵³: a 53-bit integer times this is a double in [0, 1).
const TWO_POW_MINUS_53: f64 = 1.0 / (1u64 << 53) as f64;

/// xoshiro256** (Blackman and Vigna), its state filled from the seed by SplitMix64. Its state
/// serialises (checkpoints), as four integers.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let s = std::array::from_fn(|_| {
            let out = splitmix64(x);
            x = x.wrapping_add(SPLITMIX_GAMMA);
            out
        });
        Self { s }
    }

    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// A double in [0, 1): the top 53 bits of one draw.
    pub fn uniform01(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * TWO_POW_MINUS_53
    }

    /// One draw from N(0, 1) by Box–Muller, from two uniform draws (the pair's second normal is
    /// discarded, so each call is independent of call parity — simpler to reason about, and
    /// exploration noise is not the bottleneck).
    pub fn normal(&mut self) -> f64 {
        // u1 in (0, 1]: never 0, so its log is finite.
        let u1 = ((self.next_u64() >> 11) + 1) as f64 * TWO_POW_MINUS_53;
        let u2 = self.uniform01();
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(std::f64::consts::TAU * u2)
    }

    /// The generator's state, for checkpoints.
    pub fn state(&self) -> [u64; 4] {
        self.s
    }

    /// A generator continuing from a saved [`Rng::state`].
    pub fn from_state(s: [u64; 4]) -> Self {
        Self { s }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_seeding_is_splitmix64_and_the_stream_is_xoshiro256_starstar() {
        // Reference values: SplitMix64 from state 0 gives 0xe220a8397b1dcdaf first (Vigna's
        // splitmix64.c), and that is the generator's first state word.
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
        assert_eq!(Rng::new(0).state()[0], 0xe220_a839_7b1d_cdaf);
        let (mut a, mut b) = (Rng::new(7), Rng::new(7));
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        assert_ne!(Rng::new(1).next_u64(), Rng::new(2).next_u64());
        let mut c = Rng::from_state(a.state());
        assert_eq!(c.next_u64(), a.next_u64());
    }

    #[test]
    fn uniform_draws_lie_in_the_unit_interval_and_normals_have_unit_moments() {
        let mut rng = Rng::new(7);
        let n = 200_000;
        assert!((0..1000).map(|_| rng.uniform01()).all(|u| (0.0..1.0).contains(&u)));
        let xs: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01 && (var - 1.0).abs() < 0.01, "mean {mean}, var {var}");
    }
}
