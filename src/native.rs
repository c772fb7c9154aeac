//! Native-only speed-ups at the edge (the CLI installs them; the core stays portable).
//!
//! The network's hot loops (`walker_lab::nn::kernels`: the matrix product and the tanh layer)
//! are compiled here a second and third time with AVX2 and AVX-512 enabled and chosen at run
//! time by CPU detection. It is the same source, and its arithmetic has a fixed
//! order with no fused multiply-add, so the wider builds give exactly the portable build's bits
//! (`tests/determinism.rs` checks the kernel against a naive loop and a training run both ways).

use crate::nn::kernels::{gemm_blocked, set_kernels, ALayout, Kernels};
use crate::nn::math::tanh_slice;

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn gemm_avx2(layout: ALayout, m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    gemm_blocked::<16>(layout, m, k, n, a, b, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn tanh_avx2(x: &[f32], out: &mut [f32]) {
    tanh_slice(x, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn gemm_avx512(layout: ALayout, m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    gemm_blocked::<64>(layout, m, k, n, a, b, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn tanh_avx512(x: &[f32], out: &mut [f32]) {
    tanh_slice(x, out)
}

/// Installs the widest kernels this CPU supports; returns their name ("portable" if none).
/// `WALKER_LAB_KERNEL=portable` keeps the portable builds (to measure the difference).
pub fn install_fastest_kernel() -> &'static str {
    if std::env::var("WALKER_LAB_KERNEL").is_ok_and(|v| v == "portable") {
        return "portable";
    }
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: only installed once the CPU is known to have AVX-512F.
            set_kernels(Kernels {
                gemm: |layout, m, k, n, a, b, c| unsafe { gemm_avx512(layout, m, k, n, a, b, c) },
                tanh: |x, out| unsafe { tanh_avx512(x, out) },
            });
            return "avx512";
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: only installed once the CPU is known to have AVX2.
            set_kernels(Kernels {
                gemm: |layout, m, k, n, a, b, c| unsafe { gemm_avx2(layout, m, k, n, a, b, c) },
                tanh: |x, out| unsafe { tanh_avx2(x, out) },
            });
            return "avx2";
        }
    }
    "portable"
}
