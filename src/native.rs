//! Native-only speed-ups at the edge (the CLI installs them; the core stays portable).
//!
//! The network's hot loops (`walker_lab::nn::kernels`: the matrix product and the tanh layer)
//! are compiled here a second and third time with AVX2 and AVX-512 enabled and chosen at run
//! time by CPU detection. It is the same source, and its arithmetic has a fixed
//! order with no fused multiply-add, so the wider builds give exactly the portable build's bits
//! (`tests/determinism.rs` checks the kernel against a naive loop and a training run both ways).
//! The weight transpose of the backward pass is written here with AVX intrinsics: it only moves
//! data, so it cannot change a bit either.

use crate::nn::kernels::{gemm_blocked, set_kernels, ALayout, Kernels};
use crate::nn::math::tanh_slice;

mod pool;
pub use pool::Pool;

/// Installs a pool of `threads` threads (the caller's included) for the core's parallel steps
/// (`crate::par`), once per process; returns the pool's size (the first install's, if one was
/// already made).
pub fn install_threads(threads: usize) -> usize {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        crate::par::set_executor(Box::new(Pool::new(threads)));
    });
    crate::par::installed_threads()
}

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

/// `nn::kernels::transpose` in 8 × 8 blocks of AVX registers (a block of `a`'s rows is loaded,
/// shuffled and stored as a block of `out`'s rows), block columns outermost so that `out` is
/// written a few rows at a time; the edges go through the portable loop. 3× the portable
/// speed on 128 × 128 (`wl bench --only mlp`). Moves data only, so the bits are the same.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn transpose_avx2(a: &[f32], rows: usize, cols: usize, out: &mut [f32]) {
    use std::arch::x86_64::*;
    assert!(a.len() >= rows * cols && out.len() >= rows * cols, "transpose: operand too short");
    let (rows8, cols8) = (rows / 8 * 8, cols / 8 * 8);
    let (src, dst) = (a.as_ptr(), out.as_mut_ptr());
    for c0 in (0..cols8).step_by(8) {
        for r0 in (0..rows8).step_by(8) {
            // SAFETY: rows r0..r0 + 8 of `a` have columns c0..c0 + 8 (c0 + 8 ≤ cols, r0 + 8 ≤
            // rows, a.len() ≥ rows · cols), and rows c0..c0 + 8 of `out` have columns
            // r0..r0 + 8 likewise; loads and stores are unaligned.
            unsafe {
                let row = |i: usize| _mm256_loadu_ps(src.add((r0 + i) * cols + c0));
                let (x0, x1, x2, x3) = (row(0), row(1), row(2), row(3));
                let (x4, x5, x6, x7) = (row(4), row(5), row(6), row(7));
                let (t0, t1) = (_mm256_unpacklo_ps(x0, x1), _mm256_unpackhi_ps(x0, x1));
                let (t2, t3) = (_mm256_unpacklo_ps(x2, x3), _mm256_unpackhi_ps(x2, x3));
                let (t4, t5) = (_mm256_unpacklo_ps(x4, x5), _mm256_unpackhi_ps(x4, x5));
                let (t6, t7) = (_mm256_unpacklo_ps(x6, x7), _mm256_unpackhi_ps(x6, x7));
                let (u0, u1) = (_mm256_shuffle_ps::<0x44>(t0, t2), _mm256_shuffle_ps::<0xEE>(t0, t2));
                let (u2, u3) = (_mm256_shuffle_ps::<0x44>(t1, t3), _mm256_shuffle_ps::<0xEE>(t1, t3));
                let (u4, u5) = (_mm256_shuffle_ps::<0x44>(t4, t6), _mm256_shuffle_ps::<0xEE>(t4, t6));
                let (u6, u7) = (_mm256_shuffle_ps::<0x44>(t5, t7), _mm256_shuffle_ps::<0xEE>(t5, t7));
                let store = |c: usize, v: __m256| _mm256_storeu_ps(dst.add((c0 + c) * rows + r0), v);
                store(0, _mm256_permute2f128_ps::<0x20>(u0, u4));
                store(1, _mm256_permute2f128_ps::<0x20>(u1, u5));
                store(2, _mm256_permute2f128_ps::<0x20>(u2, u6));
                store(3, _mm256_permute2f128_ps::<0x20>(u3, u7));
                store(4, _mm256_permute2f128_ps::<0x31>(u0, u4));
                store(5, _mm256_permute2f128_ps::<0x31>(u1, u5));
                store(6, _mm256_permute2f128_ps::<0x31>(u2, u6));
                store(7, _mm256_permute2f128_ps::<0x31>(u3, u7));
            }
        }
    }
    // The right-hand columns and the bottom rows that do not fill a block.
    for r in 0..rows {
        for c in (if r < rows8 { cols8 } else { 0 })..cols {
            out[c * rows + r] = a[r * cols + c];
        }
    }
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
                transpose: |a, rows, cols, out| unsafe { transpose_avx2(a, rows, cols, out) },
            });
            return "avx512";
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: only installed once the CPU is known to have AVX2.
            set_kernels(Kernels {
                gemm: |layout, m, k, n, a, b, c| unsafe { gemm_avx2(layout, m, k, n, a, b, c) },
                tanh: |x, out| unsafe { tanh_avx2(x, out) },
                transpose: |a, rows, cols, out| unsafe { transpose_avx2(a, rows, cols, out) },
            });
            return "avx2";
        }
    }
    "portable"
}
