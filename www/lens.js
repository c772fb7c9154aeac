// The λ lens: what λ does to the advantages the selected run learns from, on the rollout its
// worker last learned from. The worker posts what GAE read (Trainer.lensBatch()); everything on
// these plots is computed by Rust's `Lens` (the trainer's own compute_gae), none of it here:
// - over time, one env's stretch: the reward r_t, the critic's V(s_t) and the TD error δ_t; under
//   it the advantage Â_t at the run's λ and at the λ of the slider, with λ = 0 (one-step TD) and
//   λ = 1 (Monte Carlo) faint;
// - over λ ∈ [0, 1] for the whole batch: the advantages' variance and their correlation with
//   λ = 1's, the run's λ and the slider's marked.
import { Lens } from './wasm.js';

const POINTS = 51; // λ values in the sweep

/** The lens's plots and slider; `update(run)` when the selected run posts a rollout, `draw()` on a drag. */
export class LensView {
  #lens = null;
  #run = null;
  /** The run the slider was last put at the λ of (on its first rollout after being selected). */
  #sliderRun = null;

  /** `els`: { time, sweep: canvases; slider: input[type=range]; value, status: elements } */
  constructor(els) {
    this.els = els;
    els.slider.addEventListener('input', () => this.draw());
    this.draw();
  }

  /** The λ the slider is at. */
  get lambda() { return Number(this.els.slider.value); }

