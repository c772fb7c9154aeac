//! A training pass over more than [`CHUNK_ROWS`] rows runs in chunks of that many rows, each
//! through the whole forward and backward on its own, side by side over the threads
//! (`crate::par`). A chunk's rows give the same outputs and input gradients as they would in one
//! pass (no layer mixes rows, except a training batch norm, which keeps the one pass); the
//! parameter gradient is each chunk's sum over its rows, the chunks' sums added in chunk order.
//! The chunks are fixed by the row count alone, so 1, 2 or 8 threads, natively or in wasm, give
//! the same bits.

use super::{Cache, Mlp, CHUNK_ROWS};
use crate::par;

/// One chunk of a pass: its rows' cache and its sum of their parameter gradients.
#[derive(Clone, Debug, Default)]
pub(super) struct Chunk {
    cache: Cache,
    grads: Vec<f32>,
}

impl Mlp {
    /// [`Mlp::forward`] in chunks of [`CHUNK_ROWS`] rows, side by side over the threads. No
    /// layer here updates running statistics (a training batch norm keeps the one pass).
    pub(super) fn forward_chunked(&mut self, x: &[f32], batch: usize) -> &[f32] {
        let count = batch.div_ceil(CHUNK_ROWS);
        let mut chunks = std::mem::take(&mut self.chunks);
        if chunks.len() < count {
            chunks.resize_with(count, || Chunk { cache: Cache::for_layers(self.layers.len()), grads: Vec::new() });
        }
        let inputs = self.inputs;
        let this = &*self;
        par::map_mut(&mut chunks[..count], |c, chunk| {
            let rows = c * CHUNK_ROWS..(batch.min((c + 1) * CHUNK_ROWS));
            let cache = &mut chunk.cache;
            cache.batch = rows.len();
            cache.acts[0].clear();
            cache.acts[0].extend_from_slice(&x[rows.start * inputs..rows.end * inputs]);
            // One thread per chunk: the chunks are the split.
            par::with_threads(1, || this.forward_pass(None, rows.len(), None, cache));
        });
        let last = self.layers.len();
        self.output.clear();
        for chunk in &chunks[..count] {
            self.output.extend_from_slice(&chunk.cache.acts[last]);
        }
        self.chunks = chunks;
        self.chunked = count;
        &self.output
    }

    /// Each chunk's backward into its own gradient sum, side by side over the threads; then the
    /// sums are added into `grads` in chunk order and the input gradients gathered in row order.
    pub(super) fn backward_chunked(&mut self, grad_out: &[f32], input_grad: bool) -> &[f32] {
        let count = self.chunked;
        let mut chunks = std::mem::take(&mut self.chunks);
        let batch: usize = chunks[..count].iter().map(|c| c.cache.batch).sum();
        assert_eq!(grad_out.len(), batch * self.outputs, "backward: gradient is not batch × outputs");
        let (outputs, params) = (self.outputs, self.params.len());
        let this = &*self;
        par::map_mut(&mut chunks[..count], |c, chunk| {
            let rows = c * CHUNK_ROWS..c * CHUNK_ROWS + chunk.cache.batch;
            chunk.grads.clear();
            chunk.grads.resize(params, 0.0);
            let dy = &grad_out[rows.start * outputs..rows.end * outputs];
            par::with_threads(1, || this.backward_pass(&mut chunk.cache, &mut chunk.grads, dy, input_grad));
        });
        for chunk in &chunks[..count] {
            for (g, &c) in self.grads.iter_mut().zip(&chunk.grads) {
                *g += c;
            }
        }
        self.input_grad.clear();
        if input_grad {
            for chunk in &chunks[..count] {
                self.input_grad.extend_from_slice(&chunk.cache.grad_a);
            }
        }
        self.chunks = chunks;
        &self.input_grad
    }
}
