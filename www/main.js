// The playground page: DOM wiring, the training worker, the live chart and the viewer's frame
// loop. No RL maths here — configs are validated by the same Rust code as the CLI, training runs
// in www/worker.js, and the scene is built and drawn by Rust (www/view.js: wgpu, WebGPU or
// WebGL2). `?renderer=webgl2` or `?renderer=canvas2d` forces a fallback.
import init, { Viewer, knobs, validateConfig, gaeWeights } from './pkg/walker_lab.js';
import { COLOURS, RewardPlot, Series, drawWeights } from './plot.js';
import { createRenderer } from './view.js';

const $ = (id) => document.getElementById(id);
const PRETRAINED = 'www/pretrained/ppo-tuned.json';

await init();

// ---------- the form: fields, ranges, validation, the URL ----------

const params = new URLSearchParams(location.search);
for (const id of ['algo', 'preset', 'lambda', 'lr', 'gamma', 'seed']) if (params.has(id)) $(id).value = params.get(id);
$('hardcore').checked = params.get('hardcore') === '1';

/** The config field behind each form field, for the current algorithm. */
function fieldName(id) {
  const q = $('algo').value === 'q-learning';
  return { lambda: 'lambda', lr: q ? 'alpha' : 'actor_lr', gamma: 'gamma' }[id];
}

function describeKnobs() {
  const algo = $('algo').value;
  const table = Object.fromEntries(JSON.parse(knobs(algo)).map((k) => [k.name, k]));
  const q = algo === 'q-learning';
  $('lambda').disabled = q;
  $('lr-label').textContent = q ? 'α (learning rate)' : 'learning rate (actor)';
  for (const id of ['lambda', 'lr', 'gamma']) {
    const k = table[fieldName(id)];
    const box = document.querySelector(`[data-knob="${id}"] .range`);
    if (!k) { box.textContent = 'Q-learning has no λ'; continue; }
    const lo = k.min_inclusive ? '[' : '(', hi = k.max_inclusive ? ']' : ')';
    const preset = $('preset').value;
    // Presets hold f32 values: show them as the short decimals they were written as.
    const def = Number(Number(k[preset]).toPrecision(6));
    box.textContent = `in ${lo}${k.min}, ${k.max}${hi}; default ${def} (${preset})`;
    if (!params.has(id) && document.activeElement !== $(id)) $(id).placeholder = String(def);
  }
  redrawWeights();
}

function showError(id, message) {
  const el = id ? document.querySelector(`[data-knob="${id}"] .err`) : $('form-error');
  el.textContent = message;
  if (!id) el.className = 'err';
}

/** A note under the form that is not an error (what a button did). */
function showInfo(message) {
  $('form-error').textContent = message;
  $('form-error').className = 'info';
}

function clearErrors() {
  document.querySelectorAll('.err').forEach((e) => (e.textContent = ''));
}

/** The form as config overrides, validated by Rust; null (with messages shown) if invalid. */
function readForm() {
  clearErrors();
  const algo = $('algo').value, preset = $('preset').value;
  const overrides = {};
  let ok = true;
  for (const id of ['lambda', 'lr', 'gamma']) {
    if ($(id).disabled) continue;
    const text = $(id).value.trim();
    if (text === '') continue; // the preset's default
    const v = Number(text);
    if (!Number.isFinite(v)) { showError(id, `"${text}" is not a number`); ok = false; continue; }
    overrides[fieldName(id)] = v;
  }
  const seedText = $('seed').value.trim() || '1';
  const seed = Number(seedText);
  if (!Number.isInteger(seed) || seed < 0) { showError('seed', 'the seed must be a whole number ≥ 0'); ok = false; }
  if (!ok) return null;
  try {
    validateConfig(algo, preset, JSON.stringify(overrides));
  } catch (e) {
    const msg = String(e.message ?? e);
    const id = ['lambda', 'lr', 'gamma'].find((i) => msg.includes(fieldName(i) ?? '\u0000'));
    showError(id ?? null, msg);
    return null;
  }
  return { algo, preset, overrides, seed, hardcore: $('hardcore').checked };
}

function saveUrl() {
  const p = new URLSearchParams();
  for (const id of ['algo', 'preset', 'lambda', 'lr', 'gamma', 'seed']) if ($(id).value.trim() !== '') p.set(id, $(id).value.trim());
  if ($('hardcore').checked) p.set('hardcore', '1');
  if (params.get('run') === '1') p.set('run', '1');
  history.replaceState(null, '', `${location.pathname}?${p}`);
}

