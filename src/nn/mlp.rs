//! A multi-layer perceptron built from a list of layers, with batched forward and backward.
//!
//! All parameters of a network live in one flat `Vec<f32>` (and their gradients in another of the
//! same length), each layer owning a contiguous range. That keeps the optimiser, gradient
//! clipping, L2 penalties, policy files and posting weights to a web worker trivial: they all see
//! one slice.
//!
//! Layers and their parameter layout:
//! - `Linear { inputs, outputs }`: weights stored input-major (`w[i · outputs + o]`), then the
//!   biases. Input-major lets the forward pass and the weight gradient run as `y += x_i · w_i`
//!   row updates, which vectorise without reordering any sum.
//! - `Tanh`, `Relu`: no parameters.
//! - `Affine { features }`: the study's "batch norm" as it really ran — `BatchNorm1d` left in
//!   eval mode with running statistics 0 and 1, i.e. `y = γ · x / √(1 + ε) + β`, a learned
//!   per-feature affine map (seed notes §3). Parameters γ then β.
//! - `BatchNorm { features, momentum, eps }`: a real batch norm. In training mode it normalises
//!   with the batch's statistics (biased variance) and updates running statistics with
//!   PyTorch's convention `running = (1 − momentum) · running + momentum · batch` (unbiased
//!   variance); in eval mode it uses the running statistics. Parameters γ then β; the running
//!   mean and variance are buffers, not parameters.
//!
//! Each layer's forward and backward pass live side by side in [`super::layers`]; here is one
//! loop over the layers per pass.
//!
//! A training pass over more than [`CHUNK_ROWS`] rows runs in chunks, side by side over the
//! threads, with the same bits for any thread count (`mlp/chunked.rs` says how).

use serde::{Deserialize, Serialize};

use super::layers::{BnCache, Running, Scratch};
use super::math::flush;
use chunked::Chunk;

mod chunked;

/// `BatchNorm1d`'s ε in the study (PyTorch's default).
pub const BN_EPS: f32 = 1e-5;

/// Rows per chunk of a pass (`mlp/chunked.rs`): a multiple of the matrix kernel's row
/// blocks. On the 2-core host, 64 trained A2C `tuned` (128 rows a step, so two chunks) at
/// 63.8k env steps/s and PPO `tuned` (minibatches of 256) at 19.1k, against 57.9k and 18.3k
/// with 32 (`wl bench --only train --algo A --preset tuned --threads 2 --repeat 5`, once each:
/// about the host's noise).
pub const CHUNK_ROWS: usize = 64;

/// One layer of an [`Mlp`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum LayerSpec {
    Linear {
        inputs: usize,
        outputs: usize,
    },
    Tanh,
    Relu,
    /// The study's eval-mode batch norm: a learned per-feature affine map.
    Affine {
        features: usize,
    },
    /// A real batch norm (batch statistics in training, running statistics in eval).
    BatchNorm {
        features: usize,
        momentum: f32,
        eps: f32,
    },
}

impl LayerSpec {
    pub(super) fn param_count(&self) -> usize {
        match *self {
            LayerSpec::Linear { inputs, outputs } => inputs * outputs + outputs,
            LayerSpec::Affine { features } | LayerSpec::BatchNorm { features, .. } => 2 * features,
            LayerSpec::Tanh | LayerSpec::Relu => 0,
        }
    }

    fn buffer_count(&self) -> usize {
        match *self {
            LayerSpec::BatchNorm { features, .. } => 2 * features,
            _ => 0,
        }
    }

    /// Output width given the input width, or an error if the layer cannot take it.
    fn output_width(&self, input: usize) -> Result<usize, String> {
        match *self {
            LayerSpec::Linear { inputs, outputs } => {
                if inputs != input {
                    return Err(format!("linear layer expects {inputs} inputs but receives {input}"));
                }
                if inputs == 0 || outputs == 0 {
                    return Err("a linear layer needs at least one input and one output".into());
                }
                Ok(outputs)
            }
            LayerSpec::Affine { features } | LayerSpec::BatchNorm { features, .. } => {
                if features != input {
                    return Err(format!("normalisation layer has {features} features but receives {input}"));
                }
                Ok(input)
            }
            LayerSpec::Tanh | LayerSpec::Relu => Ok(input),
        }
    }
}

/// A feed-forward network: its layers, one flat parameter vector and its gradient.
#[derive(Clone, Debug)]
pub struct Mlp {
    layers: Vec<LayerSpec>,
    /// Start of each layer's parameters in `params` (and buffers in `buffers`).
    param_at: Vec<usize>,
    buffer_at: Vec<usize>,
    pub params: Vec<f32>,
    pub grads: Vec<f32>,
    /// Non-learned state (batch norm running statistics).
    pub buffers: Vec<f32>,
    inputs: usize,
    outputs: usize,
    /// Training mode: batch norm uses batch statistics and updates its running statistics.
    pub training: bool,
    cache: Cache,
    /// The chunks of the last pass, if it ran in chunks (`chunked` of them); spare ones stay
    /// allocated for the next pass.
    chunks: Vec<Chunk>,
    chunked: usize,
    /// The last chunked pass's output and input gradient, gathered in row order.
    output: Vec<f32>,
    input_grad: Vec<f32>,
}

