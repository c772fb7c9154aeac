//! Deterministic maths for the network: `exp` and `tanh` built from `+ − × ÷` and bit
//! operations only, so the native and wasm builds give the same bits (no call into a platform
//! maths library), and so that a loop over them vectorises. Random draws for initialisation and
//! exploration come from `crate::random`.

const LOG2_E: f32 = std::f32::consts::LOG2_E;
/// ln 2 split in two (Cody–Waite): `LN2_HI` has trailing zero bits, so `k · LN2_HI` is exact.
const LN2_HI: f32 = 0.693_145_75;
const LN2_LO: f32 = 1.428_606_8e-6;
/// 1.5 · 2²³: adding and subtracting it rounds an f32 of magnitude < 2²² to the nearest integer.
const ROUND_MAGIC: f32 = 12_582_912.0;

/// e^x to within about 2 ulp for x in [−87, 88]; saturates outside (0 below, 2¹²⁷·e^0.7 above).
#[inline]
pub fn exp(x: f32) -> f32 {
    let x = x.clamp(-87.0, 88.0);
    // x = k·ln2 + r with |r| ≤ ln2 / 2.
    let k = (x * LOG2_E + ROUND_MAGIC) - ROUND_MAGIC;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // e^r by its Taylor series to r⁷/7! (error < 2e-8 for |r| ≤ 0.347), in Horner form.
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0)))))));
    // 2^k by building the exponent bits; k ∈ [−126, 127] after the clamp. k + 127 + 2²³ is an
    // f32 whose low mantissa bits are the integer k + 127: no float-to-int conversion, which
    // keeps a loop over `exp` vectorised on every target (SSE2 has no packed one that saturates).
    let biased = (k + (127.0 + 8_388_608.0)).to_bits() & 0x7f_ffff;
    p * f32::from_bits(biased << 23)
}

/// tanh x = 1 − 2 / (e^{2|x|} + 1), with the sign of x; exactly ±1 beyond |x| = 9.
/// Absolute error ≤ 1.2e-7 (relative error grows only for |x| < 1e-3, where tanh x ≈ x).
#[inline]
pub fn tanh(x: f32) -> f32 {
    // A compare and select, not `f32::min`: the same value for every input (NaN included: 9
    // either way), but wasm has no instruction for `min`'s NaN rule, so `min` there is a call
    // to libm's fminf, which kept this loop from vectorising (17% of wasm PPO's time went here).
    let a = x.abs();
    let a = if a < 9.0 { a } else { 9.0 };
    let t = 1.0 - 2.0 / (exp(2.0 * a) + 1.0);
    // tanh 9 = 1 − 3e-8, which is 1 in f32; make it exact rather than leave it to rounding.
    let t = if a >= 9.0 { 1.0 } else { t };
    t.copysign(x)
}

/// `out[i] = tanh(x[i])`: the loop the network's tanh layers run, written to vectorise (an
/// edge may compile it for wider vectors; it is the same arithmetic, so the same bits).
#[inline(always)]
pub fn tanh_slice(x: &[f32], out: &mut [f32]) {
    assert_eq!(x.len(), out.len(), "tanh_slice: lengths differ");
    for (o, &v) in out.iter_mut().zip(x) {
        *o = tanh(v);
    }
}

/// `x`, or 0 if it is subnormal (|x| < f32::MIN_POSITIVE, sign dropped). x86 cores without
/// flush-to-zero take a microcode assist on every subnormal operand (20× slower updates on an
/// Intel host once a PPO run's gradients reach them, `docs/LEARNING.md`). Flushing in plain
/// Rust, not with the CPU's FTZ mode, keeps native and wasm on the same bits. NaN passes.
#[inline]
pub fn flush(x: f32) -> f32 {
    // Branch-free (it vectorises): keep the bits where the exponent field is not all zeros.
    let bits = x.to_bits();
    let keep = ((bits & 0x7f80_0000 != 0) as u32).wrapping_neg();
    f32::from_bits(bits & keep)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_matches_f64_exp_to_a_few_ulp() {
        let mut worst = 0.0f64;
        for i in -8700..=8800 {
            let x = i as f32 * 0.01;
            let want = (x as f64).exp();
            let got = exp(x) as f64;
            worst = worst.max(((got - want) / want).abs());
        }
        assert!(worst < 4.0 * f32::EPSILON as f64, "worst relative error {worst:e}");
    }

    #[test]
    fn tanh_clamps_as_f32_min_did_for_every_kind_of_input() {
        // The form before the select, with `f32::min`: the same bits on every input.
        let with_min = |x: f32| {
            let a = x.abs().min(9.0);
            let t = 1.0 - 2.0 / (exp(2.0 * a) + 1.0);
            let t = if a >= 9.0 { 1.0 } else { t };
            t.copysign(x)
        };
        let specials = [f32::NAN, -f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 9.0, -9.0, 8.999_999, 0.0, -0.0];
        let more = [1e-40, -1e-40, f32::MIN_POSITIVE, 1e30, -1e30, 0.5, -3.25];
        for x in specials.into_iter().chain(more).chain((-2000..=2000).map(|i| i as f32 * 0.0051)) {
            assert_eq!(tanh(x).to_bits(), with_min(x).to_bits(), "tanh({x})");
        }
    }

    #[test]
    fn tanh_matches_f64_tanh() {
        let mut worst = 0.0f64;
        for i in -2000..=2000 {
            let x = i as f32 * 0.005;
            worst = worst.max((tanh(x) as f64 - (x as f64).tanh()).abs());
        }
        assert!(worst < 2.5e-7, "worst absolute error {worst:e}");
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(20.0), 1.0);
        assert_eq!(tanh(-20.0), -1.0);
    }

    #[test]
    fn flush_zeroes_subnormals_only() {
        let tiny = f32::MIN_POSITIVE / 2.0;
        assert!(tiny != 0.0 && !tiny.is_normal());
        assert_eq!(super::flush(tiny).to_bits(), 0);
        assert_eq!(super::flush(-tiny).to_bits(), 0);
        assert_eq!(super::flush(f32::MIN_POSITIVE), f32::MIN_POSITIVE);
        assert_eq!(super::flush(-1.5), -1.5);
        assert!(super::flush(f32::NAN).is_nan());
        assert_eq!(super::flush(f32::INFINITY), f32::INFINITY);
        assert_eq!(super::flush(0.0).to_bits(), 0);
    }
}
