//! The page's renderer handle: a canvas drawn by `render::gpu::SceneRenderer` through WebGPU
//! when the browser gives a WebGPU adapter, else WebGL2 (wgpu's WebGPU detection). The page
//! creates it once with `await GpuView.create(canvas)` and calls `draw(viewer)` every frame;
//! `backend` says which API it got, for the page to show.

use wasm_bindgen::prelude::*;

use super::{js_err, Viewer};
use crate::render::gpu::{SceneRenderer, SAMPLES};
use crate::render::{Scene, SceneOptions};

#[wasm_bindgen]
pub struct GpuView {
    surface: wgpu::Surface<'static>,
    device: wgpu::Device,
    queue: wgpu::Queue,
    config: wgpu::SurfaceConfiguration,
    renderer: SceneRenderer,
    backend: &'static str,
    adapter: String,
    samples: u32,
}

#[wasm_bindgen]
impl GpuView {
    /// Sets up wgpu on `canvas`: WebGPU if `webgpu` is true and the browser gives an adapter,
    /// otherwise WebGL2. Rejects with a message when neither works (the page then draws with a
    /// 2D canvas instead).
    pub async fn create(canvas: web_sys::HtmlCanvasElement, webgpu: bool) -> Result<GpuView, JsError> {
        let size = (canvas.width().max(1), canvas.height().max(1));
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = if webgpu { wgpu::Backends::BROWSER_WEBGPU | wgpu::Backends::GL } else { wgpu::Backends::GL };
        let instance = wgpu::util::new_instance_with_webgpu_detection(desc).await;
        let surface = instance.create_surface(wgpu::SurfaceTarget::Canvas(canvas)).map_err(js_err)?;
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions { compatible_surface: Some(&surface), ..Default::default() })
            .await
            .map_err(|e| JsError::new(&format!("no WebGPU or WebGL2 adapter: {e}")))?;
        let info = adapter.get_info();
        let backend = match info.backend {
            wgpu::Backend::BrowserWebGpu => "WebGPU",
            wgpu::Backend::Gl => "WebGL2",
            _ => "other",
        };
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("walker-lab"),
                required_limits: wgpu::Limits::downlevel_webgl2_defaults().using_resolution(adapter.limits()),
                ..Default::default()
            })
            .await
            .map_err(js_err)?;
        let caps = surface.get_capabilities(&adapter);
        let format = *caps.formats.first().ok_or_else(|| JsError::new("the canvas offers no surface format"))?;
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: size.0,
            height: size.1,
            present_mode: wgpu::PresentMode::Fifo,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&device, &config);
        let renderer = SceneRenderer::new(&device, format, SAMPLES);
        Ok(GpuView { surface, device, queue, config, renderer, backend, adapter: info.name, samples: SAMPLES })
    }

    /// "WebGPU" or "WebGL2".
    #[wasm_bindgen(getter)]
    pub fn backend(&self) -> String {
        self.backend.to_string()
    }

    /// The adapter's name as the browser reports it (may be empty).
    #[wasm_bindgen(getter)]
    pub fn adapter(&self) -> String {
        self.adapter.clone()
    }

    /// The surface format in use (for example "Rgba8Unorm" on WebGPU, "Rgba8UnormSrgb" on WebGL2).
    #[wasm_bindgen(getter)]
    pub fn format(&self) -> String {
        format!("{:?}", self.renderer.format())
    }

    /// Samples per pixel: 4 (smooth edges, the default) or 1. Software GPUs (SwiftShader in
    /// headless Chromium) draw 4× multisampling slowly; the page drops to 1 when frames lag.
    #[wasm_bindgen(getter)]
    pub fn samples(&self) -> u32 {
        self.samples
    }

    #[wasm_bindgen(setter)]
    pub fn set_samples(&mut self, samples: u32) -> Result<(), JsError> {
        if samples != 1 && samples != 4 {
            return Err(JsError::new(&format!("samples must be 1 or 4, got {samples}")));
        }
        if samples != self.samples {
            self.samples = samples;
            self.renderer = SceneRenderer::new(&self.device, self.config.format, samples);
        }
        Ok(())
    }

    /// Follows a change of the canvas's pixel size.
    pub fn resize(&mut self, width: u32, height: u32) {
        if (width, height) != (self.config.width, self.config.height) && width > 0 && height > 0 {
            (self.config.width, self.config.height) = (width, height);
            self.surface.configure(&self.device, &self.config);
        }
    }

    /// Draws the viewer's scene. A frame the surface cannot give (outdated, lost, timed out) is
    /// skipped after reconfiguring; the next call draws again.
    pub fn draw(&mut self, viewer: &Viewer, lidar: bool, contacts: bool) {
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.device, &self.config);
                return;
            }
            _ => return,
        };
        let scene = Scene::of(viewer.env(), SceneOptions { lidar, contacts, hull: viewer.hull() });
        let view = frame.texture.create_view(&Default::default());
        self.renderer.render(&self.device, &self.queue, &view, (self.config.width, self.config.height), &scene);
        self.queue.present(frame);
    }
}
