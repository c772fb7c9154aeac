// The runs: up to six trainings side by side, one Web Worker each (www/worker.js), their curves
// on the reward chart, the runs table, the selected run, and the CSV and policy downloads.
// Everything a run reports is computed in Rust and posted by its worker; this file only keeps it.
import { studyLambdas, solvedThreshold, solvedEpisodes, episodesCsvHeader } from './wasm.js';
import { COLOURS, RewardPlot, Series } from './plot.js';
import { knobFields, short } from './form.js';

const MAX_RUNS = COLOURS.length;
/** The study's comparison: every algorithm on the same seed. */
const STUDY_ALGOS = ['q-learning', 'a2c', 'ppo'];

function label(cfg) {
  const lambda = cfg.overrides[knobFields(cfg.algo).lambda];
  const l = lambda !== undefined ? `, λ ${lambda}` : '';
  return `${cfg.algo} (${cfg.preset})${l}, seed ${cfg.seed}${cfg.hardcore ? ', hardcore' : ''}`;
}

function download(name, text) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type: 'text/plain' }));
  a.download = name;
  a.click();
  URL.revokeObjectURL(a.href);
}

export class Runs {
  /** The runs, oldest first; each { cfg, steps, iteration, episodes, seconds, sps, paused, policy, csv, firstMax300, firstMean300, series, worker }. */
  #runs = [];
  #selected = null;
  #plot;
  #table;
  #buttons;
  #report;
  #onWatch;
  /** Whether the runs table is out of date, and when it was last rebuilt (ms). */
  #statsDirty = true;
  #statsAt = 0;

