//! Native-only speed-ups at the edge (the CLI installs them; the core stays portable).
//!
//! The MLP's one matrix kernel, [`gemm_acc_blocked`], is compiled here a second and third time
//! with AVX2 and AVX-512 enabled and chosen at run time by CPU detection. It is the same source,
//! and its sums have a fixed order with no fused multiply-add, so the wider builds give exactly
//! the portable build's bits (`tests/determinism.rs` checks a training run both ways).

use crate::nn::mlp::{gemm_acc_blocked, set_gemm_kernel};

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn gemm_avx2(m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    gemm_acc_blocked::<16>(m, k, n, a, b, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn gemm_avx512(m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    gemm_acc_blocked::<64>(m, k, n, a, b, c)
}

/// Installs the widest kernel this CPU supports; returns its name ("portable" if none).
/// `WALKER_LAB_KERNEL=portable` keeps the portable build (to measure the difference).
pub fn install_fastest_kernel() -> &'static str {
    if std::env::var("WALKER_LAB_KERNEL").is_ok_and(|v| v == "portable") {
        return "portable";
    }
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: only installed once the CPU is known to have AVX-512F.
            set_gemm_kernel(|m, k, n, a, b, c| unsafe { gemm_avx512(m, k, n, a, b, c) });
            return "avx512";
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: only installed once the CPU is known to have AVX2.
            set_gemm_kernel(|m, k, n, a, b, c| unsafe { gemm_avx2(m, k, n, a, b, c) });
            return "avx2";
        }
    }
    "portable"
}
