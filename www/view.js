// Draws a packed scene (see `Scene::pack` in src/render/scene.rs) on a 2D canvas: the scene is
// built in Rust; this only maps world metres to pixels and strokes/fills in order.
// (The wgpu renderer, WebGPU with a WebGL2 fallback, will replace this.)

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