function redrawWeights() {
  const q = $('algo').value === 'q-learning';
  const lambda = Number($('lambda').value || $('lambda').placeholder);
  const gamma = Number($('gamma').value || $('gamma').placeholder);
  if (q || !(lambda >= 0 && lambda <= 1) || !(gamma > 0 && gamma <= 1)) return;
  drawWeights($('weights'), gaeWeights(gamma, lambda, 50));
}

for (const id of ['algo', 'preset']) $(id).addEventListener('change', () => { params.delete('lambda'); params.delete('lr'); params.delete('gamma'); describeKnobs(); saveUrl(); });
for (const id of ['lambda', 'lr', 'gamma', 'seed', 'hardcore']) $(id).addEventListener('input', () => { redrawWeights(); saveUrl(); });
describeKnobs();

// ---------- runs: one worker each, up to six side by side ----------

const MAX_RUNS = 6;
const STUDY_LAMBDAS = [0.5, 0.7, 0.9, 0.95, 0.97, 0.99];
const plot = new RewardPlot($('plot'));
const runs = [];
let selected = null;

/** Configs hold f32 values: show them as the short decimals they were written as. */
const short = (v) => (v === undefined || v === null ? '–' : Number(Number(v).toPrecision(6)));

function label(cfg) {
  const l = cfg.overrides.lambda !== undefined ? `, λ ${cfg.overrides.lambda}` : '';
  return `${cfg.algo} (${cfg.preset})${l}, seed ${cfg.seed}${cfg.hardcore ? ', hardcore' : ''}`;
}

function select(run) {
  selected = run;
  plot.selected = run?.series ?? null;
  plot.dirty = true;
  $('apply').disabled = !run;
  $('pause').disabled = !run;
  $('pause').textContent = run?.paused ? 'Resume' : 'Pause';
  $('csv').disabled = !run;
  $('save').disabled = !run?.policy;
  if ($('watch').value === 'run') watchSelected();
  updateStats();
}

function stopAll() {
  for (const r of runs) r.worker.terminate();
  runs.length = 0;
  plot.series = [];
  select(null);
}

function startRun(cfg) {
  if (runs.length >= MAX_RUNS) {
    showError(null, `at most ${MAX_RUNS} runs at once: remove one (✕ in the table) or press Stop all`);
    return null;
  }
  const colour = COLOURS.find((c) => !runs.some((r) => r.series.colour === c)) ?? COLOURS[0];
  const run = {
    cfg, steps: 0, iteration: 0, episodes: 0, seconds: 0, sps: 0, paused: false, policy: null,
    csv: ['episode,global_step,iteration,return,length,fell'], firstMax300: null, firstMean300: null, recent: [],
    series: new Series(label(cfg), colour),
    worker: new Worker(new URL('./worker.js', import.meta.url), { type: 'module' }),
  };
  run.worker.onmessage = (ev) => onMessage(run, ev.data);
  run.worker.onerror = (e) => showError(null, `worker: ${e.message}`);
  run.worker.postMessage({ type: 'start', ...cfg });
  runs.push(run);
  plot.series.push(run.series);
  select(run);
  return run;
}

function onMessage(run, m) {
  if (!runs.includes(run)) return;
  if (m.type === 'progress') onProgress(run, m);
  else if (m.type === 'started') {
    run.policy = m.policy;
    if (run === selected) select(run);
  } else if (m.type === 'set') {
    const c = m.config;
    if (c.lambda !== undefined) run.cfg = { ...run.cfg, overrides: { ...run.cfg.overrides, lambda: short(c.lambda) } };
    run.series.label = label(run.cfg);
    showInfo(`applied to ${run.series.label}: λ ${short(c.lambda)}, learning rate ${short(c.actor_lr ?? c.alpha)}, γ ${short(c.gamma)}`);
    plot.dirty = true;
  } else if (m.type === 'error') showError(null, `${run.series.label}: ${m.where}: ${m.message}`);
}

