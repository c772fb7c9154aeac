// The study on the page: its two buttons (the λ sweep, the comparison of the three algorithms),
// and what the full study found, from www/study.json (written by `walker-lab study-data` from
// the report's committed runs, never by hand): each live run's ghost — the study's mean and
// min–max band over seeds for its algorithm, preset and λ, behind its curve — and a panel of the
// final evaluation against λ for A2C and PPO, with where the live runs stand on it.
import { studyLambdas, solvedThreshold } from './wasm.js';
import { knobFields, short } from './form.js';

/** The study's comparison: every algorithm on the same seed. */
const STUDY_ALGOS = ['q-learning', 'a2c', 'ppo'];
const SOLVED = solvedThreshold();

/** The study's λ sweep: fresh agents of `cfg`'s algorithm, one per λ of the study (from Rust). */
export function sweep(runs, cfg, report) {
  const knob = knobFields(cfg.algo).lambda;
  if (knob === null) {
    report.error(`the study's λ sweep is for the algorithms with a λ (${cfg.algo} has none): pick another`);
    return;
  }
  const lambdas = [...studyLambdas()].map(short); // as written, should Rust hold them as f32
  runs.stopAll();
  for (const lambda of lambdas) runs.start({ ...cfg, overrides: { ...cfg.overrides, [knob]: lambda } });
  report.info(`the study's λ sweep: ${lambdas.length} fresh ${cfg.algo} agents`);
}

/** The study's comparison: each algorithm's preset on `cfg`'s seed and terrain. */
export function compare(runs, cfg, report) {
  runs.stopAll();
  for (const algo of STUDY_ALGOS) runs.start({ ...cfg, algo, overrides: {} });
  report.info("the study's comparison: Q-learning, A2C and PPO on the same seed");
}

/** The study's data, or null and why (the page works without it). */
export async function loadStudy(url = 'www/study.json') {
  try {
    const r = await fetch(url);
    if (!r.ok) throw new Error(`${r.status} ${r.statusText}`);
    const data = await r.json();
    if (!Array.isArray(data.curves) || !Array.isArray(data.finals)) throw new Error('no curves or finals in it');
    return { data, why: null };
  } catch (e) {
    return { data: null, why: `${url}: ${e.message ?? e}` };
  }
}

/** The swept value of a run: its λ, or Q-learning's α (from the config its worker reported). */
function sweptValue(run) {
  const { lambda, lr } = knobFields(run.cfg.algo);
  const v = run.config?.[lambda ?? lr];
  return typeof v === 'number' ? v : null;
}

const same = (a, b) => Math.abs(a - b) < 1e-6;

/** The study's entry (a curve or a final) for `run`: same algorithm, preset, terrain and swept value. */
function entryFor(list, run) {
  const v = sweptValue(run);
  if (v === null) return null;
  return list.find((e) => e.algo === run.cfg.algo && e.preset === run.cfg.preset && e.hardcore === !!run.cfg.hardcore && same(e.value, v)) ?? null;
}

/** The chart's ghosts for `runs` (RewardPlot.ghosts: x per mode, mean, lo, hi, colour). */
export function ghostsFor(data, runs) {
  if (!data) return [];
  const out = [];
  for (const run of runs) {
    const c = entryFor(data.curves, run);
    if (!c) continue;
    const it = c.points.map((p) => p[0]);
    const x = { iterations: it };
    if (c.steps_per_iteration) x.steps = it.map((i) => i * c.steps_per_iteration);
    if (c.algo === 'q-learning') x.episodes = it; // its iterations are episodes
    out.push({ colour: run.series.colour, x, mean: c.points.map((p) => p[1]), lo: c.points.map((p) => p[2]), hi: c.points.map((p) => p[3]), of: run });
  }
  return out;
}

/**
 * The panel "what the full study found": for A2C and PPO, each λ's final evaluation (mean over
 * seeds, a 95% interval), the tuned preset's (◆), and each live run of the same algorithm at its
 * λ with the mean of its last 100 training episodes (○ in its colour).
 */
export function drawFindings(canvas, data, runs) {
  const ctx = canvas.getContext('2d');
  const W = canvas.width, H = canvas.height;
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, W, H);
  ctx.font = '11px sans-serif';
  if (!data) return;
  const [ymin, ymax] = [-200, 350];
  const pw = W / 2;
  for (const [k, algo] of ['a2c', 'ppo'].entries()) {
    const pad = { l: k * pw + 36, r: (1 - k) * pw + 14, t: 18, b: 22 };
    // The study's λs evenly spaced (0.9 … 0.99 would crowd on a linear axis); other λs between.
    const ls = [...studyLambdas()];
    const slot = (l) => {
      if (l <= ls[0]) return (l - ls[0]) / (ls[1] - ls[0]);
      const i = Math.min(ls.length - 2, ls.findIndex((v, j) => l <= ls[j + 1]));
      return i + (l - ls[i]) / (ls[i + 1] - ls[i]);
    };
    const px = (l) => pad.l + ((slot(l) + 0.5) / ls.length) * (W - pad.l - pad.r);
    const py = (v) => H - pad.b - ((Math.min(ymax, Math.max(ymin, v)) - ymin) / (ymax - ymin)) * (H - pad.t - pad.b);
    ctx.fillStyle = '#333';
    ctx.fillText(`${algo.toUpperCase()}: final evaluation against λ`, pad.l, 11);
    ctx.strokeStyle = '#ddd';
    for (let v = -200; v <= ymax; v += 100) {
      ctx.beginPath(); ctx.moveTo(pad.l, py(v)); ctx.lineTo(W - pad.r, py(v)); ctx.stroke();
      ctx.fillText(String(v), pad.l - 32, py(v) + 4);
    }
    ctx.setLineDash([5, 3]);
    ctx.strokeStyle = '#555';
    ctx.beginPath(); ctx.moveTo(pad.l, py(SOLVED)); ctx.lineTo(W - pad.r, py(SOLVED)); ctx.stroke();
    ctx.setLineDash([]);
    const finals = data.finals.filter((f) => f.algo === algo && !f.hardcore);
    for (const f of finals) {
      const x = px(f.value);
      ctx.strokeStyle = ctx.fillStyle = f.preset === 'paper' ? '#333' : '#2b2540';
      if (f.ci95 !== null) {
        ctx.beginPath(); ctx.moveTo(x, py(f.mean - f.ci95)); ctx.lineTo(x, py(f.mean + f.ci95)); ctx.stroke();
      }
      ctx.beginPath();
      if (f.preset === 'paper') ctx.arc(x, py(f.mean), 3.5, 0, 2 * Math.PI);
      else { ctx.moveTo(x, py(f.mean) - 6); ctx.lineTo(x + 6, py(f.mean)); ctx.lineTo(x, py(f.mean) + 6); ctx.lineTo(x - 6, py(f.mean)); ctx.closePath(); }
      ctx.fill();
      if (f.preset === 'paper') { ctx.fillStyle = '#666'; ctx.fillText(String(f.value), x - 9, H - 8); }
    }
    for (const run of runs) {
      const v = sweptValue(run), n = run.series.avg.length;
      if (run.cfg.algo !== algo || v === null || n === 0) continue;
      ctx.strokeStyle = run.series.colour;
      ctx.lineWidth = 2;
      ctx.beginPath(); ctx.arc(px(v), py(run.series.avg[n - 1]), 6, 0, 2 * Math.PI); ctx.stroke();
      ctx.lineWidth = 1;
    }
  }
}
