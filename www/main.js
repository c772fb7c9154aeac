// The playground page: DOM wiring, the training worker, the live chart and the viewer's frame
// loop. No RL maths here — configs are validated by the same Rust code as the CLI, training runs
// in www/worker.js, and the scene is built in Rust (Viewer.scene).
import init, { Viewer, knobs, validateConfig, gaeWeights } from './pkg/walker_lab.js';
import { RewardPlot, drawWeights } from './plot.js';
import { drawScene } from './view.js';

const $ = (id) => document.getElementById(id);
const PRETRAINED = 'www/pretrained/ppo-tuned-1m.json';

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

// ---------- the run: a worker, the chart, the measures ----------

const plot = new RewardPlot($('plot'));
let worker = null;
let run = null;

function resetRun(cfg) {
  run = {
    cfg, steps: 0, iteration: 0, episodes: 0, seconds: 0, sps: 0, csv: ['episode,global_step,iteration,return,length,fell'],
    firstMax300: null, firstMean300: null, recent: [], policy: null,
  };
  plot.clear();
  $('csv').disabled = false;
  $('save').disabled = false;
}

function stat(rows) {
  $('stats').tBodies[0].innerHTML = rows.map(([k, v]) => `<tr><th>${k}</th><td>${v}</td></tr>`).join('');
}

function updateStats() {
  if (!run) { stat([['status', 'no run yet: press Start']]); return; }
  const it = (v) => (v === null ? 'not yet' : `iteration ${v}`);
  stat([
    ['run', `${run.cfg.algo} (${run.cfg.preset}), seed ${run.cfg.seed}${run.cfg.hardcore ? ', hardcore' : ''}`],
    ['env steps', run.steps.toLocaleString()],
    ['iterations', run.iteration.toLocaleString()],
    ['episodes', run.episodes.toLocaleString()],
    ['training speed', `${Math.round(run.sps).toLocaleString()} env steps/s (one worker)`],
    ['training time', `${run.seconds.toFixed(1)} s`],
    ['300 reached, the study\'s rule (best episode of an iteration)', it(run.firstMax300)],
    ['300 reached, mean of the last 100 episodes', it(run.firstMean300)],
  ]);
}

function onProgress(m) {
  run.steps = m.globalStep;
  run.iteration = m.iteration;
  run.seconds += m.sliceSeconds;
  run.sps = run.steps / Math.max(run.seconds, 1e-9);
  plot.add(m.returns, m.steps);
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
    if ($('watch').value === 'run') loadIntoViewer(m.policy, 'the current run');
  }
  updateStats();
}

function startWorker(cfg) {
  worker?.terminate();
  worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
  worker.onmessage = (ev) => {
    const m = ev.data;
    if (m.type === 'progress') onProgress(m);
    else if (m.type === 'started') {
      run.policy = m.policy;
      $('pause').disabled = false;
      $('pause').textContent = 'Pause';
      $('apply').disabled = false;
      if ($('watch').value === 'run') loadIntoViewer(m.policy, 'the current run');
    } else if (m.type === 'set') showError(null, `applied: λ ${m.config.lambda ?? '–'}, learning rate ${m.config.actor_lr ?? m.config.alpha}, γ ${m.config.gamma}`);
    else if (m.type === 'error') showError(null, `${m.where}: ${m.message}`);
  };
  worker.onerror = (e) => showError(null, `worker: ${e.message}`);
  worker.postMessage({ type: 'start', ...cfg });
}

$('start').addEventListener('click', () => {
  const cfg = readForm();
  if (!cfg) return;
  saveUrl();
  resetRun(cfg);
  updateStats();
  startWorker(cfg);
});

$('pause').addEventListener('click', () => {
  if (!worker) return;
  const pausing = $('pause').textContent === 'Pause';
  worker.postMessage({ type: pausing ? 'pause' : 'resume' });
  $('pause').textContent = pausing ? 'Resume' : 'Pause';
});

$('apply').addEventListener('click', () => {
  const cfg = readForm();
  if (!cfg || !worker) return;
  if (cfg.algo !== run.cfg.algo || cfg.preset !== run.cfg.preset || cfg.hardcore !== run.cfg.hardcore) {
    showError(null, 'the algorithm, preset and terrain are fixed for a run: press Start for a new one');
    return;
  }
  worker.postMessage({ type: 'set', overrides: cfg.overrides });
});

function download(name, text) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type: 'text/plain' }));
  a.download = name;
  a.click();
  URL.revokeObjectURL(a.href);
}

$('csv').addEventListener('click', () => run && download(`walker-lab-${run.cfg.algo}-seed${run.cfg.seed}.csv`, run.csv.join('\n') + '\n'));
$('save').addEventListener('click', () => run?.policy && download(`walker-lab-${run.cfg.algo}-policy.json`, run.policy));
$('load').addEventListener('change', async (ev) => {
  const file = ev.target.files[0];
  if (file) loadIntoViewer(await file.text(), file.name);
});
$('xmode').addEventListener('change', () => { plot.dirty = true; });

// ---------- the viewer: 50 env steps per second × speed, drawn every frame ----------

const viewer = new Viewer($('hardcore').checked, 0);
const ctx = $('view').getContext('2d');
$('renderer').textContent = 'Renderer: Canvas 2D from the Rust scene (the wgpu renderer, WebGPU or WebGL2, is not built yet).';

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

$('watch').addEventListener('change', () => {
  if ($('watch').value === 'pretrained') loadPretrained();
  else if (run?.policy) loadIntoViewer(run.policy, 'the current run');
  else { viewer.clearPolicy(); $('view-status').textContent = 'no run yet: the walker gets zero actions'; }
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

let last = performance.now();
let owed = 0;
function frame(now) {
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
  drawScene(ctx, viewer.scene(true, true));
  plot.draw($('xmode').value);
  requestAnimationFrame(frame);
}
updateStats();
requestAnimationFrame(frame);
// For the browser tests (tests/browser/playground.mjs): read-only views of the page's state.
window.walkerLab = { get run() { return run; }, get points() { return plot.y.length; } };
// `?run=1` starts training at once, so a link reproduces a run, not just a form.
if (params.get('run') === '1') $('start').click();
