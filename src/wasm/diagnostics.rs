//! Exports for the tests and the benchmarks, not the page: the golden checksums computed in
//! wasm (`tests/wasm.rs`, `tests/node/smoke.mjs`) and the env-throughput loop that
//! `scripts/bench_wasm.mjs` times, and the matrix products it times with `--gemm`.

use wasm_bindgen::prelude::*;

use super::{env_config, js_err, seed};
use crate::algo::{checksum_runs, training_checksum as checksum};
use crate::env::episodes;
use crate::env::BipedalWalker;
use crate::nn::kernels::{ALayout, BENCH_SHAPES};
use crate::random::Rng;

/// The trajectory fingerprint of [`episodes::trajectory_checksum`], as a hex string (u64 does
/// not fit a JS number).
#[wasm_bindgen(js_name = trajectoryChecksum)]
pub fn trajectory_checksum(hardcore: bool, seed_value: f64, steps: u32) -> Result<String, JsError> {
    Ok(format!("{:016x}", episodes::trajectory_checksum(&env_config(hardcore), seed(seed_value)?, steps)))
}

/// Runs `steps` env steps with uniform random actions (resets included) inside wasm, for the
/// throughput benchmark (`scripts/bench_wasm.mjs` times the call). Returns the episodes begun.
#[wasm_bindgen(js_name = benchRandomSteps)]
pub fn bench_random_steps(hardcore: bool, steps: u32) -> u32 {
    let mut env = BipedalWalker::new(env_config(hardcore));
    episodes::random_steps(&mut env, steps, 12345)
}

/// `algo::training_checksum` of the pinned run `index` (see `algo::checksum_runs`), as hex.
#[wasm_bindgen(js_name = trainingChecksum)]
pub fn training_checksum(index: usize) -> Result<String, JsError> {
    super::kernels::install();
    let runs = checksum_runs();
    let (_, config, steps) =
        runs.get(index).ok_or_else(|| JsError::new(&format!("no checksum run {index}: there are {}", runs.len())))?;
    Ok(format!("{:016x}", checksum(config, 1, *steps).map_err(js_err)?))
}

/// Keeps the portable matrix product for the rest of this instance instead of the SIMD128 one
/// (`scripts/bench_wasm.mjs --portable-kernel`); false if a trainer already installed it.
#[wasm_bindgen(js_name = keepPortableKernel)]
pub fn keep_portable_kernel() -> bool {
    super::kernels::keep_portable()
}

/// One of the products `wl bench --only mlp` times (`nn::kernels::BENCH_SHAPES`), its operands
/// drawn as the CLI draws them, for `scripts/bench_wasm.mjs --gemm` to time in wasm.
#[wasm_bindgen]
pub struct GemmBench {
    what: &'static str,
    layout: ALayout,
    dims: (usize, usize, usize),
    a: Vec<f32>,
    b: Vec<f32>,
    c: Vec<f32>,
}

#[wasm_bindgen]
impl GemmBench {
    /// How many products there are (`new` takes 0 up to this).
    pub fn count() -> usize {
        BENCH_SHAPES.len()
    }

    #[wasm_bindgen(constructor)]
    pub fn new(index: usize) -> Result<GemmBench, JsError> {
        let &(what, transposed, m, k, n) = BENCH_SHAPES
            .get(index)
            .ok_or_else(|| JsError::new(&format!("no product {index}: there are {}", BENCH_SHAPES.len())))?;
        let mut rng = Rng::new(2);
        let a = (0..m * k).map(|_| rng.normal() as f32).collect();
        let b = (0..k * n).map(|_| rng.normal() as f32).collect();
        let layout = if transposed { ALayout::Transposed { stride: m } } else { ALayout::RowMajor };
        Ok(GemmBench { what, layout, dims: (m, k, n), a, b, c: vec![0.0; m * n] })
    }

    /// The product's name, as `wl bench` prints it.
    #[wasm_bindgen(getter)]
    pub fn what(&self) -> String {
        self.what.to_string()
    }

    /// Multiply-adds per product.
    #[wasm_bindgen(getter)]
    pub fn macs(&self) -> f64 {
        let (m, k, n) = self.dims;
        (m * k * n) as f64
    }

    /// `c += op(a) · b`, `reps` times, with the SIMD128 kernel (`simd`) or the portable build.
    pub fn run(&mut self, reps: u32, simd: bool) {
        let (m, k, n) = self.dims;
        let gemm = if simd { super::kernels::gemm } else { super::kernels::portable };
        for _ in 0..reps {
            gemm(self.layout, m, k, n, &self.a, &self.b, &mut self.c);
        }
    }

    /// Whether the two kernels give the same bits on this product (from the same `c`).
    #[wasm_bindgen(js_name = sameBits)]
    pub fn same_bits(&self) -> bool {
        let (m, k, n) = self.dims;
        let (mut x, mut y) = (self.c.clone(), self.c.clone());
        super::kernels::gemm(self.layout, m, k, n, &self.a, &self.b, &mut x);
        super::kernels::portable(self.layout, m, k, n, &self.a, &self.b, &mut y);
        x.iter().zip(&y).all(|(p, q)| p.to_bits() == q.to_bits())
    }
}