/// What a forward pass keeps (for `backward`, after a training-mode `forward`).
#[derive(Clone, Debug, Default)]
struct Cache {
    batch: usize,
    /// `acts[l]` is the input of layer l; `acts[len]` is the network's output.
    acts: Vec<Vec<f32>>,
    /// Per layer: what a batch-norm layer kept (empty for the others).
    bn: Vec<BnCache>,
    grad_a: Vec<f32>,
    grad_b: Vec<f32>,
    scratch: Scratch,
}

impl Cache {
    fn for_layers(n: usize) -> Self {
        Self { acts: vec![Vec::new(); n + 1], bn: vec![BnCache::default(); n], ..Self::default() }
    }
}

impl Mlp {
    /// Builds a network with all parameters zero (see [`super::init`] to initialise them).
    pub fn new(inputs: usize, layers: Vec<LayerSpec>) -> Result<Self, String> {
        if inputs == 0 {
            return Err("a network needs at least one input".into());
        }
        let mut width = inputs;
        let (mut param_at, mut buffer_at) = (Vec::new(), Vec::new());
        let (mut np, mut nb) = (0, 0);
        for (i, layer) in layers.iter().enumerate() {
            width = layer.output_width(width).map_err(|e| format!("layer {i}: {e}"))?;
            if let LayerSpec::BatchNorm { momentum, eps, .. } = *layer {
                if !((0.0..=1.0).contains(&momentum) && eps > 0.0 && eps.is_finite()) {
                    return Err(format!("layer {i}: batch norm needs momentum in [0, 1] and eps > 0"));
                }
            }
            param_at.push(np);
            buffer_at.push(nb);
            np += layer.param_count();
            nb += layer.buffer_count();
        }
        let mut buffers = vec![0.0; nb];
        // Running variance starts at 1, running mean at 0 (PyTorch's initial state).
        for (layer, &at) in layers.iter().zip(&buffer_at) {
            if let LayerSpec::BatchNorm { features, .. } = *layer {
                buffers[at + features..at + 2 * features].fill(1.0);
            }
        }
        // Affine / batch-norm scales start at 1.
        let mut params = vec![0.0; np];
        for (layer, &at) in layers.iter().zip(&param_at) {
            if let LayerSpec::Affine { features } | LayerSpec::BatchNorm { features, .. } = *layer {
                params[at..at + features].fill(1.0);
            }
        }
        let cache = Cache::for_layers(layers.len());
        Ok(Self {
            layers,
            param_at,
            buffer_at,
            grads: vec![0.0; np],
            params,
            buffers,
            inputs,
            outputs: width,
            training: true,
            cache,
            chunks: Vec::new(),
            chunked: 0,
            output: Vec::new(),
            input_grad: Vec::new(),
        })
    }

    pub fn layers(&self) -> &[LayerSpec] {
        &self.layers
    }

    pub fn inputs(&self) -> usize {
        self.inputs
    }

    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// The parameter range of layer `l`.
    pub fn layer_params(&self, l: usize) -> std::ops::Range<usize> {
        self.param_at[l]..self.param_at[l] + self.layers[l].param_count()
    }

    fn layer_buffers(&self, l: usize) -> std::ops::Range<usize> {
        self.buffer_at[l]..self.buffer_at[l] + self.layers[l].buffer_count()
    }

    pub fn zero_grad(&mut self) {
        self.grads.fill(0.0);
    }

    /// Forward pass over `batch` rows of `inputs` values each; keeps what `backward` needs and
    /// returns the `batch × outputs` result. Over more than [`CHUNK_ROWS`] rows it runs in
    /// chunks (`mlp/chunked.rs`), with the same outputs.
    pub fn forward(&mut self, x: &[f32], batch: usize) -> &[f32] {
        assert_eq!(x.len(), batch * self.inputs, "forward: input is not batch × inputs");
        let batch_stats = self.training && self.layers.iter().any(|l| matches!(l, LayerSpec::BatchNorm { .. }));
        if batch > CHUNK_ROWS && !batch_stats {
            return self.forward_chunked(x, batch);
        }
        self.chunked = 0;
        // What the pass writes is taken out for it (pointer swaps): it reads the rest.
        let mut cache = std::mem::take(&mut self.cache);
        cache.batch = batch;
        cache.acts[0].clear();
        cache.acts[0].extend_from_slice(x);
        if self.training {
            let mut buffers = std::mem::take(&mut self.buffers);
            self.forward_pass(None, batch, Some(&mut buffers), &mut cache);
            self.buffers = buffers;
        } else {
            self.forward_pass(None, batch, None, &mut cache);
        }
        self.cache = cache;
        &self.cache.acts[self.layers.len()]
    }

