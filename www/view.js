// The viewer's renderer. The scene is built in Rust (src/render/scene.rs); it is drawn by the
// wgpu renderer (src/render/gpu.rs) through WebGPU where the browser has it, else WebGL2, and
// — only when the browser gives neither — by drawScene below on a 2D canvas.
import { GpuView } from './wasm.js';

/**
 * Sets up drawing on `canvas`. `choice` is 'auto' (WebGPU, else WebGL2, else 2D), 'webgl2' or
 * 'canvas2d'. Returns { name, detail(), draw(viewer), frameTime(ms) }; frameTime is fed the
 * interval between frames and turns 4× multisampling off if frames 5–35 average over 20 ms
 * (software GPUs such as SwiftShader draw it slowly); it returns true when detail() changed.
 * The 2D fallback draws on a fresh copy of `canvas`, which takes its place in the page.
 */
export async function createRenderer(canvas, choice = 'auto') {
  let why = 'asked for';
  if (choice !== 'canvas2d') {
    try {
      const gpu = await GpuView.create(canvas, choice !== 'webgl2');
      const slow = { n: 0, sum: 0, dropped: false };
      return {
        name: gpu.backend,
        detail: () => `wgpu, ${gpu.format}, ${gpu.samples === 4 ? '4× MSAA' : slow.dropped ? 'MSAA off: frames were slow' : 'no MSAA'}${gpu.adapter ? `, ${gpu.adapter}` : ''}`,
        draw: (viewer) => gpu.draw(viewer, true, true),
        frameTime(ms) {
          slow.n += 1;
          if (slow.n <= 5 || slow.n > 35) return false; // the first frames include start-up
          slow.sum += ms;
          if (slow.n === 35 && slow.sum / 30 > 20 && gpu.samples === 4) {
            gpu.samples = 1;
            slow.dropped = true;
            return true; // the detail changed
          }
          return false;
        },
      };
    } catch (e) {
      why = `no GPU: ${e.message ?? e}`;
    }
  }
  // A canvas that once had a GPU context cannot give a 2D one: draw on a fresh copy.
  const fresh = canvas.cloneNode(false);
  canvas.replaceWith(fresh);
  const ctx = fresh.getContext('2d');
  return { name: 'Canvas 2D', detail: () => why, draw: (viewer) => drawScene(ctx, viewer.scene(true, true)), frameTime: () => false };
}

/** Draws a packed scene (see `Scene::pack`): world metres to pixels, filled and stroked in order. */
export function drawScene(ctx, packed) {
  const W = ctx.canvas.width, H = ctx.canvas.height;
  const [x0, y0, vw, vh] = packed;
  const sx = W / vw, sy = H / vh;
  const X = (x) => (x - x0) * sx;
  const Y = (y) => H - (y - y0) * sy;
  const css = (r, g, b, a) => `rgba(${Math.round(r * 255)},${Math.round(g * 255)},${Math.round(b * 255)},${a})`;
  let i = 4;
  ctx.lineWidth = 1;
  while (i < packed.length) {
    const kind = packed[i], n = packed[i + 1];
    const color = css(packed[i + 2], packed[i + 3], packed[i + 4], packed[i + 5]);
    const p = i + 6;
    ctx.beginPath();
    ctx.moveTo(X(packed[p]), Y(packed[p + 1]));
    for (let k = 1; k < n; k++) ctx.lineTo(X(packed[p + 2 * k]), Y(packed[p + 2 * k + 1]));
    if (kind === 0) {
      ctx.closePath();
      ctx.fillStyle = color;
      ctx.fill();
    } else {
      if (kind === 1) ctx.closePath();
      ctx.strokeStyle = color;
      ctx.stroke();
    }
    i = p + 2 * n;
  }
}
