//! Rendering, split as the style guide asks: [`scene`] turns an environment into polygons and
//! lines (pure, tested on the CPU); [`gpu`] only draws a scene, with wgpu (WebGPU or WebGL2 in
//! the page, Vulkan or GL natively). The page falls back to a 2D canvas drawing
//! `Scene::pack` when the browser gives neither.

#[cfg(feature = "gpu")]
pub mod gpu;
pub mod scene;

pub use scene::{Scene, SceneOptions};
