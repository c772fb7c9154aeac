//! The loops where training spends its arithmetic, each written once as plain Rust with a
//! fixed order of operations: the matrix product ([`gemm_blocked`]) and the tanh layer
//! ([`math::tanh_slice`]). (Adam's update is bound by its divisions and square roots, which
//! wider vectors do not speed up; it stays a plain loop in `adam.rs`.)
//!
//! The core calls them through [`kernels`]: the portable builds, unless an edge installed builds
//! of the same source for wider vectors ([`set_kernels`]; `walker_lab::native` does it for AVX2
//! and AVX-512). No fused multiply-add anywhere, so every build gives the same bits.
//!
//! Where an edge installed threads (`crate::par`), [`gemm_acc`], [`gemm_acc_at`] and [`tanh`]
//! split their output by rows over them. Each element is still computed whole, by one thread,
//! with the same sum, so the split changes no bit.

use super::math;
use crate::par;

/// Below this many multiply-adds a product runs on one thread: splitting it would cost more in
/// handing work over than it saves (`wl bench --only mlp` on 2 cores).
const MIN_PARALLEL_MACS: usize = 96 * 1024;
/// Below this many values a tanh layer runs on one thread.
const MIN_PARALLEL_TANH: usize = 4096;

/// The products a minibatch of 64 makes in the study's PPO networks (24→128→128→4 actor, →1
/// critic), and acting on one observation: what `wl bench --only mlp` and the wasm build's
/// `benchGemm` (`scripts/bench_wasm.mjs --gemm`) time, so the two print the same rows. Each is
/// (what, `a` stored transposed, m, k, n).
pub const BENCH_SHAPES: [(&str, bool, usize, usize, usize); 8] = [
    ("forward 24→128", false, 64, 24, 128),
    ("forward 128→128", false, 64, 128, 128),
    ("forward 128→4 (policy mean)", false, 64, 128, 4),
    ("forward 128→1 (value)", false, 64, 128, 1),
    ("weight gradient 128×128 (xᵀ·dy)", true, 128, 64, 128),
    ("weight gradient 128×4", true, 128, 64, 4),
    ("input gradient 128←128", false, 64, 128, 128),
    ("acting, batch 1, 128→128", false, 1, 128, 128),
];

/// How the kernel reads `a`: row-major m × k ([`gemm_acc`]), or stored transposed, k rows of
/// `stride` ≥ m values of which the first m are used ([`gemm_acc_at`], for the weight gradient
/// `xᵀ · dy` without transposing `x`; a stride above m lets a thread take a block of rows).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ALayout {
    RowMajor,
    Transposed { stride: usize },
}

/// A matrix kernel `c += op(a) · b` (layout, m, k, n, a, b, c); see [`gemm_blocked`]. `c` is
/// m × n row-major, `b` k × n.
pub type GemmKernel = fn(ALayout, usize, usize, usize, &[f32], &[f32], &mut [f32]);

/// `out = transpose(a)` for row-major `a` (rows, cols); see [`transpose`].
pub type TransposeKernel = fn(&[f32], usize, usize, &mut [f32]);

/// One build of each hot loop. Each must compute exactly what the portable function it names
/// computes, bit for bit.
#[derive(Clone, Copy)]
pub struct Kernels {
    /// [`gemm_blocked`].
    pub gemm: GemmKernel,
    /// [`math::tanh_slice`].
    pub tanh: fn(&[f32], &mut [f32]),
    /// [`transpose`] (a data move, so any build gives the same bits).
    pub transpose: TransposeKernel,
}

/// The portable builds: 8-wide blocks, which the baseline target (SSE2, wasm SIMD128)
/// vectorises four lanes at a time.
const PORTABLE: Kernels = Kernels {
    gemm: |layout, m, k, n, a, b, c| gemm_blocked::<8>(layout, m, k, n, a, b, c),
    tanh: math::tanh_slice,
    transpose,
};

