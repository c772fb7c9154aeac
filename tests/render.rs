//! The wgpu renderer, natively and headless (lavapipe, Mesa's CPU Vulkan driver, on CI): it
//! renders known scenes offscreen and the pixels must show the walker where the scene puts it,
//! in Gymnasium's colours, on both an sRGB and a plain target format.
//!
//! Needs a Vulkan or GL adapter; `scripts/setup.sh` installs lavapipe (`mesa-vulkan-drivers`).
//! On a machine with neither, build the tests with `WALKER_LAB_SKIP_GPU=1` set: they are then
//! marked ignored (`build.rs`), and `cargo test` reports them as such.
#![cfg(feature = "gpu")]

use walker_lab::env::{BipedalWalker, EnvConfig};
use walker_lab::render::gpu::{SceneRenderer, SAMPLES};
use walker_lab::render::scene::{self, Rgba, Scene, SceneOptions};

const W: u32 = 600;
const H: u32 = 400;

fn device() -> (wgpu::Device, wgpu::Queue, String) {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::VULKAN | wgpu::Backends::GL;
    let instance = wgpu::Instance::new(desc);
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default())).expect(
        "no Vulkan or GL adapter: install mesa-vulkan-drivers (scripts/setup.sh does) or set WALKER_LAB_SKIP_GPU=1",
    );
    let info = adapter.get_info();
    let (device, queue) =
        pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).expect("a device");
    (device, queue, format!("{} ({:?})", info.name, info.backend))
}

/// Renders `scene` into a `W`×`H` texture of `format` and reads back its RGBA bytes, rows top down.
fn render(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    format: wgpu::TextureFormat,
    samples: u32,
    scene: &Scene,
) -> Vec<u8> {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("target"),
        size: wgpu::Extent3d { width: W, height: H, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let mut renderer = SceneRenderer::new(device, format, samples);
    renderer.render(device, queue, &texture.create_view(&Default::default()), (W, H), scene);
    let row = (W * 4).div_ceil(256) * 256;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read back"),
        size: (row * H) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: Some(H) },
        },
        wgpu::Extent3d { width: W, height: H, depth_or_array_layers: 1 },
    );
    queue.submit([encoder.finish()]);
    buffer.slice(..).map_async(wgpu::MapMode::Read, |r| r.expect("map"));
    device.poll(wgpu::PollType::Wait { submission_index: None, timeout: None }).expect("poll");
    let data = buffer.slice(..).get_mapped_range().expect("mapped");
    (0..H as usize).flat_map(|y| data[y * row as usize..][..(W * 4) as usize].to_vec()).collect()
}

fn pixel(rgba: &[u8], x: u32, y: u32) -> [u8; 3] {
    let i = ((y * W + x) * 4) as usize;
    [rgba[i], rgba[i + 1], rgba[i + 2]]
}

fn near(p: [u8; 3], c: Rgba, tol: i32) -> bool {
    p.iter().zip(c).all(|(&v, c)| (v as i32 - (c * 255.0).round() as i32).abs() <= tol)
}

/// World metres to pixel coordinates, rows top down.
fn to_pixels(scene: &Scene, p: [f32; 2]) -> (f32, f32) {
    let v = scene.view;
    ((p[0] - v.x0) / v.width * W as f32, H as f32 - (p[1] - v.y0) / v.height * H as f32)
}

/// The walker's scene after `steps` steps of a fixed action from seed `seed`.
fn walker_scene(seed: u64, steps: usize) -> Scene {
    let mut env = BipedalWalker::new(EnvConfig::default());
    env.reset(seed);
    for _ in 0..steps {
        env.step(&[0.3, -0.2, -0.3, 0.2]).expect("a valid action");
    }
    Scene::of(&env, SceneOptions::default())
}

