//! The network's matrix product written with wasm SIMD128 intrinsics, installed by the wasm edge
//! in place of the portable build (`nn::kernels::set_kernels`; the core stays plain Rust).
//!
//! It computes exactly [`gemm_blocked`]'s sums: every element is `c + Σ_kk a[i][kk] · b[kk][j]`
//! in increasing `kk`, each product rounded and then added (`f32x4_mul`, then `f32x4_add`; no
//! fused or relaxed instruction), so it gives the portable build's bits, which are the native
//! builds' bits (`tests/wasm.rs` checks it against the naive loop and the golden training
//! checksums). What differs is only how the sums are laid out in registers:
//!
//! - panels of 8 columns, blocks of 4 rows (or 1, for the rows left over and for acting on one
//!   observation): 8 vector accumulators, two loads of `b` and four splats of `a` per `kk`;
//! - a last panel of 4 columns (the policy's 4 means) likewise, one vector per row;
//! - columns left over (the critic's 1 value), and a row-major `a`, four rows at a time: a 4 × 4
//!   tile of `a` is transposed in registers so that each `kk` adds a vector over rows times one
//!   value of `b` — the portable build does these one row and one column at a time.
//!
//! `scripts/bench_wasm.mjs --gemm` times it against the portable build on the products of a
//! PPO minibatch.

#[cfg(not(target_feature = "simd128"))]
compile_error!("the wasm build needs SIMD128: .cargo/config.toml enables it (-C target-feature=+simd128)");

use core::arch::wasm32::*;

use crate::nn::kernels::{gemm_blocked, set_kernels, transpose, ALayout, Kernels};
use crate::nn::math::tanh_slice;

/// Installs the SIMD128 product for the rest of the instance (the first call; later ones do
/// nothing). The tanh layer and the transpose stay the portable builds, which the compiler
/// already vectorises with SIMD128.
pub fn install() {
    set_kernels(Kernels { gemm, tanh: tanh_slice, transpose });
}

/// Keeps the portable builds for the rest of the instance, if called before anything installed
/// the SIMD128 product (`scripts/bench_wasm.mjs --portable-kernel`, to measure the difference;
/// the native CLI's `WALKER_LAB_KERNEL=portable`). Returns whether it took effect.
pub fn keep_portable() -> bool {
    set_kernels(Kernels { gemm: portable, tanh: tanh_slice, transpose })
}

/// The portable product, for the benchmark's side-by-side figure.
pub fn portable(layout: ALayout, m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    gemm_blocked::<8>(layout, m, k, n, a, b, c)
}

/// `c += op(a) · b` (see [`gemm_blocked`] for the operands); same bits as the portable build.
pub fn gemm(layout: ALayout, m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    assert!(b.len() >= k * n && c.len() >= m * n, "gemm: operand too short");
    // Where a[i][kk] is: a[i · ri + kk · rk].
    let (ri, rk) = match layout {
        ALayout::RowMajor => {
            assert!(a.len() >= m * k, "gemm: operand too short");
            (k, 1)
        }
        ALayout::Transposed { stride } => {
            assert!(stride >= m && (k == 0 || a.len() >= (k - 1) * stride + m), "gemm: operand too short");
            (1, stride)
        }
    };
    let op = Operands { k, n, ri, rk, a: a.as_ptr(), b: b.as_ptr(), c: c.as_mut_ptr() };
    let m4 = m / 4 * 4;
    let mut j0 = 0;
    // SAFETY (every call below): the asserts above bound every index the blocks touch: rows
    // i < m, columns j < n, kk < k, so a[i · ri + kk · rk] < a.len(), b[kk · n + j] < b.len()
    // and c[i · n + j] < c.len(); loads and stores are unaligned.
    unsafe {
        while j0 + 8 <= n {
            for i0 in (0..m4).step_by(4) {
                op.block_8::<4>(i0, j0);
            }
            for i in m4..m {
                op.block_8::<1>(i, j0);
            }
            j0 += 8;
        }
        if j0 + 4 <= n {
            for i0 in (0..m4).step_by(4) {
                op.block_4::<4>(i0, j0);
            }
            for i in m4..m {
                op.block_4::<1>(i, j0);
            }
            j0 += 4;
        }
        for j in j0..n {
            for i0 in (0..m4).step_by(4) {
                if ri == 1 {
                    op.column_4_contiguous(i0, j);
                } else {
                    op.column_4_rows(i0, j);
                }
            }
            for i in m4..m {
                op.element(i, j);
            }
        }
    }
}

/// The three matrices as raw pointers, with `a`'s strides.
struct Operands {
    k: usize,
    n: usize,
    /// a's stride between rows i and between kk.
    ri: usize,
    rk: usize,
    a: *const f32,
    b: *const f32,
    c: *mut f32,
}

impl Operands {
    #[inline(always)]
    unsafe fn a(&self, i: usize, kk: usize) -> f32 {
        *self.a.add(i * self.ri + kk * self.rk)
    }

    #[inline(always)]
    unsafe fn b4(&self, kk: usize, j: usize) -> v128 {
        v128_load(self.b.add(kk * self.n + j) as *const v128)
    }

    #[inline(always)]
    unsafe fn c4(&self, i: usize, j: usize) -> *mut v128 {
        self.c.add(i * self.n + j) as *mut v128
    }