function onProgress(run, m) {
  run.steps = m.globalStep;
  run.iteration = m.iteration;
  run.seconds += m.sliceSeconds;
  run.sps = run.steps / Math.max(run.seconds, 1e-9);
  run.series.add(m.returns, m.steps, m.episodeIterations);
  for (let i = 0; i < m.returns.length; i++) {
    run.episodes += 1;
    run.csv.push(`${run.episodes - 1},${m.steps[i]},${m.episodeIterations[i]},${m.returns[i]},${m.lengths[i]},${m.fell[i]}`);
    run.recent.push(m.returns[i]);
    if (run.recent.length > 100) run.recent.shift();
    if (run.firstMean300 === null && run.recent.length === 100 && run.recent.reduce((a, b) => a + b, 0) / 100 >= 300) run.firstMean300 = m.episodeIterations[i];
  }
  for (const itm of m.iterations) {
    if (run.firstMax300 === null && itm.episodic_return_max !== null && itm.episodic_return_max >= 300) run.firstMax300 = itm.iteration;
  }
  if (m.policy) {
    run.policy = m.policy;
    $('save').disabled = !selected?.policy;
    if (run === selected && $('watch').value === 'run') watchSelected();
  }
  plot.dirty = true;
  statsDirty = true;
}

let statsDirty = true;
function updateStats() {
  statsDirty = false;
  const it = (v) => (v === null ? '–' : String(v));
  const rows = runs.map((r, i) => `<tr class="${r === selected ? 'sel' : ''}" data-i="${i}">
    <td><span class="swatch" style="background:${r.series.colour}"></span>${r.series.label}</td>
    <td>${r.steps.toLocaleString()}</td><td>${r.iteration}</td><td>${r.episodes}</td>
    <td>${Math.round(r.sps).toLocaleString()}</td><td>${r.seconds.toFixed(1)}</td>
    <td>${it(r.firstMax300)}</td><td>${it(r.firstMean300)}</td>
    <td><button type="button" data-remove="${i}" title="stop and remove this run">✕</button></td></tr>`);
  $('stats').innerHTML = `<thead><tr><th>run (click to select)</th><th>env steps</th><th>iterations</th><th>episodes</th>
    <th>env steps/s</th><th>training s</th><th>300 by the study's rule (iteration)</th><th>300 by the 100-episode mean (iteration)</th><th></th></tr></thead>
    <tbody>${rows.join('') || '<tr><td colspan="9">no run yet: press Start</td></tr>'}</tbody>`;
}

$('stats').addEventListener('click', (ev) => {
  const rm = ev.target.closest('[data-remove]');
  if (rm) {
    const run = runs[Number(rm.dataset.remove)];
    run.worker.terminate();
    runs.splice(runs.indexOf(run), 1);
    plot.series.splice(plot.series.indexOf(run.series), 1);
    select(runs[runs.length - 1] ?? null);
    return;
  }
  const row = ev.target.closest('tr[data-i]');
  if (row) select(runs[Number(row.dataset.i)]);
});

$('start').addEventListener('click', () => {
  const cfg = readForm();
  if (!cfg) return;
  saveUrl();
  startRun(cfg);
});

$('stop').addEventListener('click', stopAll);

$('sweep').addEventListener('click', () => {
  const cfg = readForm();
  if (!cfg) return;
  if (cfg.algo === 'q-learning') {
    showError(null, "the study's λ sweep is for A2C and PPO (Q-learning has no λ): pick one of them");
    return;
  }
  stopAll();
  for (const lambda of STUDY_LAMBDAS) startRun({ ...cfg, overrides: { ...cfg.overrides, lambda } });
  showInfo(`the study's λ sweep: ${STUDY_LAMBDAS.length} fresh ${cfg.algo} agents, one worker each`);
});

$('compare').addEventListener('click', () => {
  const cfg = readForm();
  if (!cfg) return;
  stopAll();
  for (const algo of ['q-learning', 'a2c', 'ppo']) startRun({ ...cfg, algo, overrides: {} });
  showInfo("the study's comparison: Q-learning, A2C and PPO on the same seed");
});

$('pause').addEventListener('click', () => {
  if (!selected) return;
  selected.paused = !selected.paused;
  selected.worker.postMessage({ type: selected.paused ? 'pause' : 'resume' });
  $('pause').textContent = selected.paused ? 'Resume' : 'Pause';
});

$('apply').addEventListener('click', () => {
  const cfg = readForm();
  if (!cfg || !selected) return;
  const r = selected.cfg;
  if (cfg.algo !== r.algo || cfg.preset !== r.preset || cfg.hardcore !== r.hardcore) {
    showError(null, 'the algorithm, preset and terrain are fixed for a run: press Start for a new one');
    return;
  }
  selected.worker.postMessage({ type: 'set', overrides: cfg.overrides });
});

function download(name, text) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type: 'text/plain' }));
  a.download = name;
  a.click();
  URL.revokeObjectURL(a.href);
}

