// The live reward chart: every episode's return as a dot, the mean of the last 100 as a line,
// the 300 line, against env steps (or episodes). Hand-drawn on a canvas and decimated to one
// min/max column per pixel, so it stays smooth with hundreds of thousands of points.
// (uPlot is planned for the multi-run view; this is the single-run chart.)

export class RewardPlot {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.clear();
  }

  clear() {
    this.x = [];
    this.y = [];
    this.avg = [];
    this.sum = 0;
    this.dirty = true;
  }

  /** Adds episodes: returns and the env step at which each ended. */
  add(returns, steps) {
    for (let i = 0; i < returns.length; i++) {
      this.x.push(steps[i]);
      this.y.push(returns[i]);
      this.sum += returns[i];
      const n = this.y.length;
      if (n > 100) this.sum -= this.y[n - 101];
      this.avg.push(this.sum / Math.min(n, 100));
    }
    this.dirty = true;
  }

  draw(xMode = 'steps') {
    if (!this.dirty) return;
    this.dirty = false;
    const { ctx, canvas } = this;
    const w = canvas.width, h = canvas.height;
    const pad = { l: 48, r: 10, t: 10, b: 28 };
    ctx.fillStyle = '#fff';
    ctx.fillRect(0, 0, w, h);
    const n = this.y.length;
    const xs = xMode === 'episodes' ? null : this.x;
    const xmax = Math.max(1, n === 0 ? 1 : (xs ? xs[n - 1] : n));
    let ymin = -150, ymax = 320;
    for (let i = 0; i < n; i++) { if (this.y[i] < ymin) ymin = this.y[i]; if (this.y[i] > ymax) ymax = this.y[i]; }
    const px = (v) => pad.l + (v / xmax) * (w - pad.l - pad.r);
    const py = (v) => h - pad.b - ((v - ymin) / (ymax - ymin)) * (h - pad.t - pad.b);
    // Axes and grid.
    ctx.strokeStyle = '#ddd';
    ctx.fillStyle = '#333';
    ctx.font = '11px sans-serif';
    ctx.lineWidth = 1;
    for (let v = Math.ceil(ymin / 100) * 100; v <= ymax; v += 100) {
      ctx.beginPath(); ctx.moveTo(pad.l, py(v)); ctx.lineTo(w - pad.r, py(v)); ctx.stroke();
      ctx.fillText(String(v), 6, py(v) + 4);
    }
    ctx.fillText(xMode === 'episodes' ? `episodes (${n})` : `env steps (${xmax.toLocaleString()})`, w / 2 - 50, h - 8);
    ctx.setLineDash([6, 4]);
    ctx.strokeStyle = '#555';
    ctx.beginPath(); ctx.moveTo(pad.l, py(300)); ctx.lineTo(w - pad.r, py(300)); ctx.stroke();
    ctx.setLineDash([]);
    // Episodes: one min–max column per pixel.
    const cols = new Map();
    for (let i = 0; i < n; i++) {
      const c = Math.round(px(xs ? xs[i] : i + 1));
      const m = cols.get(c);
      if (m) { m[0] = Math.min(m[0], this.y[i]); m[1] = Math.max(m[1], this.y[i]); } else cols.set(c, [this.y[i], this.y[i]]);
    }
    ctx.fillStyle = 'rgba(31,119,180,0.45)';
    for (const [c, [lo, hi]] of cols) ctx.fillRect(c, py(hi) - 1, 1.5, Math.max(2, py(lo) - py(hi) + 2));
    // Mean of the last 100.
    ctx.strokeStyle = '#d62728';
    ctx.lineWidth = 2;
    ctx.beginPath();
    const stride = Math.max(1, Math.floor(n / (w * 2)));
    for (let i = 0; i < n; i += stride) {
      const X = px(xs ? xs[i] : i + 1), Y = py(this.avg[i]);
      if (i === 0) ctx.moveTo(X, Y); else ctx.lineTo(X, Y);
    }
    if (n > 0) ctx.lineTo(px(xs ? xs[n - 1] : n), py(this.avg[n - 1]));
    ctx.stroke();
    ctx.fillStyle = '#333';
    ctx.fillText('● episode return   — mean of last 100   - - 300', pad.l + 6, pad.t + 12);
  }
}

/** GAE's weights (γλ)^l over the next steps, as bars: what λ means. */
export function drawWeights(canvas, weights) {
  const ctx = canvas.getContext('2d');
  const w = canvas.width, h = canvas.height;
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, w, h);
  const bw = w / weights.length;
  ctx.fillStyle = '#2ca02c';
  for (let l = 0; l < weights.length; l++) {
    const bh = weights[l] * (h - 14);
    ctx.fillRect(l * bw, h - 12 - bh, Math.max(1, bw - 1), bh);
  }
  ctx.fillStyle = '#333';
  ctx.font = '10px sans-serif';
  ctx.fillText(`weight (γλ)^l of the TD error l steps ahead, l = 0…${weights.length - 1}`, 2, h - 2);
}
