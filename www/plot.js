// The live reward chart for up to six runs: each run's episode returns as faint min–max
// columns and the mean of its last 100 episodes as a line in the run's colour, the solved line
// (300, labelled at its end), a legend in a strip above the data; x is env steps, episodes or
// iterations. The threshold and the window of the mean are Rust's (`solvedThreshold()`,
// `solvedEpisodes()`), as in the runs table. One drawing routine (`render`) draws on the page's
// canvas (at its displayed size × devicePixelRatio), on a bigger canvas for the PNG export and on
// an SvgContext (www/svg.js) for the SVG export; `ghosts` are drawn behind the runs. The
// large-text (projector) toggle lives here too, as the chart's fonts follow it.
//
// Hand-made rather than uPlot: uPlot wants one x array shared by every series, but each run has
// its own x (env steps at which its episodes ended), so every update would re-join up to 600k
// points. Here each series keeps, per x mode, at most BUCKETS buckets of (min, max, last mean),
// updated as points arrive (O(new points)); when x outgrows the buckets their width doubles and
// pairs merge. A redraw touches buckets, not points, so it costs the same at 100k points per run
// as at 100 (`node scripts/bench_browser.mjs URL --plot` prints the figure).
import { solvedThreshold, solvedEpisodes } from './wasm.js';
import { SvgContext } from './svg.js';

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

const UNITS = { steps: 'env steps', episodes: 'episodes', iterations: 'iterations' };
const GHOST_LABEL = "dotted/faint: the study's mean over seeds";
const LARGE_KEY = 'walker-lab.large-text';
const plots = new WeakMap();

/** Sizes in CSS pixels for normal text and for large ("projector") text: font, line width factor, legend row, swatch. */
function theme(large) {
  const k = large ? 1.45 : 1;
  return { font: Math.round(11 * k), line: k, row: Math.round(16 * k), swatch: Math.round(16 * k) };
}

/** A round step (1, 2 or 5 × 10^k) giving about `n` ticks up to `max`. */
function tickStep(max, n) {
  const raw = max / n;
  const p = 10 ** Math.floor(Math.log10(raw));
  return [1, 2, 5, 10].map((m) => m * p).find((s) => s >= raw);
}
/** An x tick's label, in one unit for the whole axis (1,000s as k from 10k, millions as M from 2M). */
const tickLabel = (v, max) => (v === 0 ? '0' : max >= 2e6 ? `${+(v / 1e6).toFixed(2)}M` : max >= 1e4 ? `${+(v / 1e3).toFixed(1)}k` : v.toLocaleString());

/** Legend entries placed left to right from (x0, y0), wrapping at `maxW`: each with its box { x, y, w, h }. */
function layoutLegend(ctx, entries, x0, y0, maxW, t) {
  const items = [];
  let x = x0, y = y0;
  for (const e of entries) {
    const w = t.swatch + 5 + ctx.measureText(e.label).width;
    if (x > x0 && x + w > x0 + maxW) [x, y] = [x0, y + t.row];
    items.push({ ...e, x, y, w, h: t.row });
    x += w + t.font * 1.4;
  }
  return { items, bottom: items.length ? y + t.row : y0 };
}

function drawLegend(ctx, items, t, selected) {
  ctx.textAlign = 'left';
  for (const it of items) {
    const mid = it.y + it.h / 2;
    ctx.strokeStyle = it.colour;
    ctx.lineWidth = (it.series && it.series === selected ? 3 : 2) * t.line;
    if (it.ghost) { ctx.globalAlpha = 0.7; ctx.setLineDash([2 * t.line, 3 * t.line]); }
    ctx.beginPath(); ctx.moveTo(it.x, mid); ctx.lineTo(it.x + t.swatch, mid); ctx.stroke();
    ctx.setLineDash([]);
    ctx.globalAlpha = 1;
    ctx.fillStyle = '#333';
    ctx.fillText(it.label, it.x + t.swatch + 5, mid + t.font * 0.35);
  }
}