    /// Rows i0..i0 + R, columns j0..j0 + 8.
    #[inline(always)]
    unsafe fn block_8<const R: usize>(&self, i0: usize, j0: usize) {
        let mut acc = [[f32x4_splat(0.0); 2]; R];
        for (r, row) in acc.iter_mut().enumerate() {
            row[0] = v128_load(self.c4(i0 + r, j0));
            row[1] = v128_load(self.c4(i0 + r, j0 + 4));
        }
        for kk in 0..self.k {
            let (b0, b1) = (self.b4(kk, j0), self.b4(kk, j0 + 4));
            for (r, row) in acc.iter_mut().enumerate() {
                let av = f32x4_splat(self.a(i0 + r, kk));
                row[0] = f32x4_add(row[0], f32x4_mul(av, b0));
                row[1] = f32x4_add(row[1], f32x4_mul(av, b1));
            }
        }
        for (r, row) in acc.iter().enumerate() {
            v128_store(self.c4(i0 + r, j0), row[0]);
            v128_store(self.c4(i0 + r, j0 + 4), row[1]);
        }
    }

    /// Rows i0..i0 + R, columns j0..j0 + 4.
    #[inline(always)]
    unsafe fn block_4<const R: usize>(&self, i0: usize, j0: usize) {
        let mut acc = [f32x4_splat(0.0); R];
        for (r, v) in acc.iter_mut().enumerate() {
            *v = v128_load(self.c4(i0 + r, j0));
        }
        for kk in 0..self.k {
            let bv = self.b4(kk, j0);
            for (r, v) in acc.iter_mut().enumerate() {
                *v = f32x4_add(*v, f32x4_mul(f32x4_splat(self.a(i0 + r, kk)), bv));
            }
        }
        for (r, v) in acc.iter().enumerate() {
            v128_store(self.c4(i0 + r, j0), *v);
        }
    }

    /// Column j of rows i0..i0 + 4 where those rows' values of `a` are contiguous for each kk
    /// (`a` stored transposed): a vector over rows times b[kk][j].
    #[inline(always)]
    unsafe fn column_4_contiguous(&self, i0: usize, j: usize) {
        let mut acc = self.column_in(i0, j);
        for kk in 0..self.k {
            let av = v128_load(self.a.add(i0 + kk * self.rk) as *const v128);
            acc = f32x4_add(acc, f32x4_mul(av, f32x4_splat(*self.b.add(kk * self.n + j))));
        }
        self.column_out(i0, j, acc);
    }

    /// Column j of rows i0..i0 + 4 of a row-major `a`: four kk at a time, the 4 × 4 tile
    /// a[i0..i0 + 4][kk..kk + 4] is loaded by rows and transposed, so each kk is again a vector
    /// over rows; the kk left over go one at a time.
    #[inline(always)]
    unsafe fn column_4_rows(&self, i0: usize, j: usize) {
        let mut acc = self.column_in(i0, j);
        let b = |kk: usize| f32x4_splat(*self.b.add(kk * self.n + j));
        let row = |r: usize, kk: usize| v128_load(self.a.add((i0 + r) * self.ri + kk) as *const v128);
        let k4 = self.k / 4 * 4;
        for kk in (0..k4).step_by(4) {
            let (r0, r1, r2, r3) = (row(0, kk), row(1, kk), row(2, kk), row(3, kk));
            // [r0[0] r1[0] r0[1] r1[1]], [r0[2] r1[2] r0[3] r1[3]], likewise r2 and r3.
            let lo01 = i32x4_shuffle::<0, 4, 1, 5>(r0, r1);
            let hi01 = i32x4_shuffle::<2, 6, 3, 7>(r0, r1);
            let lo23 = i32x4_shuffle::<0, 4, 1, 5>(r2, r3);
            let hi23 = i32x4_shuffle::<2, 6, 3, 7>(r2, r3);
            let cols = [
                i64x2_shuffle::<0, 2>(lo01, lo23),
                i64x2_shuffle::<1, 3>(lo01, lo23),
                i64x2_shuffle::<0, 2>(hi01, hi23),
                i64x2_shuffle::<1, 3>(hi01, hi23),
            ];
            for (d, col) in cols.into_iter().enumerate() {
                acc = f32x4_add(acc, f32x4_mul(col, b(kk + d)));
            }
        }
        for kk in k4..self.k {
            let col = f32x4(self.a(i0, kk), self.a(i0 + 1, kk), self.a(i0 + 2, kk), self.a(i0 + 3, kk));
            acc = f32x4_add(acc, f32x4_mul(col, b(kk)));
        }
        self.column_out(i0, j, acc);
    }

    #[inline(always)]
    unsafe fn column_in(&self, i0: usize, j: usize) -> v128 {
        let c = |r: usize| *self.c.add((i0 + r) * self.n + j);
        f32x4(c(0), c(1), c(2), c(3))
    }

    #[inline(always)]
    unsafe fn column_out(&self, i0: usize, j: usize, v: v128) {
        *self.c.add(i0 * self.n + j) = f32x4_extract_lane::<0>(v);
        *self.c.add((i0 + 1) * self.n + j) = f32x4_extract_lane::<1>(v);
        *self.c.add((i0 + 2) * self.n + j) = f32x4_extract_lane::<2>(v);
        *self.c.add((i0 + 3) * self.n + j) = f32x4_extract_lane::<3>(v);
    }

    /// The element at row i, column j (a row below a block of 4, in a column left over).
    #[inline(always)]
    unsafe fn element(&self, i: usize, j: usize) {
        let mut s = *self.c.add(i * self.n + j);
        for kk in 0..self.k {
            s += self.a(i, kk) * *self.b.add(kk * self.n + j);
        }
        *self.c.add(i * self.n + j) = s;
    }
}
