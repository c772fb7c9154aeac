//! Rendering, split as the style guide asks: [`scene`] turns an environment into polygons and
//! lines (pure, tested on the CPU); renderers only draw a scene (a 2D canvas in the page today;
//! the wgpu renderer is the next step).

pub mod scene;

pub use scene::{Scene, SceneOptions};
