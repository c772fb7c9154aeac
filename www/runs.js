// The runs: up to six trainings side by side, one Web Worker each (www/worker.js), their curves
// on the reward chart, the runs table, the selected run, and the CSV and policy downloads.
// Everything a run reports is computed in Rust and posted by its worker; this file only keeps it.
// Each run is saved (www/store.js) with every checkpoint its worker posts, so after a reload the
// runs come back and go on where they were; a run whose worker crashes or stops answering is
// marked crashed and can restart from its last saved checkpoint. At most a few train at once, in
// turns (www/scheduler.js); the selected run's worker also posts its rollouts for the λ lens.
import { episodesCsvHeader } from './wasm.js';
import { COLOURS, RewardPlot, Series } from './plot.js';
import { knobFields, short } from './form.js';
import { checkRecord, episodesOf, recordOf, rowFields } from './store.js';
import { tableHtml, label, download } from './table.js';
import { Scheduler } from './scheduler.js';
import { EVAL_STOP, noteEvaluation } from './evaluation.js';
import { Throttle } from './throttle.js';

const MAX_RUNS = COLOURS.length;
/** A running worker silent this long is taken for crashed (a slice takes seconds even with six
 * workers on two cores); one resuming a checkpoint replays its envs' episodes first. */
const WATCHDOG_MS = 30000;
const RESUME_WATCHDOG_MS = 120000;
/** New episodes redraw the chart at most this often. Redrawn on every frame, its canvas cost the
 * page its frame rate on a software-rasterised 2-core host (`bench_browser.mjs --fps`: one tuned
 * A2C run 9.3 fps, one tuned PPO run 25.0; at this cadence 26.8 and 30.9: docs/browser/README.md,
 * *The chart's redraws*); what the user does (selecting a run, the x mode) still redraws it at once. */
const CHART_MS = 250;
/** The runs table is rebuilt at most this often, so that a click on a row is not lost. */
const TABLE_MS = 500;
let lastId = 0;
/** Run ids are creation times, so stored runs sort oldest first. */
const newId = () => (lastId = Math.max(Date.now(), lastId + 1));

export class Runs {
  /** The runs, oldest first; each { cfg, steps, iteration, episodes, seconds, sps, paused, policy, csv, firstMax300, firstMean300, series, worker }. */
  #runs = [];
  #selected = null;
  #plot;
  #table;
  #buttons;
  #report;
  #onWatch;
  /** The saved runs (null: not saved) and the element that says what is saved. */
  #store;
  /** How many workers share each new run's envs (www/isolation.js's `workersPerRun`). */
  workers = 1;
  #note;
  /** The runs table's rebuilds, and the chart's redraws for new episodes. */
  #stats = new Throttle(TABLE_MS);
  #newEpisodes = new Throttle(CHART_MS);
  #scheduler;
  #onLens;
  #onPick;

