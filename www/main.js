// The playground page: boot, wiring the form (www/form.js) to the runs (www/runs.js), and the
// viewer's frame loop. No RL maths here — configs are checked by the same Rust code as the CLI,
// training runs in www/worker.js, and the scene is built and drawn by Rust (www/view.js: wgpu,
// WebGPU or WebGL2). `?renderer=webgl2` or `?renderer=canvas2d` forces a fallback.
import { Viewer, studyLambdas, solvedThreshold, solvedEpisodes, wasmBytes } from './wasm.js';
import { RunForm } from './form.js';
import { Runs } from './runs.js';
import { RunStore } from './store.js';
import { createRenderer } from './view.js';
import { LensView } from './lens.js';
import { sweep, compare, loadStudy, ghostsFor, drawFindings } from './study.js';
import { defaultSlots } from './scheduler.js';
import { Tour } from './tour.js';
import { RewardPlot, largeTextToggle, savePlot } from './plot.js'; // look and feel (issue 15 §6)
import { isolate, workersPerRun } from './isolation.js';

// Before anything else: cross-origin isolation, for a run's envs across workers. Where only the
// service worker can give it, this reloads the page once (and never resolves).
const notIsolated = await isolate();

const $ = (id) => document.getElementById(id);
const PRETRAINED = 'www/pretrained/walker.json';

// ---------- the form and the runs ----------

const form = new RunForm();
// The viewer's walker first: selecting a run (even before the renderer is ready) may load its policy.
const viewer = new Viewer(form.hardcore, 0);
// Runs are saved in IndexedDB as they train; without it the page works and says so.
const { store, why: noStore } = await RunStore.open();
if (noStore) $('saved-note').textContent = `runs are not saved: ${noStore}`;
// The λ lens on the selected run's latest rollout (www/lens.js).
const lens = new LensView({ time: $('lens-time'), sweep: $('lens-sweep'), slider: $('lens-lambda'), value: $('lens-value'), status: $('lens-status') });
const report = { error: (message) => form.showError(null, message), info: (message) => form.showInfo(message) };
const runs = new Runs({
  plot: $('plot'),
  table: $('stats'),
  buttons: { apply: $('apply'), pause: $('pause'), csv: $('csv'), save: $('save') },
  report,
  onWatch: () => { if ($('watch').value === 'run') watchSelected(); },
  onLens: (run) => lens.update(run),
  // A click on a run's row: watch that run's walker, in its colour.
  onPick: () => { $('watch').value = 'run'; watchSelected(); },
  slots: form.parallel ?? defaultSlots(workersPerRun(form.workers)),
  store,
  note: $('saved-note'),
});
runs.workers = workersPerRun(form.workers);

// What the page says about the study, in Rust's numbers.
$('sweep').title = `Fresh agents of this algorithm, one per λ of the study: ${[...studyLambdas()].join(', ')}`;
$('plot-note').textContent = `columns: the episode returns (min to max); lines: the mean of the last ${solvedEpisodes()} episodes; dashed: ${solvedThreshold()}`;

// ---------- what the full study found (www/study.js; the data from `walker-lab study-data`) ----------

const { data: study, why: noStudy } = await loadStudy();
$('study-status').textContent = noStudy ? `the study's results are not shown: ${noStudy}` : study.about;
$('findings-caption').textContent = `Each dot: a λ's final policy, its mean return over ${study?.finals[0]?.eval_episodes ?? 100} held-out episodes (the study's paper settings, mean of 3 seeds; bars: 95% interval); ◆ our tuned preset; ○ your runs now, at their λ (the mean of their last ${solvedEpisodes()} training episodes). On the reward chart, each run's dotted line and faint band are the study's mean and min–max over seeds for its algorithm, preset and λ.`;
runs.plot.ghostLabel = "dotted and faint: the study's mean and min–max over seeds";
let studyAt = -Infinity, ghostKey = '';
/** Once a second: each run's ghost on the chart, and the findings panel with the runs on it. */
function refreshStudy(now) {
  if (now - studyAt < 1000) return;
  studyAt = now;
  const ghosts = ghostsFor(study, runs.list);
  const key = ghosts.map((g) => `${g.colour}:${g.of.id}:${g.mean.length}:${g.of.config?.lambda}`).join();
  if (key !== ghostKey) {
    ghostKey = key;
    runs.plot.ghosts = ghosts;
    runs.plot.showGhostLegend = ghosts.length > 0;
    runs.replot();
  }
  drawFindings($('findings'), study, runs.list);
}

