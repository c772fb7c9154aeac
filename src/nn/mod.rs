//! A small pure-Rust neural network library: just what the study's agents need.
//!
//! - [`mlp`]: linear layers, tanh, ReLU, the study's eval-mode "batch norm" (a learned affine
//!   map) and a real batch norm, assembled into an [`Mlp`] with batched forward and backward.
//! - [`init`]: N(0, 0.1), PyTorch's default and orthogonal initialisation.
//! - [`adam`]: Adam, the study's L2 penalty, gradient-norm clipping.
//! - [`gaussian`]: the diagonal Gaussian policy head (sample, log-prob, entropy).
//! - [`math`]: `exp` and `tanh` from basic arithmetic, so every platform gives the same bits.
//! - [`kernels`]: the hot loops (matrix product, tanh layer, Adam update), which an edge may
//!   swap for wider-vector builds of the same source.
//!
//! Everything is `f32`. Gradients are checked against finite differences and the Gaussian's
//! log-prob and entropy against closed forms (`tests/nn.rs`).

pub mod adam;
pub mod gaussian;
pub mod init;
pub mod kernels;
mod layers;
pub mod math;
pub mod mlp;

pub use adam::{add_l2, clip_grad_norm, Adam};
pub use gaussian::GaussianPolicy;
pub use init::{init_mlp, Init};
pub use mlp::{LayerSpec, Mlp};