  /**
   * `plot`: the reward chart's canvas; `table`: the runs table; `buttons`: { apply, pause, csv,
   * save }, enabled by the selection; `report`: { error(message), info(message) };
   * `onWatch()`: called when the selected run or its newest policy changes.
   */
  constructor({ plot, table, buttons, report, onWatch }) {
    this.#plot = new RewardPlot(plot);
    this.#table = table;
    this.#buttons = buttons;
    this.#report = report;
    this.#onWatch = onWatch;
    table.addEventListener('click', (ev) => {
      const rm = ev.target.closest('[data-remove]');
      if (rm) this.remove(this.#runs[Number(rm.dataset.remove)]);
      else {
        const row = ev.target.closest('tr[data-i]');
        if (row) this.select(this.#runs[Number(row.dataset.i)]);
      }
    });
    this.#updateStats();
  }

  get selected() { return this.#selected; }
  get count() { return this.#runs.length; }
  /** How many runs have points on the chart. */
  get curves() { return this.#plot.series.filter((s) => s.y.length > 0).length; }

  select(run) {
    this.#selected = run;
    this.#plot.selected = run?.series ?? null;
    this.#plot.dirty = true;
    const b = this.#buttons;
    b.apply.disabled = !run;
    b.pause.disabled = !run;
    b.pause.textContent = run?.paused ? 'Resume' : 'Pause';
    b.csv.disabled = !run;
    b.save.disabled = !run?.policy;
    this.#onWatch();
    this.#updateStats();
  }

  /** Starts a run of `cfg` ({ algo, preset, overrides, seed, hardcore }) in a new worker and selects it; null if six are running. */
  start(cfg) {
    if (this.#runs.length >= MAX_RUNS) {
      this.#report.error(`at most ${MAX_RUNS} runs at once: remove one (✕ in the table) or press Stop all`);
      return null;
    }
    const colour = COLOURS.find((c) => !this.#runs.some((r) => r.series.colour === c)) ?? COLOURS[0];
    const run = {
      cfg, steps: 0, iteration: 0, episodes: 0, seconds: 0, sps: 0, paused: false, policy: null,
      csv: [], firstMax300: undefined, firstMean300: undefined,
      series: new Series(label(cfg), colour),
      worker: new Worker(new URL('./worker.js', import.meta.url), { type: 'module' }),
    };
    run.worker.onmessage = (ev) => this.#onMessage(run, ev.data);
    run.worker.onerror = (e) => this.#report.error(`worker: ${e.message}`);
    run.worker.postMessage({ type: 'start', ...cfg });
    this.#runs.push(run);
    this.#plot.series.push(run.series);
    this.select(run);
    return run;
  }

  /** The study's λ sweep: fresh agents of `cfg`'s algorithm, one per λ of the study (from Rust). */
  sweep(cfg) {
    const knob = knobFields(cfg.algo).lambda;
    if (knob === null) {
      this.#report.error(`the study's λ sweep is for the algorithms with a λ (${cfg.algo} has none): pick another`);
      return;
    }
    const lambdas = [...studyLambdas()].map(short); // as written, should Rust hold them as f32
    this.stopAll();
    for (const lambda of lambdas) this.start({ ...cfg, overrides: { ...cfg.overrides, [knob]: lambda } });
    this.#report.info(`the study's λ sweep: ${lambdas.length} fresh ${cfg.algo} agents, one worker each`);
  }

  /** The study's comparison: each algorithm's preset on `cfg`'s seed and terrain. */
  compare(cfg) {
    this.stopAll();
    for (const algo of STUDY_ALGOS) this.start({ ...cfg, algo, overrides: {} });
    this.#report.info("the study's comparison: Q-learning, A2C and PPO on the same seed");
  }

  stopAll() {
    for (const r of this.#runs) r.worker.terminate();
    this.#runs.length = 0;
    this.#plot.series = [];
    this.select(null);
  }

  remove(run) {
    run.worker.terminate();
    this.#runs.splice(this.#runs.indexOf(run), 1);
    this.#plot.series.splice(this.#plot.series.indexOf(run.series), 1);
    this.select(this.#runs[this.#runs.length - 1] ?? null);
  }

  togglePause() {
    const run = this.#selected;
    if (!run) return;
    run.paused = !run.paused;
    run.worker.postMessage({ type: run.paused ? 'pause' : 'resume' });
    this.#buttons.pause.textContent = run.paused ? 'Resume' : 'Pause';
  }

  /** Sends `cfg`'s knobs to the selected run (its worker checks them and replies). */
  apply(cfg) {
    const run = this.#selected;
    if (!run) return;
    const r = run.cfg;
    if (cfg.algo !== r.algo || cfg.preset !== r.preset || cfg.hardcore !== r.hardcore) {
      this.#report.error('the algorithm, preset and terrain are fixed for a run: press Start for a new one');
      return;
    }
    run.worker.postMessage({ type: 'set', overrides: cfg.overrides });
  }

  /** The selected run's episodes in the CLI's CSV schema (header and rows from Rust). */
  downloadCsv() {
    const run = this.#selected;
    if (run) download(`walker-lab-${run.cfg.algo}-seed${run.cfg.seed}.csv`, `${episodesCsvHeader()}\n${run.csv.join('')}`);
  }

  downloadPolicy() {
    const run = this.#selected;
    if (run?.policy) download(`walker-lab-${run.cfg.algo}-policy.json`, run.policy);
  }

  /** Marks the chart for a redraw (e.g. a new x mode). */
  replot() { this.#plot.dirty = true; }

  /** Per animation frame: the chart if it changed, and the runs table at most twice a second, so a click on a row is not lost. */
  draw(now, xMode) {
    this.#plot.draw(xMode);
    if (this.#statsDirty && now - this.#statsAt > 500) {
      this.#updateStats();
      this.#statsAt = now;
    }
  }

  #onMessage(run, m) {
    if (!this.#runs.includes(run)) return;
    if (m.type === 'progress') this.#onProgress(run, m);
    else if (m.type === 'started') {
      run.policy = m.policy;
      if (run === this.#selected) this.select(run);
    } else if (m.type === 'set') {
      const c = m.config;
      const { lambda, lr, gamma } = knobFields(run.cfg.algo);
      if (lambda !== null) run.cfg = { ...run.cfg, overrides: { ...run.cfg.overrides, [lambda]: short(c[lambda]) } };
      run.series.label = label(run.cfg);
      this.#report.info(`applied to ${run.series.label}: λ ${short(c[lambda])}, learning rate ${short(c[lr])}, γ ${short(c[gamma])}`);
      this.#plot.dirty = true;
    } else if (m.type === 'diverged') {
      // The row says so from now on; the chart keeps the episodes from before.
      run.diverged = m.message.split(':')[0];
      this.#report.error(`${run.series.label}: ${m.message}`);
      this.#statsDirty = true;
    } else if (m.type === 'error') this.#report.error(`${run.series.label}: ${m.where}: ${m.message}`);
  }

  #onProgress(run, m) {
    run.steps = m.globalStep;
    run.iteration = m.iteration;
    run.seconds += m.sliceSeconds;
    run.sps = run.steps / Math.max(run.seconds, 1e-9);
    run.episodes += m.returns.length;
    run.series.add(m.returns, m.steps, m.episodeIterations);
    if (m.csv) run.csv.push(m.csv);
    run.firstMax300 = m.firstMax300;
    run.firstMean300 = m.firstMean300;
    if (m.policy) {
      run.policy = m.policy;
      this.#buttons.save.disabled = !this.#selected?.policy;
      if (run === this.#selected) this.#onWatch();
    }
    this.#plot.dirty = true;
    this.#statsDirty = true;
  }

  #updateStats() {
    this.#statsDirty = false;
    const it = (v) => (v === undefined || v === null ? '–' : String(v));
    const rows = this.#runs.map((r, i) => `<tr class="${r === this.#selected ? 'sel' : ''}" data-i="${i}">
      <td><span class="swatch" style="background:${r.series.colour}"></span>${r.series.label}${r.diverged ? ` <strong class="diverged">${r.diverged}</strong>` : ''}</td>
      <td>${r.steps.toLocaleString()}</td><td>${r.iteration}</td><td>${r.episodes}</td>
      <td>${Math.round(r.sps).toLocaleString()}</td><td>${r.seconds.toFixed(1)}</td>
      <td>${it(r.firstMax300)}</td><td>${it(r.firstMean300)}</td>
      <td><button type="button" data-remove="${i}" title="stop and remove this run">✕</button></td></tr>`);
    const solved = solvedThreshold();
    this.#table.innerHTML = `<thead><tr><th>run (click to select)</th><th>env steps</th><th>iterations</th><th>episodes</th>
      <th>env steps/s</th><th>training s</th><th>${solved} by the study's rule (iteration)</th>
      <th>${solved} by the ${solvedEpisodes()}-episode mean (iteration)</th><th></th></tr></thead>
      <tbody>${rows.join('') || '<tr><td colspan="9">no run yet: press Start</td></tr>'}</tbody>`;
  }
}