/** Runs `action` with the form's config if the form is valid. */
const withForm = (action) => () => {
  const cfg = form.read();
  if (cfg) action(cfg);
};

$('start').addEventListener('click', withForm((cfg) => { form.saveUrl(); runs.start(cfg); }));
$('stop').addEventListener('click', () => runs.stopAll());
$('forget').addEventListener('click', () => runs.forget());
$('sweep').addEventListener('click', withForm((cfg) => sweep(runs, cfg, report)));
$('compare').addEventListener('click', withForm((cfg) => compare(runs, cfg, report)));
$('pause').addEventListener('click', () => runs.togglePause());
$('apply').addEventListener('click', withForm((cfg) => runs.apply(cfg)));
$('csv').addEventListener('click', () => runs.downloadCsv());
$('save').addEventListener('click', () => runs.downloadPolicy());
$('xmode').addEventListener('change', () => runs.replot());
// Look and feel (issue 15 §6): the large-text (projector) toggle, and the chart saved for a slide.
largeTextToggle($('large-text'), () => runs.replot(), form.large);
$('save-png').addEventListener('click', () => savePlot(RewardPlot.of($('plot')), 'png', $('xmode').value));
$('save-svg').addEventListener('click', () => savePlot(RewardPlot.of($('plot')), 'svg', $('xmode').value));

// ---------- the viewer: 50 env steps per second × speed, drawn every frame ----------

const renderer = await createRenderer($('view'), form.renderer);
const showRenderer = () => { $('renderer').textContent = `Renderer: ${renderer.name} (${renderer.detail()})`; };
showRenderer();

function loadIntoViewer(json, label, colour = '') {
  try {
    const algo = viewer.loadPolicy(json);
    viewer.setHullColour(colour);
    $('view-status').textContent = `watching ${label} (${algo})`;
  } catch (e) {
    $('view-status').textContent = `could not load ${label}: ${e.message ?? e}`;
  }
}

async function loadPretrained() {
  try {
    const r = await fetch(PRETRAINED);
    if (!r.ok) throw new Error(`${r.status} ${r.statusText}`);
    loadIntoViewer(await r.text(), 'the shipped walker');
  } catch (e) {
    $('view-status').textContent = `no pretrained walker: ${e.message ?? e}`;
  }
}

function watchSelected() {
  const run = runs.selected;
  if (run?.policy) loadIntoViewer(run.policy, run.series.label, run.series.colour);
  else { viewer.clearPolicy(); viewer.setHullColour(''); $('view-status').textContent = 'no run selected: the walker gets zero actions'; }
}