/// The kernels in use: the portable builds unless an edge installed builds of the same code for
/// wider vectors (`walker_lab::native::install_fastest_kernel`).
static KERNELS: std::sync::OnceLock<Kernels> = std::sync::OnceLock::new();

/// Installs `kernels` for the rest of the process (once; later calls are ignored and return
/// false).
pub fn set_kernels(kernels: Kernels) -> bool {
    KERNELS.set(kernels).is_ok()
}

/// The kernels in use.
pub fn kernels() -> Kernels {
    KERNELS.get().copied().unwrap_or(PORTABLE)
}

/// `c += a · b` for row-major `a` (m × k), `b` (k × n), `c` (m × n), with the installed kernel.
pub fn gemm_acc(m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    gemm_rows(false, m, k, n, a, b, c)
}

/// `c += aᵀ · b` where `a` is stored k × m (row-major), with the installed kernel: the same sums
/// as `gemm_acc` on the transposed matrix.
pub fn gemm_acc_at(m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    gemm_rows(true, m, k, n, a, b, c)
}

/// The installed kernel on blocks of c's rows, one per thread (`crate::par`); row blocks are
/// multiples of 8 rows, so each keeps the kernel's full register blocks (4 and 8 rows high).
fn gemm_rows(at: bool, m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    let gemm = kernels().gemm;
    let layout = if at { ALayout::Transposed { stride: m } } else { ALayout::RowMajor };
    let cuts = par::row_blocks(m, m * k * n, MIN_PARALLEL_MACS, 8);
    if cuts.len() <= 2 {
        return gemm(layout, m, k, n, a, b, c);
    }
    assert!(a.len() >= m * k && c.len() >= m * n, "gemm: operand too short");
    let mut blocks = Vec::with_capacity(cuts.len() - 1);
    let mut rest = &mut c[..m * n];
    for w in cuts.windows(2) {
        let (block, tail) = rest.split_at_mut((w[1] - w[0]) * n);
        blocks.push((w[0], w[1], block));
        rest = tail;
    }
    par::map_mut(&mut blocks, |_, (r0, r1, block)| {
        let a_block = if at { &a[*r0..] } else { &a[*r0 * k..*r1 * k] };
        gemm(layout, *r1 - *r0, k, n, a_block, b, block)
    });
}

/// `out[i] = tanh(x[i])` with the installed kernel, in slices over the threads (`crate::par`).
pub fn tanh(x: &[f32], out: &mut [f32]) {
    let kernel = kernels().tanh;
    assert_eq!(x.len(), out.len(), "tanh: lengths differ");
    let cuts = par::row_blocks(x.len(), x.len(), MIN_PARALLEL_TANH, 64);
    if cuts.len() <= 2 {
        return kernel(x, out);
    }
    let mut parts: Vec<(&[f32], &mut [f32])> = Vec::with_capacity(cuts.len() - 1);
    let mut rest = &mut out[..];
    for w in cuts.windows(2) {
        let (part, tail) = rest.split_at_mut(w[1] - w[0]);
        parts.push((&x[w[0]..w[1]], part));
        rest = tail;
    }
    par::map_mut(&mut parts, |_, (x, out)| kernel(x, out));
}

/// `out = transpose(a)` (row-major `a`, rows × cols; `out` cols × rows), with the installed
/// kernel.
pub fn transpose_into(a: &[f32], rows: usize, cols: usize, out: &mut [f32]) {
    (kernels().transpose)(a, rows, cols, out)
}

/// `out = transpose(a)` for row-major `a` (rows × cols), in 32 × 32 tiles written a column of
/// `a` at a time (a plain double loop is 4× slower on 128 × 128: its stores stride by a power
/// of two and keep evicting each other). The backward pass transposes each hidden layer's
/// weights once per minibatch, for `dy · Wᵀ`.
pub fn transpose(a: &[f32], rows: usize, cols: usize, out: &mut [f32]) {
    const T: usize = 32;
    assert!(a.len() >= rows * cols && out.len() >= rows * cols, "transpose: operand too short");
    for r0 in (0..rows).step_by(T) {
        let r1 = (r0 + T).min(rows);
        for c0 in (0..cols).step_by(T) {
            for c in c0..(c0 + T).min(cols) {
                for (r, o) in (r0..r1).zip(&mut out[c * rows + r0..c * rows + r1]) {
                    *o = a[r * cols + c];
                }
            }
        }
    }
}

