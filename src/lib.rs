//! Walker Lab: BipedalWalker-v3 on rapier2d, a pure-Rust MLP and reinforcement-learning
//! algorithms, for the browser (wasm) and the command line.
//!
//! - [`env`]: the environment, its terrain generator, lidar and scripted heuristic controller.
//!
//! The core has no wasm-bindgen, no rendering and no `cfg(target_arch)`; the edges (the wasm
//! API in `wasm.rs`, the CLI in `main.rs`) wrap it.

pub mod algo;
pub mod b64;
pub mod detmath;
pub mod env;
pub mod hash;
pub mod knobs;
pub mod nn;
pub mod par;
pub mod random;
pub mod render;
pub mod seed;
pub mod tune;

#[cfg(not(target_arch = "wasm32"))]
pub mod native;
#[cfg(target_arch = "wasm32")]
pub mod wasm;