#[test]
#[cfg_attr(walker_lab_skip_gpu, ignore = "WALKER_LAB_SKIP_GPU was set: no GPU adapter")]
fn renders_the_walker_where_the_scene_puts_it() {
    let (device, queue, adapter) = device();
    eprintln!("adapter: {adapter}");
    for (format, samples) in [
        (wgpu::TextureFormat::Rgba8UnormSrgb, SAMPLES),
        (wgpu::TextureFormat::Rgba8Unorm, SAMPLES),
        (wgpu::TextureFormat::Rgba8Unorm, 1),
    ] {
        for (seed, steps) in [(0, 0), (3, 60)] {
            let scene = walker_scene(seed, steps);
            let rgba = render(&device, &queue, format, samples, &scene);
            // The hull: the pixels in its fill colour fill the box the scene's hull polygon
            // projects to, and lie nowhere else.
            let hull = scene.polygons().find(|p| p.fill == scene::HULL_FILL).expect("a hull");
            let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
            for &p in &hull.points {
                let (x, y) = to_pixels(&scene, p);
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            }
            let (mut n, mut inside) = (0, 0);
            let (mut bx0, mut by0, mut bx1, mut by1) = (W, H, 0, 0);
            for y in 0..H {
                for x in 0..W {
                    if near(pixel(&rgba, x, y), scene::HULL_FILL, 3) {
                        n += 1;
                        let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
                        if fx >= x0 - 1.0 && fx <= x1 + 1.0 && fy >= y0 - 1.0 && fy <= y1 + 1.0 {
                            inside += 1;
                        }
                        (bx0, by0, bx1, by1) = (bx0.min(x), by0.min(y), bx1.max(x), by1.max(y));
                    }
                }
            }
            let what = format!("{format:?} × {samples} samples, seed {seed} after {steps} steps");
            assert!(n > 400, "{what}: only {n} hull pixels");
            assert_eq!(inside, n, "{what}: hull pixels outside the hull's box");
            for (got, want) in [(bx0 as f32, x0), (by0 as f32, y0), (bx1 as f32 + 1.0, x1), (by1 as f32 + 1.0, y1)] {
                assert!(
                    (got - want).abs() <= 3.0,
                    "{what}: hull box {:?} vs scene {:?}",
                    (bx0, by0, bx1, by1),
                    (x0, y0, x1, y1)
                );
            }
            // Sky in the top corner, grass at the bottom below the hull, the hull's centre purple.
            assert!(near(pixel(&rgba, 2, 2), scene::SKY, 2), "{what}: sky {:?}", pixel(&rgba, 2, 2));
            let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
            let ground = pixel(&rgba, cx as u32, H - 2);
            assert!(near(ground, scene::GROUND, 2), "{what}: ground {ground:?}");
            assert!(near(pixel(&rgba, cx as u32, cy as u32), scene::HULL_FILL, 3), "{what}: hull centre");
            // The legs hang below the hull in their colours.
            let legs = (0..H)
                .flat_map(|y| (0..W).map(move |x| (x, y)))
                .filter(|&(x, y)| scene::LEG_COLOURS.iter().any(|&(fill, _)| near(pixel(&rgba, x, y), fill, 3)))
                .count();
            assert!(legs > 200, "{what}: only {legs} leg pixels");
        }
    }
}

#[test]
#[cfg_attr(walker_lab_skip_gpu, ignore = "WALKER_LAB_SKIP_GPU was set: no GPU adapter")]
fn the_camera_follows_the_hull_and_lidar_is_drawn() {
    let (device, queue, _) = device();
    let format = wgpu::TextureFormat::Rgba8UnormSrgb;
    let with = walker_scene(0, 30);
    let mut env = BipedalWalker::new(EnvConfig::default());
    env.reset(0);
    for _ in 0..30 {
        env.step(&[0.3, -0.2, -0.3, 0.2]).unwrap();
    }
    let without = Scene::of(&env, SceneOptions { lidar: false, contacts: false, ..SceneOptions::default() });
    let red = |rgba: &[u8]| {
        (0..H)
            .flat_map(|y| (0..W).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let p = pixel(rgba, x, y);
                p[0] > 200 && p[1] < 180 && p[2] < 185 && p[1] > 60 // the 60%-alpha red over sky or grass
            })
            .count()
    };
    let (a, b) = (
        red(&render(&device, &queue, format, SAMPLES, &with)),
        red(&render(&device, &queue, format, SAMPLES, &without)),
    );
    assert!(a > b + 100, "lidar rays add red pixels: {a} with, {b} without");
    // Gymnasium's camera keeps the hull one fifth from the left.
    let hull = with.polygons().find(|p| p.fill == scene::HULL_FILL).unwrap();
    let cx = hull.points.iter().map(|&p| to_pixels(&with, p).0).sum::<f32>() / hull.points.len() as f32;
    assert!((cx - W as f32 / 5.0).abs() < 40.0, "hull at x = {cx} px");
}