export class RewardPlot {
  /** The chart drawn on `canvas`, if one was made (for the page's buttons and its tests). */
  static of(canvas) { return plots.get(canvas) ?? null; }

  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.series = [];
    this.selected = null;
    this.dirty = true;
    /**
     * Reference curves drawn faintly behind the runs by the default drawBehind, each
     * { colour, x: { steps, episodes, iterations }, mean, lo, hi } (arrays of one length; lo and
     * hi, the band, may be left out). Empty until something fills it.
     */
    this.ghosts = [];
    /** When set, the legend ends with an entry for the ghosts (a dotted, faint line) saying `ghostLabel`. */
    this.showGhostLegend = false;
    this.ghostLabel = GHOST_LABEL;
    /** The last draw's ranges (xmax, ymin, ymax) and line width factor, for drawBehind. */
    this.view = null;
    /**
     * Where the last draw put things, in CSS pixels of the canvas: { width, height, font, data:
     * { x, y, w, h }, legend: [{ x, y, w, h, label }], solved: the 300 line's label box }.
     */
    this.layout = null;
    plots.set(canvas, this);
    // Sized by CSS (style.css gives #plot an aspect ratio and a width): drawn at the displayed
    // size × devicePixelRatio, so text stays crisp; a canvas without that keeps its own size.
    this.fits = typeof ResizeObserver !== 'undefined' && getComputedStyle(canvas).aspectRatio !== 'auto';
    if (this.fits) new ResizeObserver(() => { this.dirty = true; }).observe(canvas);
  }

  /** Redraws the canvas if something changed. */
  draw(xMode = 'steps') {
    if (!this.dirty) return;
    this.dirty = false;
    const { canvas, ctx } = this;
    let w = canvas.width, h = canvas.height, scale = 1;
    if (this.fits && canvas.clientWidth > 0) {
      [w, h] = [canvas.clientWidth, canvas.clientHeight];
      const dpr = window.devicePixelRatio || 1;
      const [pw, ph] = [Math.round(w * dpr), Math.round(h * dpr)];
      if (canvas.width !== pw || canvas.height !== ph) [canvas.width, canvas.height] = [pw, ph];
      scale = pw / w;
    }
    ctx.setTransform(scale, 0, 0, scale, 0, 0);
    this.layout = this.render(ctx, w, h, xMode);
  }

  /**
   * Draws the chart on any 2D context — the canvas, a bigger canvas for the PNG, an SvgContext —
   * in w × h units, in layers: background, grid and axes with the labelled 300 line; drawBehind
   * (the ghosts); the runs; the legend, in a strip above the data that wraps. Returns the layout.
   */
  render(ctx, w, h, xMode = 'steps') {
    const mode = xMode in UNITS ? xMode : 'steps';
    const t = theme(typeof document !== 'undefined' && !!document.body?.classList.contains('large-text'));
    let xmax = 1, ymin = -150, ymax = SOLVED + 20;
    for (const s of this.series) {
      const B = s.buckets[mode];
      xmax = Math.max(xmax, B.xmax);
      for (let i = 0; i < BUCKETS; i++) {
        if (B.lo[i] < ymin) ymin = B.lo[i];
        if (B.hi[i] > ymax) ymax = B.hi[i];
      }
    }
    ctx.font = `${t.font}px sans-serif`;
    const entries = this.series.map((s) => ({ label: s.label, colour: s.colour, series: s }));
    if (this.showGhostLegend) entries.push({ label: this.ghostLabel, colour: '#666', ghost: true });
    const legend = layoutLegend(ctx, entries, 8, 6, w - 16, t);
    const yTicks = [];
    for (let v = Math.ceil(ymin / 100) * 100; v <= ymax; v += 100) yTicks.push(v);
    const solvedText = `solved: ${SOLVED}`;
    const pad = {
      l: Math.ceil(Math.max(0, ...yTicks.map((v) => ctx.measureText(String(v)).width))) + 12,
      r: Math.ceil(ctx.measureText(solvedText).width) + 10,
      t: legend.bottom + 8,
      b: 2 * t.row + 4,
    };
    const data = { x: pad.l, y: pad.t, w: Math.max(10, w - pad.l - pad.r), h: Math.max(10, h - pad.t - pad.b) };
    const px = (v) => data.x + (v / xmax) * data.w;
    const py = (v) => data.y + data.h - ((v - ymin) / (ymax - ymin)) * data.h;
    this.view = { xmax, ymin, ymax, line: t.line };

    ctx.globalAlpha = 1;
    ctx.setLineDash([]);
    ctx.fillStyle = '#fff';
    ctx.fillRect(0, 0, w, h);
    const solved = this.#drawAxes(ctx, { data, px, py, xmax, yTicks, solvedText, mode, w, h, t });
    this.drawBehind(ctx, px, py, mode);
    this.#drawRuns(ctx, px, py, mode, t);
    drawLegend(ctx, legend.items, t, this.selected);
    const box = ({ x, y, w: bw, h: bh }) => ({ x, y, w: bw, h: bh });
    return { width: w, height: h, font: t.font, data, legend: legend.items.map((it) => ({ ...box(it), label: it.label })), solved };
  }

  /**
   * The layer between the axes and the runs. By default each of `ghosts` as a faint band (lo…hi)
   * and a dotted mean in its colour, cut to the chart's ranges (`view`); replace it to draw
   * something else there. `px`, `py` map data to the context's units; `mode` is the x mode.
   */
  drawBehind(ctx, px, py, mode) {
    const { xmax, ymin, ymax, line } = this.view;
    const y = (v) => py(Math.min(ymax, Math.max(ymin, v)));
    for (const g of this.ghosts) {
      const xs = g.x?.[mode];
      if (!xs) continue;
      let n = 0;
      while (n < xs.length && xs[n] <= xmax) n++;
      if (n < 2) continue;
      ctx.fillStyle = ctx.strokeStyle = g.colour;
      if (g.lo && g.hi) {
        ctx.globalAlpha = 0.1;
        ctx.beginPath();
        for (let i = 0; i < n; i++) (i ? ctx.lineTo : ctx.moveTo).call(ctx, px(xs[i]), y(g.hi[i]));
        for (let i = n - 1; i >= 0; i--) ctx.lineTo(px(xs[i]), y(g.lo[i]));
        ctx.closePath();
        ctx.fill();
      }
      ctx.globalAlpha = 0.6;
      ctx.lineWidth = 1.5 * line;
      ctx.setLineDash([2 * line, 3 * line]);
      ctx.beginPath();
      for (let i = 0; i < n; i++) (i ? ctx.lineTo : ctx.moveTo).call(ctx, px(xs[i]), y(g.mean[i]));
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.globalAlpha = 1;
    }
  }

  /** Grid, y and x labels, the x unit, and the dashed 300 line labelled at its right end; returns that label's box. */
  #drawAxes(ctx, { data, px, py, xmax, yTicks, solvedText, mode, w, h, t }) {
    const right = data.x + data.w, bottom = data.y + data.h;
    ctx.lineWidth = 1;
    ctx.strokeStyle = '#ddd';
    ctx.fillStyle = '#333';
    ctx.textAlign = 'right';
    for (const v of yTicks) {
      ctx.beginPath(); ctx.moveTo(data.x, py(v)); ctx.lineTo(right, py(v)); ctx.stroke();
      ctx.fillText(String(v), data.x - 6, py(v) + t.font * 0.35);
    }
    ctx.textAlign = 'center';
    const step = tickStep(xmax, Math.max(2, Math.floor(data.w / (t.font * 8))));
    for (let v = 0; v <= xmax; v += step) {
      ctx.beginPath(); ctx.moveTo(px(v), bottom); ctx.lineTo(px(v), bottom + 4); ctx.stroke();
      ctx.fillText(tickLabel(v, xmax), px(v), bottom + 4 + t.font);
    }
    ctx.fillText(`${UNITS[mode]} (${xmax.toLocaleString()})`, data.x + data.w / 2, h - 5);
    ctx.strokeStyle = '#999';
    ctx.beginPath(); ctx.moveTo(data.x, data.y); ctx.lineTo(data.x, bottom); ctx.lineTo(right, bottom); ctx.stroke();
    ctx.strokeStyle = '#555';
    ctx.lineWidth = t.line;
    ctx.setLineDash([6 * t.line, 4 * t.line]);
    ctx.beginPath(); ctx.moveTo(data.x, py(SOLVED)); ctx.lineTo(right, py(SOLVED)); ctx.stroke();
    ctx.setLineDash([]);
    ctx.textAlign = 'left';
    ctx.fillText(solvedText, right + 5, py(SOLVED) + t.font * 0.35);
    return { x: right + 5, y: py(SOLVED) - t.font * 0.65, w: ctx.measureText(solvedText).width, h: t.font };
  }

  /** Each run: its episodes as min–max columns and its moving mean as a line; the selected run stronger and on top. */
  #drawRuns(ctx, px, py, mode, t) {
    for (const s of [...this.series.filter((r) => r !== this.selected), ...this.series.filter((r) => r === this.selected)]) {
      const B = s.buckets[mode];
      ctx.globalAlpha = s === this.selected || this.series.length === 1 ? 0.45 : 0.15;
      ctx.fillStyle = s.colour;
      for (let i = 0; i < BUCKETS; i++) {
        if (B.hi[i] < B.lo[i]) continue;
        const x = px((i + 0.5) * B.width);
        ctx.fillRect(x - 0.75, py(B.hi[i]) - 1, 1.5, Math.max(2, py(B.lo[i]) - py(B.hi[i]) + 2));
      }
      ctx.globalAlpha = 1;
      ctx.strokeStyle = s.colour;
      ctx.lineWidth = (s === this.selected ? 3 : 2) * t.line;
      ctx.beginPath();
      let first = true;
      for (let i = 0; i < BUCKETS; i++) {
        if (Number.isNaN(B.avg[i])) continue;
        if (first) ctx.moveTo(px(B.avgX[i]), py(B.avg[i])); else ctx.lineTo(px(B.avgX[i]), py(B.avg[i]));
        first = false;
      }
      ctx.stroke();
    }
  }

  /** The size a saved chart is drawn at: the displayed one, at least 840 units wide. */
  #exportSize() {
    const { width, height } = this.layout ?? this.canvas;
    const w = Math.max(840, Math.round(width));
    return { w, h: Math.round((w * height) / width) };
  }

  /** The chart as an SVG document: the same drawing, through SvgContext (www/svg.js). */
  toSvg(xMode = 'steps') {
    const { w, h } = this.#exportSize();
    const svg = new SvgContext(w, h);
    this.render(svg, w, h, xMode);
    return svg.toString();
  }

  /** The chart as a PNG blob, drawn afresh at `scale` × its export size. */
  toPng(xMode = 'steps', scale = 2) {
    const { w, h } = this.#exportSize();
    const c = document.createElement('canvas');
    [c.width, c.height] = [w * scale, h * scale];
    const ctx = c.getContext('2d');
    ctx.setTransform(scale, 0, 0, scale, 0, 0);
    this.render(ctx, w, h, xMode);
    return new Promise((resolve, reject) => c.toBlob((b) => (b ? resolve(b) : reject(new Error('the canvas gave no PNG'))), 'image/png'));
  }
}

/** Downloads `plot` as walker-lab-rewards.png or walker-lab-rewards.svg (`format`), with x in `xMode`. */
export async function savePlot(plot, format, xMode) {
  const blob = format === 'svg' ? new Blob([plot.toSvg(xMode)], { type: 'image/svg+xml' }) : await plot.toPng(xMode);
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = `walker-lab-rewards.${format}`;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}

/**
 * The "Large text" button (projector mode): toggles `large-text` on <body> — bigger fonts
 * everywhere, the chart's too, thicker lines — remembered in localStorage; `onChange(on)` after
 * each change (the page redraws the chart).
 */
export function largeTextToggle(button, onChange, forced = null) {
  const set = (on, remember) => {
    document.body.classList.toggle('large-text', on);
    button.setAttribute('aria-pressed', String(on));
    if (remember) {
      try { localStorage.setItem(LARGE_KEY, on ? '1' : '0'); } catch { /* storage refused: not remembered */ }
    }
    onChange?.(on);
  };
  let saved = null;
  try { saved = localStorage.getItem(LARGE_KEY); } catch { /* storage refused: normal text */ }
  set(forced ?? saved === '1', false);
  button.addEventListener('click', () => set(!document.body.classList.contains('large-text'), true));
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