    /// As [`Mlp::forward`] but in eval mode: batch norm uses its running statistics and leaves
    /// them alone. For acting during training, where the batch is one observation per env and
    /// must not be normalised by the other envs' observations.
    pub fn forward_eval(&mut self, x: &[f32], batch: usize) -> &[f32] {
        let training = std::mem::replace(&mut self.training, false);
        let _ = self.forward(x, batch);
        self.training = training;
        self.last_output()
    }

    /// The last forward pass's output.
    fn last_output(&self) -> &[f32] {
        if self.chunked > 0 {
            &self.output
        } else {
            &self.cache.acts[self.layers.len()]
        }
    }

    /// Inference without touching the cache (so `&self`): batch norm uses its running statistics.
    /// For acting in evaluation and in the viewer.
    pub fn infer(&self, x: &[f32], batch: usize) -> Vec<f32> {
        assert_eq!(x.len(), batch * self.inputs, "infer: input is not batch × inputs");
        let mut cache = Cache::for_layers(self.layers.len());
        self.forward_pass(Some(x), batch, None, &mut cache);
        cache.acts.pop().expect("the output")
    }

    /// The one forward loop: layer l maps `acts[l]` (or `input`, for l = 0) to `acts[l + 1]`.
    /// With `buffers`, batch norm layers normalise by the batch and update their running
    /// statistics; without, they read them.
    fn forward_pass(&self, input: Option<&[f32]>, batch: usize, mut buffers: Option<&mut [f32]>, cache: &mut Cache) {
        for (l, layer) in self.layers.iter().enumerate() {
            let (before, after) = cache.acts.split_at_mut(l + 1);
            let x = match (l, input) {
                (0, Some(x)) => x,
                _ => &before[l],
            };
            let range = self.layer_buffers(l);
            let running = match buffers.as_deref_mut() {
                Some(b) => Running::Update(&mut b[range]),
                None => Running::Read(&self.buffers[range]),
            };
            let p = &self.params[self.param_at[l]..];
            layer.forward(p, running, x, batch, &mut after[0], &mut cache.bn[l]);
        }
    }

    /// Backward pass for the last `forward`: `grad_out` is ∂loss/∂output (`batch × outputs`).
    /// Adds ∂loss/∂params into `grads` (call [`Mlp::zero_grad`] first) and returns ∂loss/∂input.
    pub fn backward(&mut self, grad_out: &[f32]) -> &[f32] {
        self.backward_impl(grad_out, true)
    }

    /// As [`Mlp::backward`], but skips ∂loss/∂input (the training loops never need it, and for
    /// a first linear layer it would cost a third of the backward pass).
    pub fn backward_params(&mut self, grad_out: &[f32]) {
        self.backward_impl(grad_out, false);
    }

    /// The backward pass of the last forward, in its chunks if it ran in chunks.
    fn backward_impl(&mut self, grad_out: &[f32], input_grad: bool) -> &[f32] {
        if self.chunked > 0 {
            return self.backward_chunked(grad_out, input_grad);
        }
        let mut cache = std::mem::take(&mut self.cache);
        let mut grads = std::mem::take(&mut self.grads);
        self.backward_pass(&mut cache, &mut grads, grad_out, input_grad);
        self.cache = cache;
        self.grads = grads;
        &self.cache.grad_a
    }

    /// The one backward loop, from the last layer to the first, over the rows `cache` kept:
    /// adds their parameter gradients into `grads` and leaves ∂loss/∂input in `cache.grad_a`
    /// (if `input_grad`).
    fn backward_pass(&self, cache: &mut Cache, grads: &mut [f32], grad_out: &[f32], input_grad: bool) {
        let batch = cache.batch;
        assert_eq!(grad_out.len(), batch * self.outputs, "backward: gradient is not batch × outputs");
        let mut g = std::mem::take(&mut cache.grad_a);
        let mut next = std::mem::take(&mut cache.grad_b);
        // Subnormal operands slow the matrix kernels on x86 (`math::flush`): each layer's
        // incoming gradient is flushed as it is copied in. (A copy: flushing in place compiles
        // to masked stores, which cost AMD's cores 5% of the whole PPO loop.)
        g.clear();
        g.extend(grad_out.iter().map(|&x| flush(x)));
        for l in (0..self.layers.len()).rev() {
            let at = self.param_at[l];
            let n = self.layers[l].param_count();
            let (p, gp) = (&self.params[at..at + n], &mut grads[at..at + n]);
            let (x, y) = (&cache.acts[l], &cache.acts[l + 1]);
            let need_dx = input_grad || l > 0;
            self.layers[l].backward(p, gp, x, y, &g, batch, &mut next, need_dx, &cache.bn[l], &mut cache.scratch);
            if need_dx {
                g.clear();
                g.extend(next.iter().map(|&x| flush(x)));
            }
        }
        cache.grad_a = g;
        cache.grad_b = next;
    }
}