  /** The iteration whose rollout is shown (null: none yet). */
  get iteration() { return this.#lens?.iteration ?? null; }

  /** Shows `run`'s latest rollout (run.lens, JSON), or says why there is none. */
  update(run) {
    this.#run = run;
    this.#lens?.free();
    this.#lens = null;
    if (run?.lens) {
      try {
        this.#lens = new Lens(run.lens);
      } catch (e) {
        this.els.status.textContent = `the rollout could not be read: ${e.message ?? e}`;
      }
    }
    // A newly selected run: the slider starts at its λ.
    if (this.#lens && this.#sliderRun !== run) {
      this.els.slider.value = String(Math.round(this.#lens.lambda * 100) / 100);
      this.#sliderRun = run;
    }
    this.draw();
  }

  draw() {
    const { time, sweep, value, status } = this.els;
    value.textContent = this.lambda.toFixed(2);
    const lens = this.#lens;
    if (!lens) {
      blank(time, this.#run ? (this.#run.cfg.algo === 'q-learning' ? 'Q-learning has no λ: select an A2C or PPO run' : 'waiting for the run\'s next iteration…') : 'no run selected: start one (or click a row)');
      blank(sweep, '');
      if (this.#run?.cfg.algo !== 'q-learning') status.textContent = '';
      return;
    }
    const s = lens.stretch(0, this.lambda);
    const w = lens.sweep(POINTS);
    status.textContent = `${this.#run.series.label}: the rollout of iteration ${lens.iteration + 1}, ${lens.envs} env${lens.envs > 1 ? 's' : ''} × ${lens.steps} steps (env 1 shown), γ ${lens.gamma.toFixed(3)}, run's λ ${lens.lambda.toFixed(2)}; rewards and values as the learner sees them`;
    drawTime(time, s, this.lambda, lens.lambda, this.#run.series.colour);
    drawSweep(sweep, w, this.lambda, lens.lambda, this.#run.series.colour);
  }
}

function blank(canvas, text) {
  const ctx = canvas.getContext('2d');
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  ctx.fillStyle = '#666';
  ctx.font = '12px sans-serif';
  ctx.fillText(text, 12, canvas.height / 2);
}

/** Lines of `series` ([{ ys, colour, width, alpha, dash, label }]) over x = index, in a panel. */
function panel(ctx, box, series, title) {
  let lo = Infinity, hi = -Infinity;
  for (const { ys } of series) for (const y of ys) if (Number.isFinite(y)) { lo = Math.min(lo, y); hi = Math.max(hi, y); }
  if (!(hi > lo)) { lo -= 1; hi += 1; }
  const n = series[0].ys.length;
  const px = (i) => box.x + (i / Math.max(1, n - 1)) * box.w;
  const py = (v) => box.y + box.h - ((v - lo) / (hi - lo)) * box.h;
  ctx.strokeStyle = '#ccc';
  ctx.lineWidth = 1;
  ctx.beginPath(); ctx.moveTo(box.x, py(0)); ctx.lineTo(box.x + box.w, py(0)); ctx.stroke();
  ctx.fillStyle = '#333';
  ctx.font = '11px sans-serif';
  ctx.fillText(title, box.x, box.y - 4);
  ctx.fillText(hi.toPrecision(2), 2, box.y + 9);
  ctx.fillText(lo.toPrecision(2), 2, box.y + box.h);
  let lx = box.x + ctx.measureText(title).width + 14;
  for (const s of series) {
    ctx.globalAlpha = s.alpha ?? 1;
    ctx.strokeStyle = s.colour;
    ctx.lineWidth = s.width ?? 1.5;
    ctx.setLineDash(s.dash ?? []);
    ctx.beginPath();
    s.ys.forEach((y, i) => (i ? ctx.lineTo(px(i), py(y)) : ctx.moveTo(px(i), py(y))));
    ctx.stroke();
    ctx.beginPath(); ctx.moveTo(lx, box.y - 8); ctx.lineTo(lx + 14, box.y - 8); ctx.stroke();
    ctx.setLineDash([]);
    ctx.globalAlpha = 1;
    ctx.fillText(s.label, lx + 17, box.y - 4);
    lx += 17 + ctx.measureText(s.label).width + 12;
  }
}

function drawTime(canvas, s, lambda, runLambda, colour) {
  const ctx = canvas.getContext('2d');
  const W = canvas.width, H = canvas.height;
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, W, H);
  const box = (i) => ({ x: 40, y: 18 + i * (H / 2), w: W - 50, h: H / 2 - 34 });
  panel(ctx, box(0), [
    { ys: s.rewards, colour: '#888', label: 'r_t' },
    { ys: s.values, colour: '#1f77b4', label: 'V(s_t)' },
    { ys: s.tdErrors, colour: '#d62728', width: 1, alpha: 0.7, label: 'δ_t (TD error)' },
  ], 'one env over time:');
  panel(ctx, box(1), [
    { ys: s.tdErrors, colour: '#999', width: 1, alpha: 0.5, label: 'λ = 0' },
    { ys: s.monteCarlo, colour: '#555', width: 1, alpha: 0.5, dash: [4, 3], label: 'λ = 1' },
    { ys: s.atRun, colour, width: 2, label: `run's λ ${runLambda.toFixed(2)}` },
    { ys: s.atLambda, colour: '#000', width: 1.5, dash: [6, 3], label: `slider λ ${lambda.toFixed(2)}` },
  ], 'advantage Â_t:');
  // Where episodes ended: a tick under the lower panel.
  const b = box(1);
  ctx.fillStyle = '#b00020';
  s.ended.forEach((e, i) => { if (e) ctx.fillRect(b.x + (i / Math.max(1, s.ended.length - 1)) * b.w - 1, b.y + b.h + 4, 2, 6); });
}

function drawSweep(canvas, w, lambda, runLambda, colour) {
  const ctx = canvas.getContext('2d');
  const W = canvas.width, H = canvas.height;
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, W, H);
  const half = W / 2;
  const plots = [
    { ys: w.variance.map((v) => Math.log10(Math.max(v, 1e-12))), title: 'variance of Â over the batch (log scale)', log: true },
    { ys: w.correlation, title: 'correlation of Â with λ = 1', lo: Math.min(0, ...w.correlation.filter(Number.isFinite)), hi: 1 },
  ];
  plots.forEach((p, k) => {
    const box = { x: k * half + 40, y: 20, w: half - 54, h: H - 44 };
    const hi = p.hi ?? Math.max(...p.ys.filter(Number.isFinite), 1e-9);
    const lo = p.lo ?? Math.min(...p.ys.filter(Number.isFinite));
    const tick = (v) => (p.log ? (10 ** v).toPrecision(2) : v.toPrecision(2));
    const px = (l) => box.x + l * box.w;
    const py = (v) => box.y + box.h - ((v - lo) / (hi - lo || 1)) * box.h;
    ctx.fillStyle = '#333';
    ctx.font = '11px sans-serif';
    ctx.fillText(p.title, box.x, 12);
    ctx.fillText(tick(hi), k * half + 2, box.y + 9);
    ctx.fillText(tick(lo), k * half + 2, box.y + box.h);
    ctx.fillText('λ: 0', box.x, H - 6);
    ctx.fillText('1', box.x + box.w - 6, H - 6);
    ctx.strokeStyle = '#333';
    ctx.lineWidth = 2;
    ctx.beginPath();
    p.ys.forEach((y, i) => (i ? ctx.lineTo(px(w.lambdas[i]), py(y)) : ctx.moveTo(px(w.lambdas[i]), py(y))));
    ctx.stroke();
    ctx.lineWidth = 2;
    ctx.strokeStyle = colour;
    ctx.beginPath(); ctx.moveTo(px(runLambda), box.y); ctx.lineTo(px(runLambda), box.y + box.h); ctx.stroke();
    ctx.lineWidth = 1;
    ctx.strokeStyle = '#000';
    ctx.setLineDash([6, 3]);
    ctx.beginPath(); ctx.moveTo(px(lambda), box.y); ctx.lineTo(px(lambda), box.y + box.h); ctx.stroke();
    ctx.setLineDash([]);
  });
}
