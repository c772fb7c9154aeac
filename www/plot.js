// The live reward chart for up to six runs: each run's episode returns as faint min–max
// columns and the mean of its last 100 episodes as a line in the run's colour, the solved line
// (300), a legend; x is env steps, episodes or iterations. The threshold and the window of the
// mean are Rust's (`solvedThreshold()`, `solvedEpisodes()`), as in the runs table.
//
// Hand-made rather than uPlot: uPlot wants one x array shared by every series, but each run has
// its own x (env steps at which its episodes ended), so every update would re-join up to 600k
// points. Here each series keeps, per x mode, at most BUCKETS buckets of (min, max, last mean),
// updated as points arrive (O(new points)); when x outgrows the buckets their width doubles and
// pairs merge. A redraw touches buckets, not points, so it costs the same at 100k points per run
// as at 100 (`node scripts/bench_browser.mjs URL --plot` prints the figure).
import { solvedThreshold, solvedEpisodes } from './wasm.js';

export const COLOURS = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b'];
const BUCKETS = 1024;
const SOLVED = solvedThreshold();
const WINDOW = solvedEpisodes();

/** Min, max and the last moving-average value of the points in each x bucket. */
class Buckets {
  constructor() {
    this.width = 1;
    this.lo = new Float64Array(BUCKETS).fill(Infinity);
    this.hi = new Float64Array(BUCKETS).fill(-Infinity);
    this.avg = new Float64Array(BUCKETS).fill(NaN);
    this.avgX = new Float64Array(BUCKETS);
    this.xmax = 0;
  }

  add(x, y, avg) {
    while (x >= this.width * BUCKETS) this.grow();
    const b = Math.floor(x / this.width);
    if (y < this.lo[b]) this.lo[b] = y;
    if (y > this.hi[b]) this.hi[b] = y;
    this.avg[b] = avg;
    this.avgX[b] = x;
    if (x > this.xmax) this.xmax = x;
  }

  grow() {
    this.width *= 2;
    for (let i = 0; i < BUCKETS / 2; i++) {
      const [a, b] = [2 * i, 2 * i + 1];
      this.lo[i] = Math.min(this.lo[a], this.lo[b]);
      this.hi[i] = Math.max(this.hi[a], this.hi[b]);
      const later = Number.isNaN(this.avg[b]) ? a : b;
      this.avg[i] = this.avg[later];
      this.avgX[i] = this.avgX[later];
    }
    this.lo.fill(Infinity, BUCKETS / 2);
    this.hi.fill(-Infinity, BUCKETS / 2);
    this.avg.fill(NaN, BUCKETS / 2);
  }
}

export class Series {
  constructor(label, colour) {
    this.label = label;
    this.colour = colour;
    // Every episode's return (for the moving mean's window) and the moving mean after it.
    this.y = [];
    this.avg = [];
    this.sum = 0;
    this.buckets = { steps: new Buckets(), episodes: new Buckets(), iterations: new Buckets() };
  }

  /** Adds episodes: returns, the env step at which each ended and its iteration. */
  add(returns, steps, iterations) {
    for (let i = 0; i < returns.length; i++) {
      this.y.push(returns[i]);
      this.sum += returns[i];
      const n = this.y.length;
      if (n > WINDOW) this.sum -= this.y[n - WINDOW - 1];
      const avg = this.sum / Math.min(n, WINDOW);
      this.avg.push(avg);
      this.buckets.steps.add(steps[i], returns[i], avg);
      this.buckets.episodes.add(n, returns[i], avg);
      this.buckets.iterations.add(iterations[i] + 1, returns[i], avg);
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
    const mode = xMode in { steps: 1, episodes: 1, iterations: 1 } ? xMode : 'steps';
    let xmax = 1, ymin = -150, ymax = SOLVED + 20;
    for (const s of this.series) {
      const B = s.buckets[mode];
      xmax = Math.max(xmax, B.xmax);
      for (let i = 0; i < BUCKETS; i++) {
        if (B.lo[i] < ymin) ymin = B.lo[i];
        if (B.hi[i] > ymax) ymax = B.hi[i];
      }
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
    const unit = { steps: 'env steps', episodes: 'episodes', iterations: 'iterations' }[mode];
    ctx.fillText(`${unit} (${xmax.toLocaleString()})`, w / 2 - 50, h - 8);
    ctx.setLineDash([6, 4]);
    ctx.strokeStyle = '#555';
    ctx.beginPath(); ctx.moveTo(pad.l, py(SOLVED)); ctx.lineTo(w - pad.r, py(SOLVED)); ctx.stroke();
    ctx.setLineDash([]);
    for (const s of this.series) {
      const B = s.buckets[mode];
      // Episodes: one min–max column per bucket; the selected run's stronger.
      ctx.globalAlpha = s === this.selected || this.series.length === 1 ? 0.45 : 0.15;
      ctx.fillStyle = s.colour;
      for (let i = 0; i < BUCKETS; i++) {
        if (B.hi[i] < B.lo[i]) continue;
        const x = px((i + 0.5) * B.width);
        ctx.fillRect(x - 0.75, py(B.hi[i]) - 1, 1.5, Math.max(2, py(B.lo[i]) - py(B.hi[i]) + 2));
      }
      ctx.globalAlpha = 1;
      ctx.strokeStyle = s.colour;
      ctx.lineWidth = s === this.selected ? 3 : 2;
      ctx.beginPath();
      let first = true;
      for (let i = 0; i < BUCKETS; i++) {
        if (Number.isNaN(B.avg[i])) continue;
        if (first) ctx.moveTo(px(B.avgX[i]), py(B.avg[i])); else ctx.lineTo(px(B.avgX[i]), py(B.avg[i]));
        first = false;
      }
      ctx.stroke();
    }
    // Legend.
    ctx.font = '11px sans-serif';
    let ly = pad.t + 26;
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
