// Draws a Scene's triangles (src/render/scene.rs): positions in world metres, colours as
// Gymnasium gives them (sRGB-encoded). The camera maps the scene's view rectangle onto the
// target; on an sRGB target, which encodes on write, colours are decoded first so the pixels
// come out as the same bytes on every backend.

struct Camera {
    // x0, y0, width, height of the visible window, in metres.
    view: vec4<f32>,
    // x: 1 when the target format is sRGB.
    srgb_target: vec4<f32>,
};

@group(0) @binding(0) var<uniform> camera: Camera;

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) colour: vec4<f32>,
};

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    return select(pow((c + 0.055) / 1.055, vec3(2.4)), c / 12.92, c <= vec3(0.04045));
}

@vertex
fn vs_main(@location(0) position: vec2<f32>, @location(1) colour: vec4<f32>) -> VertexOut {
    var out: VertexOut;
    let ndc = (position - camera.view.xy) / camera.view.zw * 2.0 - 1.0;
    out.position = vec4(ndc, 0.0, 1.0);
    if camera.srgb_target.x > 0.5 {
        out.colour = vec4(srgb_to_linear(colour.rgb), colour.a);
    } else {
        out.colour = colour;
    }
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return in.colour;
}