$('watch').addEventListener('change', () => {
  if ($('watch').value === 'pretrained') loadPretrained();
  else if ($('watch').value === 'run') watchSelected();
});
$('load').addEventListener('change', async (ev) => {
  const file = ev.target.files[0];
  if (!file) return;
  $('watch').value = 'file';
  loadIntoViewer(await file.text(), file.name);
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

// ---------- the frame loop ----------

let firstFrameMs = null;
let last = performance.now();
let owed = 0; // env steps the viewer is behind real time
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
  runs.draw(now, $('xmode').value);
  refreshStudy(now);
  requestAnimationFrame(frame);
}
requestAnimationFrame(frame);

const tour = new Tour($('tour-open'), form.tour);

// For the browser tests (tests/browser/playground.mjs) and scripts/bench_browser.mjs: read-only
// views of the page's state.
window.walkerLab = {
  get run() { return runs.selected; },
  get runs() { return runs.count; },
  get points() { return runs.selected?.series.y.length ?? 0; },
  get curves() { return runs.curves; },
  get firstFrameMs() { return firstFrameMs; },
  /** Every run's id, steps, crash and whether a checkpoint of it is saved (written and committed). */
  get table() { return runs.list.map((r) => ({ id: r.id, steps: r.steps, crashed: r.crashed, saved: !!r.committed?.checkpoint, savedSteps: r.committed?.row.steps ?? 0, workers: r.workers, workersNote: r.workersNote, evaluation: r.evaluation ?? null, solvedAt: r.solvedAt ?? null, savedEvaluation: r.committed?.row.evaluation ?? null, seconds: r.seconds })); },
  /** Whether the page is cross-origin isolated (why not, if not), and how many workers a new run asks for. */
  get isolation() { return { isolated: self.crossOriginIsolated, why: notIsolated, workers: runs.workers }; },
  /** Memory in bytes: the page's JS heap (Chromium) and wasm memory, and each run's worker's. */
  memory() {
    return {
      page: { heap: performance.memory?.usedJSHeapSize ?? null, wasm: wasmBytes() },
      workers: runs.list.map((r) => r.memory ?? null),
    };
  },
  /** The selected run's episodes so far, as the CLI's CSV rows. */
  get csv() { return runs.selected?.csv.join('') ?? ''; },
  /**
   * Loads a URL query into the form and reads it as Start would: the link's complaints, whether
   * the form is a valid run, and the messages shown (for the URL fuzz test).
   */
  loadUrl(search) {
    form.load(search);
    const ok = form.read() !== null;
    const shown = [...document.querySelectorAll('#controls .err')].map((e) => e.textContent).filter(Boolean);
    return { errors: form.urlErrors, ok, shown };
  },
  /** Kills the selected run's worker as the browser would (no message, no error): the watchdog must notice. */
  killWorker() { runs.selected?.worker?.terminate(); },
  get renderer() { return renderer.name; },
  /** The guided tour's step (null: closed). */
  get tour() { return tour.step; },
  /** The λ lens: the slider's λ, the iteration shown, and the plots' pixels (to see them change). */
  lens: {
    get lambda() { return lens.lambda; },
    get iteration() { return lens.iteration; },
    pixels() { return [$('lens-time'), $('lens-sweep')].map((c) => c.toDataURL()); },
  },
  /** The chart's ghosts (label of the run each belongs to, points) and the scheduler's slots. */
  get ghosts() { return runs.plot.ghosts.map((g) => ({ run: g.of.series.label, points: g.mean.length })); },
  get slots() { return { slots: runs.slots, training: runs.training }; },
  /** The viewer's scene, packed (Scene::pack): the hull's colour is in it. */
  scene() { return Array.from(viewer.scene(false, false)); },
  /** The reward chart's layout (data area, legend boxes, font; CSS px of #plot), for tests/browser/look.mjs. */
  get plotLayout() { return RewardPlot.of($('plot'))?.layout ?? null; },
  /** Frames drawn and the longest gap between two (ms) since the last call. */
  takeFrameStats() { const r = { ...frames }; frames.count = 0; frames.worstGap = 0; return r; },
};
// A bad link is named under the form; the page runs with the defaults in its place.
if (form.urlErrors.length > 0) form.showError(null, `The link's ${form.urlErrors.join('; ')} (the default is used instead)`);
// The runs saved before this load go on where they were; `?run=1` starts training at once, so a
// link reproduces a run, not just a form (unless the runs it started came back).
await runs.restore();
if (form.autorun && runs.count === 0) $('start').click();
