// Shared by tests/nn.rs (the portable kernel) and tests/determinism.rs (the widest native
// kernel): the matrix kernel against a naive loop that writes the order of every sum out.

/// `c[i][j] + a[i][0]·b[0][j] + a[i][1]·b[1][j] + …`, left to right, one element at a time.
fn naive_gemm(m: usize, k: usize, n: usize, a: &[f32], b: &[f32], c: &mut [f32]) {
    for i in 0..m {
        for j in 0..n {
            let mut s = c[i * n + j];
            for kk in 0..k {
                s += a[i * k + kk] * b[kk * n + j];
            }
            c[i * n + j] = s;
        }
    }
}

/// Every shape class the kernel blocks differently (rows below, at and past its block heights;
/// columns in every panel width and leftover), in both layouts of `a`, bit for bit. Values span
/// eight orders of magnitude, so any reordered sum would round differently.
fn check_gemm_against_naive_loop() {
    use walker_lab::nn::kernels::{gemm_acc, gemm_acc_at};
    let mut rng = walker_lab::random::Rng::new(7);
    let mut draw = |len: usize| -> Vec<f32> {
        (0..len)
            .map(|_| {
                let u = (rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32 - 0.5;
                u * 10f32.powi((rng.next_u64() % 8) as i32 - 4)
            })
            .collect()
    };
    let mut shapes = 0;
    for m in [1, 3, 4, 5, 8, 15, 16, 17, 64] {
        for k in [0, 1, 7, 24, 64] {
            for n in [1, 3, 4, 5, 8, 12, 16, 17, 31, 64, 65, 128, 130] {
                let (a, b, c0) = (draw(m * k), draw(k * n), draw(m * n));
                let mut want = c0.clone();
                naive_gemm(m, k, n, &a, &b, &mut want);
                let mut got = c0.clone();
                gemm_acc(m, k, n, &a, &b, &mut got);
                let same = |x: &[f32], y: &[f32]| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
                assert!(same(&got, &want), "gemm_acc differs from the naive loop at m {m}, k {k}, n {n}");
                // aᵀ stored k × m.
                let mut at = vec![0.0; m * k];
                for i in 0..m {
                    for kk in 0..k {
                        at[kk * m + i] = a[i * k + kk];
                    }
                }
                let mut got_t = c0.clone();
                gemm_acc_at(m, k, n, &at, &b, &mut got_t);
                assert!(same(&got_t, &want), "gemm_acc_at differs from the naive loop at m {m}, k {k}, n {n}");
                shapes += 1;
            }
        }
    }
    assert_eq!(shapes, 9 * 5 * 13);
}

/// The installed transpose against the definition, on shapes below, at and past its 8 × 8 and
/// 32 × 32 blocks; `out` starts full of NaN so an element it misses cannot pass.
fn check_transpose_against_definition() {
    use walker_lab::nn::kernels::transpose_into;
    for rows in [1, 3, 7, 8, 9, 16, 24, 33, 64, 128] {
        for cols in [1, 4, 5, 8, 15, 16, 31, 32, 65, 128] {
            let a: Vec<f32> = (0..rows * cols).map(|i| i as f32 + 0.5).collect();
            let mut out = vec![f32::NAN; rows * cols];
            transpose_into(&a, rows, cols, &mut out);
            for r in 0..rows {
                for c in 0..cols {
                    assert_eq!(out[c * rows + r], a[r * cols + c], "transpose {rows} × {cols} at ({r}, {c})");
                }
            }
        }
    }
}
