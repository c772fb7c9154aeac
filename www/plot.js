// The live reward chart for up to six runs: each run's episode returns as faint dots and the
// mean of its last 100 episodes as a line in the run's colour, the 300 line, a legend; x is env
// steps, episodes or iterations. Hand-drawn on a canvas and decimated to one min/max column per pixel per
// run, so it stays smooth with hundreds of thousands of points.

export const COLOURS = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b'];

export class Series {
  constructor(label, colour) {
    this.label = label;
    this.colour = colour;
    this.x = [];
    this.it = [];
    this.y = [];
    this.avg = [];
    this.sum = 0;
  }

  /** Adds episodes: returns, the env step at which each ended and its iteration. */
  add(returns, steps, iterations) {
    for (let i = 0; i < returns.length; i++) {
      this.x.push(steps[i]);
      this.it.push(iterations[i]);
      this.y.push(returns[i]);
      this.sum += returns[i];
      const n = this.y.length;
      if (n > 100) this.sum -= this.y[n - 101];
      this.avg.push(this.sum / Math.min(n, 100));
    }
  }
}

export class RewardPlot {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.series = [];
    this.selected = null;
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
    const byEpisode = xMode === 'episodes';
    const xOf = (s, i) => (byEpisode ? i + 1 : xMode === 'iterations' ? s.it[i] + 1 : s.x[i]);
    let xmax = 1, ymin = -150, ymax = 320;
    for (const s of this.series) {
      const n = s.y.length;
      if (n === 0) continue;
      xmax = Math.max(xmax, xOf(s, n - 1));
      for (let i = 0; i < n; i++) { if (s.y[i] < ymin) ymin = s.y[i]; if (s.y[i] > ymax) ymax = s.y[i]; }
    }
    const px = (v) => pad.l + (v / xmax) * (w - pad.l - pad.r);
    const py = (v) => h - pad.b - ((v - ymin) / (ymax - ymin)) * (h - pad.t - pad.b);
    ctx.strokeStyle = '#ddd';
    ctx.fillStyle = '#333';
    ctx.font = '11px sans-serif';
    ctx.lineWidth = 1;
    for (let v = Math.ceil(ymin / 100) * 100; v <= ymax; v += 100) {
      ctx.beginPath(); ctx.moveTo(pad.l, py(v)); ctx.lineTo(w - pad.r, py(v)); ctx.stroke();
      ctx.fillText(String(v), 6, py(v) + 4);
    }
    const unit = byEpisode ? 'episodes' : xMode === 'iterations' ? 'iterations' : 'env steps';
    ctx.fillText(`${unit} (${xmax.toLocaleString()})`, w / 2 - 50, h - 8);
    ctx.setLineDash([6, 4]);
    ctx.strokeStyle = '#555';
    ctx.beginPath(); ctx.moveTo(pad.l, py(300)); ctx.lineTo(w - pad.r, py(300)); ctx.stroke();
    ctx.setLineDash([]);
    for (const s of this.series) {
      const n = s.y.length;
      const X = (i) => px(xOf(s, i));
      // Episodes: one min–max column per pixel; the selected run's dots stronger.
      const cols = new Map();
      for (let i = 0; i < n; i++) {
        const c = Math.round(X(i));
        const m = cols.get(c);
        if (m) { m[0] = Math.min(m[0], s.y[i]); m[1] = Math.max(m[1], s.y[i]); } else cols.set(c, [s.y[i], s.y[i]]);
      }
      ctx.globalAlpha = s === this.selected || this.series.length === 1 ? 0.45 : 0.15;
      ctx.fillStyle = s.colour;
      for (const [c, [lo, hi]] of cols) ctx.fillRect(c, py(hi) - 1, 1.5, Math.max(2, py(lo) - py(hi) + 2));
      ctx.globalAlpha = 1;
      ctx.strokeStyle = s.colour;
      ctx.lineWidth = s === this.selected ? 3 : 2;
      ctx.beginPath();
      const stride = Math.max(1, Math.floor(n / (w * 2)));
      for (let i = 0; i < n; i += stride) { if (i === 0) ctx.moveTo(X(i), py(s.avg[i])); else ctx.lineTo(X(i), py(s.avg[i])); }
      if (n > 0) ctx.lineTo(X(n - 1), py(s.avg[n - 1]));
      ctx.stroke();
    }
    // Legend.
    ctx.font = '11px sans-serif';
    let ly = pad.t + 12;
    ctx.fillStyle = '#333';
    ctx.fillText('dots: episode returns; lines: mean of the last 100; dashed: 300', pad.l + 6, ly);
    for (const s of this.series) {
      ly += 14;
      ctx.fillStyle = s.colour;
      ctx.fillRect(pad.l + 6, ly - 8, 14, 3);
      ctx.fillStyle = '#333';
      ctx.fillText(s.label, pad.l + 26, ly);
    }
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