$('csv').addEventListener('click', () => selected && download(`walker-lab-${selected.cfg.algo}-seed${selected.cfg.seed}.csv`, selected.csv.join('\n') + '\n'));
$('save').addEventListener('click', () => selected?.policy && download(`walker-lab-${selected.cfg.algo}-policy.json`, selected.policy));
$('load').addEventListener('change', async (ev) => {
  const file = ev.target.files[0];
  if (!file) return;
  $('watch').value = 'file';
  loadIntoViewer(await file.text(), file.name);
});
$('xmode').addEventListener('change', () => { plot.dirty = true; });

// ---------- the viewer: 50 env steps per second × speed, drawn every frame ----------

const viewer = new Viewer($('hardcore').checked, 0);
const renderer = await createRenderer($('view'), params.get('renderer') ?? 'auto');
const showRenderer = () => { $('renderer').textContent = `Renderer: ${renderer.name} (${renderer.detail()})`; };
showRenderer();

function loadIntoViewer(json, label) {
  try {
    const algo = viewer.loadPolicy(json);
    $('view-status').textContent = `watching ${label} (${algo})`;
  } catch (e) {
    $('view-status').textContent = `could not load ${label}: ${e.message ?? e}`;
  }
}

async function loadPretrained() {
  try {
    const r = await fetch(PRETRAINED);
    if (!r.ok) throw new Error(`${r.status} ${r.statusText}`);
    loadIntoViewer(await r.text(), 'the shipped PPO walker');
  } catch (e) {
    $('view-status').textContent = `no pretrained walker: ${e.message ?? e}`;
  }
}

function watchSelected() {
  if (selected?.policy) loadIntoViewer(selected.policy, selected.series.label);
  else { viewer.clearPolicy(); $('view-status').textContent = 'no run selected: the walker gets zero actions'; }
}

$('watch').addEventListener('change', () => {
  if ($('watch').value === 'pretrained') loadPretrained();
  else if ($('watch').value === 'run') watchSelected();
});
loadPretrained();

const keys = { KeyQ: [0, 1], KeyA: [0, -1], KeyW: [1, 1], KeyS: [1, -1], KeyO: [2, 1], KeyL: [2, -1], KeyP: [3, 1], Semicolon: [3, -1] };
const held = new Set();
addEventListener('keydown', (e) => { if ($('drive').checked && keys[e.code]) { held.add(e.code); e.preventDefault(); } });
addEventListener('keyup', (e) => held.delete(e.code));

function keyboardAction() {
  if (!$('drive').checked) return new Float32Array(0);
  const a = new Float32Array(4);
  for (const code of held) a[keys[code][0]] += keys[code][1];
  return a;
}

let lastStats = 0;
let firstFrameMs = null;
let last = performance.now();
let owed = 0;
// Frame statistics for scripts/bench_browser.mjs --fps: frames and the longest gap since the last read.
const frames = { count: 0, worstGap: 0 };
function frame(now) {
  frames.count += 1;
  frames.worstGap = Math.max(frames.worstGap, now - last);
  if (renderer.frameTime(now - last)) showRenderer();
  owed += ((now - last) / 1000) * 50 * Number($('speed').value);
  last = now;
  owed = Math.min(owed, 50); // after a background tab, do not race to catch up
  try {
    while (owed >= 1) {
      viewer.step(keyboardAction());
      owed -= 1;
    }
  } catch (e) {
    $('view-status').textContent = `viewer: ${e.message ?? e}`;
  }
  try {
    renderer.draw(viewer);
  } catch (e) {
    $('renderer').textContent = `Renderer: ${renderer.name} failed to draw: ${e.message ?? e}`;
  }
  firstFrameMs ??= performance.now(); // ms since navigation started
  plot.draw($('xmode').value);
  // The runs table is rebuilt at most twice a second, so a click on a row is not lost.
  if (statsDirty && now - lastStats > 500) { updateStats(); lastStats = now; }
  requestAnimationFrame(frame);
}
updateStats();
requestAnimationFrame(frame);
// For the browser tests (tests/browser/playground.mjs): read-only views of the page's state.
window.walkerLab = {
  get run() { return selected; },
  get runs() { return runs.length; },
  get points() { return selected?.series.y.length ?? 0; },
  get curves() { return plot.series.filter((s) => s.y.length > 0).length; },
  get firstFrameMs() { return firstFrameMs; },
  get renderer() { return renderer.name; },
  /** Frames drawn and the longest gap between two (ms) since the last call. */
  takeFrameStats() { const r = { ...frames }; frames.count = 0; frames.worstGap = 0; return r; },
};
// `?run=1` starts training at once, so a link reproduces a run, not just a form.
if (params.get('run') === '1') $('start').click();