  /**
   * `plot`: the reward chart's canvas; `table`: the runs table; `buttons`: { apply, pause, csv,
   * save }, enabled by the selection; `report`: { error(message), info(message) };
   * `onWatch()`: called when the selected run or its newest policy changes.
   */
  constructor({ plot, table, buttons, report, onWatch, onLens, onPick, store, note, slots }) {
    this.#scheduler = new Scheduler(slots);
    this.#onLens = onLens;
    this.#onPick = onPick;
    this.#plot = new RewardPlot(plot);
    this.#table = table;
    this.#buttons = buttons;
    this.#report = report;
    this.#onWatch = onWatch;
    this.#store = store;
    this.#note = note;
    table.addEventListener('click', (ev) => {
      const rm = ev.target.closest('[data-remove]');
      const restart = ev.target.closest('[data-restart]');
      if (rm) this.remove(this.#runs[Number(rm.dataset.remove)]);
      else if (restart) this.restart(this.#runs[Number(restart.dataset.restart)]);
      else {
        const row = ev.target.closest('tr[data-i]');
        if (row) { this.select(this.#runs[Number(row.dataset.i)]); this.#onPick(this.#selected); }
      }
    });
    this.#updateStats();
  }

  get selected() { return this.#selected; }
  /** The runs, oldest first (read-only use). */
  get list() { return [...this.#runs]; }
  get count() { return this.#runs.length; }
  /** How many runs have points on the chart. */
  get curves() { return this.#plot.series.filter((s) => s.y.length > 0).length; }
  /** How many runs may train at once, and how many do now. */
  get slots() { return this.#scheduler.slots; }
  get training() { return this.#scheduler.active; }
  /** The reward chart (its ghosts are the study's curves). */
  get plot() { return this.#plot; }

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
    for (const r of this.#runs) r.worker?.postMessage({ type: 'lens', on: r === run });
    this.#onWatch();
    this.#onLens(run);
    this.#updateStats();
    this.#stats.done(performance.now());
  }

  /** Starts a run of `cfg` ({ algo, preset, overrides, seed, hardcore, evaluate }) in a new worker and selects it; null if six are running. */
  start(cfg) {
    if (this.#runs.length >= MAX_RUNS) {
      this.#report.error(`at most ${MAX_RUNS} runs at once: remove one (✕ in the table) or press Stop all`);
      return null;
    }
    const colour = COLOURS.find((c) => !this.#runs.some((r) => r.series.colour === c)) ?? COLOURS[0];
    const run = this.#add(cfg, colour, newId());
    this.#startWorker(run, { ...cfg });
    this.select(run);
    return run;
  }

  /** A run on the chart and in the table, without a worker yet. */
  #add(cfg, colour, id) {
    const run = {
      id, cfg, steps: 0, iteration: 0, episodes: 0, seconds: 0, sps: 0, paused: false, policy: null,
      csv: [], firstMax300: undefined, firstMean300: undefined, series: new Series(label(cfg), colour),
      worker: null, crashed: null, diverged: null, unsaved: null, saved: null, committed: null, lastMessageAt: 0,
    };
    this.#runs.push(run);
    this.#plot.series.push(run.series);
    return run;
  }

  /** A new worker for `run`, started with `msg` (a config, or a checkpoint to resume); a resumed run evaluates as its config says. */
  #startWorker(run, msg) {
    run.worker?.terminate();
    run.worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
    run.worker.onmessage = (ev) => this.#onMessage(run, ev.data);
    run.worker.onerror = (e) => { e.preventDefault?.(); this.#crash(run, `worker: ${e.message ?? 'failed'}`); };
    run.lastMessageAt = performance.now();
    run.crashed = null;
    run.resuming = msg.checkpoint !== undefined;
    run.held = true; // until the scheduler gives it a turn (at once, if a slot is free)
    run.worker.postMessage({ type: 'start', held: true, workers: this.workers, ...msg, evaluate: run.cfg.evaluate ?? 0, evalStop: EVAL_STOP });
    run.worker.postMessage({ type: 'lens', on: run === this.#selected });
    this.#scheduler.tick(null, this.#runs);
  }

  /** The runs saved before the page (re)loaded, back on the chart and training where they were. */
  async restore() {
    if (!this.#store) return;
    let records;
    try {
      records = await this.#store.all();
    } catch (e) {
      this.#note.textContent = `saved runs could not be read: ${e?.message ?? e}`;
      return;
    }
    const refused = [];
    for (const rec of records) {
      const why = checkRecord(rec);
      if (why) { refused.push(`saved run ${JSON.stringify(rec?.id)}: ${why}`); continue; }
      if (this.#runs.length >= MAX_RUNS || this.#runs.some((r) => r.id === rec.id)) continue;
      const run = this.#add(rec.cfg, rec.colour ?? COLOURS[this.#runs.length % COLOURS.length], rec.id);
      this.#rewind(run, rec);
      run.committed = rec;
      run.paused = !!rec.paused;
      if (rec.row.diverged) run.diverged = rec.row.diverged;
      else if (rec.checkpoint) this.#startWorker(run, { checkpoint: rec.checkpoint, paused: run.paused });
      else run.unsaved = 'its checkpoint was dropped when storage ran out: the curve is kept, the run cannot go on';
    }
    if (this.#runs.length > 0) this.select(this.#runs[this.#runs.length - 1]);
    const n = this.#runs.length;
    this.#note.textContent = `${n} saved run${n === 1 ? '' : 's'} restored${refused.length ? `; refused ${refused.join('; ')}` : ''}`;
    if (refused.length) this.#report.error(`could not restore ${refused.join('; ')}`);
  }

  /** Puts `run`'s curve, episodes and row back to a saved record's. */
  #rewind(run, rec) {
    const at = this.#plot.series.indexOf(run.series);
    run.series = new Series(label(run.cfg), run.series.colour);
    this.#plot.series[at] = run.series;
    const e = episodesOf(rec.csv);
    run.series.add(e.returns, e.steps, e.iterations);
    run.csv = [rec.csv];
    run.episodes = e.returns.length;
    Object.assign(run, rowFields(rec.row));
    run.saved = rec;
    this.#plot.dirty = true;
    this.#stats.mark();
  }

  /** A crashed run, again from its last saved checkpoint (or from the start if it had none). */
  restart(run) {
    if (!run?.crashed) return;
    const rec = run.saved;
    if (rec?.checkpoint) {
      this.#rewind(run, rec);
      this.#startWorker(run, { checkpoint: rec.checkpoint, paused: run.paused });
    } else {
      this.#rewind(run, { csv: '', row: {} });
      this.#startWorker(run, { ...run.cfg });
    }
    this.#report.info(`${run.series.label}: restarted from ${rec?.checkpoint ? `its checkpoint at ${run.steps.toLocaleString()} env steps` : 'the start'}`);
  }

  #crash(run, message) {
    if (!this.#runs.includes(run) || run.crashed) return;
    run.crashed = message;
    run.worker?.terminate();
    run.worker = null;
    this.#scheduler.tick(null, this.#runs);
    this.#report.error(`${run.series.label}: crashed: ${message}`);
    this.#stats.mark();
  }

  /** Saves `run` with its worker's `checkpoint`: the record a reload or a restart goes back to. */
  async #save(run, checkpoint) {
    if (!this.#store || !this.#runs.includes(run)) return;
    const rec = recordOf(run, checkpoint);
    run.saved = rec;
    try {
      const dropped = await this.#store.put(rec);
      // Removed (or forgotten) while the write was in flight: it must not come back.
      if (!this.#runs.includes(run)) return void (await this.#store.delete(run.id));
      run.committed = rec; // on disk: what a browser restart comes back to
      for (const d of dropped) {
        const other = this.#runs.find((r) => r.id === d.id);
        if (other) { other.unsaved = 'its checkpoint was dropped: storage is full'; if (other.saved) other.saved.checkpoint = null; }
        this.#report.error(`storage is full: dropped the saved checkpoint of ${d.label} (its curve is kept; it will not go on after a reload)`);
      }
    } catch (e) {
      if (e?.name === 'QuotaExceededError') {
        run.unsaved = 'not saved: storage is full';
        this.#report.error(`storage is full: ${run.series.label} is not saved`);
      } else this.#report.error(`${run.series.label}: not saved: ${e?.message ?? e}`);
    }
    this.#stats.mark();
  }

  /** Stops every run and deletes every saved run and checkpoint: the page as on a first visit. */
  async forget() {
    this.stopAll();
    try {
      await this.#store?.clear();
      this.#note.textContent = 'saved runs forgotten';
    } catch (e) {
      this.#note.textContent = `saved runs could not be cleared: ${e?.message ?? e}`;
    }
  }

  stopAll() {
    for (const r of this.#runs) {
      r.worker?.terminate();
      this.#store?.delete(r.id).catch(() => {});
    }
    this.#runs.length = 0;
    this.#plot.series = [];
    this.select(null);
  }

  remove(run) {
    run.worker?.terminate();
    this.#store?.delete(run.id).catch((e) => this.#report.error(`could not delete the saved run: ${e?.message ?? e}`));
    this.#runs.splice(this.#runs.indexOf(run), 1);
    this.#plot.series.splice(this.#plot.series.indexOf(run.series), 1);
    this.#scheduler.tick(null, this.#runs);
    this.select(this.#runs[this.#runs.length - 1] ?? null);
  }

  togglePause() {
    const run = this.#selected;
    if (!run?.worker) return;
    run.paused = !run.paused;
    run.worker.postMessage({ type: run.paused ? 'pause' : 'resume' });
    this.#buttons.pause.textContent = run.paused ? 'Resume' : 'Pause';
    this.#scheduler.tick(null, this.#runs);
  }

  /** Sends `cfg`'s knobs to the selected run (its worker checks them and replies). */
  apply(cfg) {
    const run = this.#selected;
    if (!run) return;
    if (!run.worker) {
      this.#report.error(`${run.series.label} is not training: ${run.crashed ? 'restart it first' : 'start a new run'}`);
      return;
    }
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

  /** Per animation frame: the chart if it changed (for new episodes, at most every CHART_MS), and the runs table at most every TABLE_MS. */
  draw(now, xMode) {
    // A redraw the user asked for shows the new episodes too, and restarts their wait.
    if (this.#newEpisodes.take(now)) this.#plot.dirty = true;
    else if (this.#plot.dirty) this.#newEpisodes.done(now);
    this.#plot.draw(xMode);
    const before = this.#scheduler.active;
    this.#scheduler.tick(now, this.#runs);
    if (this.#scheduler.active !== before) this.#stats.mark();
    for (const r of this.#runs) {
      const limit = r.resuming ? RESUME_WATCHDOG_MS : WATCHDOG_MS;
      if (r.worker && !r.paused && !r.held && !r.diverged && performance.now() - r.lastMessageAt > limit) {
        this.#crash(r, `its worker stopped answering for ${limit / 1000} s`);
      }
    }
    if (this.#stats.take(now)) this.#updateStats();
  }

  #onMessage(run, m) {
    if (!this.#runs.includes(run) || run.crashed) return;
    run.lastMessageAt = performance.now();
    if (m.type === 'progress') this.#onProgress(run, m);
    else if (m.type === 'started') {
      run.resuming = false;
      run.policy = m.policy;
      run.config = m.config;
      run.steps = m.globalStep;
      run.iteration = m.iteration;
      [run.workers, run.workersNote] = [m.workers, m.workersNote];
      this.#stats.mark();
      if (run === this.#selected) this.select(run);
    } else if (m.type === 'paused' || m.type === 'held') {
      if (m.checkpoint) this.#save(run, m.checkpoint);
    } else if (m.type === 'crashed') {
      this.#crash(run, m.message);
    } else if (m.type === 'set') {
      const c = m.config;
      run.config = c;
      const { lambda, lr, gamma } = knobFields(run.cfg.algo);
      if (lambda !== null) run.cfg = { ...run.cfg, overrides: { ...run.cfg.overrides, [lambda]: short(c[lambda]) } };
      run.series.label = label(run.cfg);
      this.#report.info(`applied to ${run.series.label}: λ ${short(c[lambda])}, learning rate ${short(c[lr])}, γ ${short(c[gamma])}`);
      this.#plot.dirty = true;
    } else if (m.type === 'diverged') {
      // The row says so from now on; the chart keeps the episodes from before.
      run.diverged = m.message.split(':')[0];
      this.#report.error(`${run.series.label}: ${m.message}`);
      this.#save(run, null);
      this.#stats.mark();
    } else if (m.type === 'error' && m.where === 'start' && run.resuming) {
      // A saved checkpoint the trainer refuses (corrupt, or from another build's format): the
      // curve stays, and the run can only start again from the beginning.
      if (run.saved) run.saved.checkpoint = null;
      this.#crash(run, `its saved checkpoint was refused: ${m.message}`);
    } else if (m.type === 'error') this.#report.error(`${run.series.label}: ${m.where}: ${m.message}`);
  }

  #onProgress(run, m) {
    run.memory = m.memory;
    run.steps = m.globalStep;
    run.iteration = m.iteration;
    run.seconds += m.sliceSeconds;
    run.sps = run.steps / Math.max(run.seconds, 1e-9);
    run.episodes += m.returns.length;
    run.series.add(m.returns, m.steps, m.episodeIterations);
    if (m.csv) run.csv.push(m.csv);
    if (m.evaluation) noteEvaluation(run, m.evaluation);
    run.firstMax300 = m.firstMax300;
    run.firstMean300 = m.firstMean300;
    if (m.policy) {
      run.policy = m.policy;
      this.#buttons.save.disabled = !this.#selected?.policy;
      if (run === this.#selected) this.#onWatch();
    }
    if (m.checkpoint) this.#save(run, m.checkpoint);
    if (m.lens) {
      run.lens = m.lens;
      if (run === this.#selected) this.#onLens(run);
    }
    this.#newEpisodes.mark();
    this.#stats.mark();
  }

  #updateStats() {
    this.#table.innerHTML = tableHtml(this.#runs, this.#selected, this.#scheduler);
  }
}