/// `c += op(a) · b`, one register block at a time.
///
/// Every element is `c + Σ_kk a[i][kk] · b[kk][j]` summed in increasing `kk`, whatever the block
/// shape, the layout of `a` or the vector width NR, so the result depends on none of them nor on
/// the platform (Rust never fuses a multiply and an add). An edge may therefore compile this same
/// body for wider vectors (NR = 64 with AVX-512) and get the same bits.
///
/// Columns go in panels: NR wide while that many are left, then 16, 8, 4 and 1. Each panel's
/// block of rows is as tall as keeps its accumulators in registers (4 rows of NR; 16 rows of a
/// narrow output such as a policy's 4 means or a critic's 1 value), with `b` streaming past once
/// per block; rows left over go one at a time.
#[inline(always)]
pub fn gemm_blocked<const NR: usize>(
    layout: ALayout,
    m: usize,
    k: usize,
    n: usize,
    a: &[f32],
    b: &[f32],
    c: &mut [f32],
) {
    assert!(b.len() >= k * n && c.len() >= m * n, "gemm: operand too short");
    match layout {
        ALayout::RowMajor => {
            assert!(a.len() >= m * k, "gemm: operand too short");
            panels::<false, NR>((m, k, n, k), a, b, c)
        }
        ALayout::Transposed { stride } => {
            assert!(stride >= m && (k == 0 || a.len() >= (k - 1) * stride + m), "gemm: operand too short");
            panels::<true, NR>((m, k, n, stride), a, b, c)
        }
    }
}

/// A product's m, k, n and a's row stride in storage (k row-major, the stride transposed).
type Dims = (usize, usize, usize, usize);

#[inline(always)]
fn panels<const AT: bool, const NR: usize>(dims: Dims, a: &[f32], b: &[f32], c: &mut [f32]) {
    let n = dims.2;
    let mut j0 = 0;
    while j0 < n {
        let left = n - j0;
        j0 += if left >= NR {
            panel::<AT, 4, NR>(dims, j0, a, b, c)
        } else if left >= 16 {
            panel::<AT, 4, 16>(dims, j0, a, b, c)
        } else if left >= 8 {
            panel::<AT, 8, 8>(dims, j0, a, b, c)
        } else if left >= 4 {
            narrow::<AT, NR, 4>(dims, j0, a, b, c)
        } else {
            narrow::<AT, NR, 1>(dims, j0, a, b, c)
        };
    }
}

/// Columns `j0..j0 + W` of every row: blocks of R rows, then single rows. Returns W.
#[inline(always)]
fn panel<const AT: bool, const R: usize, const W: usize>(
    dims: Dims,
    j0: usize,
    a: &[f32],
    b: &[f32],
    c: &mut [f32],
) -> usize {
    let m = dims.0;
    let m_full = m / R * R;
    for i0 in (0..m_full).step_by(R) {
        block::<AT, R, W>(i0, j0, dims, a, b, c);
    }
    for i in m_full..m {
        block::<AT, 1, W>(i, j0, dims, a, b, c);
    }
    W
}

/// A panel of W ≤ 4 columns. With `a` stored transposed (the weight gradient `xᵀ · dy` of a
/// layer with 4 or 1 outputs), a block's rows are contiguous in `a` for each kk, so the block
/// is held column by column, each column a vector over rows ([`block_by_columns`]); otherwise
/// row blocks as for wider panels.
#[inline(always)]
fn narrow<const AT: bool, const NR: usize, const W: usize>(
    dims: Dims,
    j0: usize,
    a: &[f32],
    b: &[f32],
    c: &mut [f32],
) -> usize {
    if !AT {
        return panel::<AT, 16, W>(dims, j0, a, b, c);
    }
    // As many rows as keep W columns of accumulators in a few vector registers.
    if NR >= 64 {
        by_columns::<32, W>(dims, j0, a, b, c)
    } else {
        by_columns::<8, W>(dims, j0, a, b, c)
    }
}

