//! The wgpu renderer: draws a [`Scene`] (built and tested on the CPU) as triangles, with 4×
//! multisampling, into any colour target — a canvas surface in the page (WebGPU or WebGL2), or
//! an offscreen texture natively (the lavapipe render test). It owns one pipeline, a uniform
//! with the camera, and a vertex buffer that grows to the largest scene seen; nothing else.

use super::scene::Scene;

/// Multisampling: 4 is the count every WebGPU and WebGL2 device supports for colour targets.
pub const SAMPLES: u32 = 4;
/// Lines (terrain edges, lidar, the flag pole) are drawn this many pixels wide.
pub const LINE_PIXELS: f32 = 1.5;

/// Bytes per vertex: position (2 × f32) and colour (4 × f32), as `Scene::triangles` lays out.
const VERTEX_BYTES: u64 = 24;

pub struct SceneRenderer {
    format: wgpu::TextureFormat,
    samples: u32,
    pipeline: wgpu::RenderPipeline,
    camera: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    vertices: wgpu::Buffer,
    /// The multisampled colour buffer, resolved into the target; rebuilt when the size changes.
    msaa: Option<(wgpu::TextureView, (u32, u32))>,
}

impl SceneRenderer {
    /// A renderer for targets of `format`, with `samples` per pixel (1, or 4 for smooth edges).
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat, samples: u32) -> SceneRenderer {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("scene.wgsl").into()),
        });
        let camera = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("camera"),
            size: 32,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("camera"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(32),
                },
                count: None,
            }],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("camera"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: camera.as_entire_binding() }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("scene"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: VERTEX_BYTES,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x4],
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState { count: samples, ..Default::default() },
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let vertices = vertex_buffer(device, 4096);
        SceneRenderer { format, samples, pipeline, camera, bind_group, vertices, msaa: None }
    }

    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// Draws `scene` into `target` (a view of a texture of `size` pixels in this renderer's
    /// format), clearing it first, and submits the work.
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: &wgpu::TextureView,
        size: (u32, u32),
        scene: &Scene,
    ) {
        let line_width = scene.view.width / size.0.max(1) as f32 * LINE_PIXELS;
        let bytes: Vec<u8> = scene.triangles(line_width).iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        if bytes.len() as u64 > self.vertices.size() {
            self.vertices = vertex_buffer(device, (bytes.len() as u64).next_power_of_two());
        }
        queue.write_buffer(&self.vertices, 0, &bytes);
        let v = scene.view;
        let srgb = if self.format.is_srgb() { 1.0f32 } else { 0.0 };
        let camera: Vec<u8> =
            [v.x0, v.y0, v.width, v.height, srgb, 0.0, 0.0, 0.0].iter().flat_map(|f| f.to_le_bytes()).collect();
        queue.write_buffer(&self.camera, 0, &camera);
        if self.samples > 1 && self.msaa.as_ref().is_none_or(|(_, s)| *s != size) {
            self.msaa = Some((msaa_view(device, self.format, self.samples, size), size));
        }
        // Multisampled: draw into the MSAA buffer and resolve into the target; else straight in.
        let (view, resolve_target, store) = match &self.msaa {
            Some((msaa, _)) if self.samples > 1 => (msaa, Some(target), wgpu::StoreOp::Discard),
            _ => (target, None, wgpu::StoreOp::Store),
        };
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("scene") });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target,
                    ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::WHITE), store },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.set_vertex_buffer(0, self.vertices.slice(..bytes.len() as u64));
            pass.draw(0..(bytes.len() as u64 / VERTEX_BYTES) as u32, 0..1);
        }
        queue.submit([encoder.finish()]);
    }
}

fn vertex_buffer(device: &wgpu::Device, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("scene vertices"),
        size,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn msaa_view(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    samples: u32,
    (w, h): (u32, u32),
) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("scene msaa"),
            size: wgpu::Extent3d { width: w.max(1), height: h.max(1), depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: samples,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        })
        .create_view(&Default::default())
}