/// Columns `j0..j0 + W` of every row, `a` stored transposed: blocks of R rows held by column,
/// then single rows. Returns W.
#[inline(always)]
fn by_columns<const R: usize, const W: usize>(dims: Dims, j0: usize, a: &[f32], b: &[f32], c: &mut [f32]) -> usize {
    let m = dims.0;
    let m_full = m / R * R;
    for i0 in (0..m_full).step_by(R) {
        block_by_columns::<R, W>(i0, j0, dims, a, b, c);
    }
    for i in m_full..m {
        block::<true, 1, W>(i, j0, dims, a, b, c);
    }
    W
}

/// The R × W block of `c` at row i0, column j0, `a` stored transposed, held as W columns of R:
/// each kk adds `a[i0..i0 + R][kk] · b[kk][j]` to column j, a vector times a scalar. The same
/// sums in the same order as [`block`], only the registers are arranged differently.
#[inline(always)]
fn block_by_columns<const R: usize, const W: usize>(
    i0: usize,
    j0: usize,
    (_m, k, n, sa): Dims,
    a: &[f32],
    b: &[f32],
    c: &mut [f32],
) {
    let mut acc = [[0.0f32; R]; W];
    for (j, col) in acc.iter_mut().enumerate() {
        for (r, v) in col.iter_mut().enumerate() {
            *v = c[(i0 + r) * n + j0 + j];
        }
    }
    for kk in 0..k {
        let av: &[f32; R] = a[kk * sa + i0..kk * sa + i0 + R].try_into().expect("R");
        let bv: &[f32; W] = b[kk * n + j0..kk * n + j0 + W].try_into().expect("W");
        for (col, &bj) in acc.iter_mut().zip(bv) {
            for r in 0..R {
                col[r] += av[r] * bj;
            }
        }
    }
    for (j, col) in acc.iter().enumerate() {
        for (r, &v) in col.iter().enumerate() {
            c[(i0 + r) * n + j0 + j] = v;
        }
    }
}

/// The R × W block of `c` at row i0, column j0, held in registers while `k` runs.
#[inline(always)]
fn block<const AT: bool, const R: usize, const W: usize>(
    i0: usize,
    j0: usize,
    (_m, k, n, sa): Dims,
    a: &[f32],
    b: &[f32],
    c: &mut [f32],
) {
    let mut acc = [[0.0f32; W]; R];
    for (r, row) in acc.iter_mut().enumerate() {
        row.copy_from_slice(&c[(i0 + r) * n + j0..(i0 + r) * n + j0 + W]);
    }
    if AT {
        // a[i][kk] is stored at kk · stride + i: the block's R values for one kk are contiguous.
        for kk in 0..k {
            let bv: &[f32; W] = b[kk * n + j0..kk * n + j0 + W].try_into().expect("W");
            let av: &[f32; R] = a[kk * sa + i0..kk * sa + i0 + R].try_into().expect("R");
            for (row, &av) in acc.iter_mut().zip(av) {
                for j in 0..W {
                    row[j] += av * bv[j];
                }
            }
        }
    } else {
        let a_rows: [&[f32]; R] = std::array::from_fn(|r| &a[(i0 + r) * sa..(i0 + r) * sa + k]);
        for kk in 0..k {
            let bv: &[f32; W] = b[kk * n + j0..kk * n + j0 + W].try_into().expect("W");
            for (row, a_row) in acc.iter_mut().zip(&a_rows) {
                let av = a_row[kk];
                for j in 0..W {
                    row[j] += av * bv[j];
                }
            }
        }
    }
    for (r, row) in acc.iter().enumerate() {
        c[(i0 + r) * n + j0..(i0 + r) * n + j0 + W].copy_from_slice(row);
    }
}
