// The runs table: one row per run with its numbers from Rust (env steps, iterations, the first
// iterations at 300 by both rules), and what became of it — diverged, crashed (with a button to
// restart it from its last saved checkpoint), or not saved.
import { solvedThreshold, solvedEpisodes } from './wasm.js';
import { knobFields } from './form.js';
import { evaluationHtml } from './evaluation.js';
import { escape } from './html.js';

export function label(cfg) {
  const lambda = cfg.overrides[knobFields(cfg.algo).lambda];
  const l = lambda !== undefined ? `, λ ${lambda}` : '';
  return `${cfg.algo} (${cfg.preset})${l}, seed ${cfg.seed}${cfg.hardcore ? ', hardcore' : ''}`;
}

export function download(name, text) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type: 'text/plain' }));
  a.download = name;
  a.click();
  URL.revokeObjectURL(a.href);
}


/** What a run's row says beside its label. */
function status(r, i) {
  if (r.diverged) return ` <strong class="diverged">${escape(r.diverged)}</strong>`;
  if (r.crashed) {
    const from = r.saved?.checkpoint ? 'checkpoint' : 'start';
    return ` <strong class="diverged">crashed: ${escape(r.crashed)}</strong> <button type="button" data-restart="${i}">Restart from ${from}</button>`;
  }
  if (r.unsaved) return ` <em class="unsaved">${escape(r.unsaved)}</em>`;
  return evaluationHtml(r);
}

/** What the table's caption says about turns: how many runs train at once, and why. */
function turns(runs, scheduler) {
  const live = runs.filter((r) => r.worker && !r.crashed && !r.diverged).length;
  if (live <= scheduler.slots) return live > 1 ? `all ${live} runs train at once` : '';
  const cores = navigator.hardwareConcurrency || 2;
  return `${scheduler.active} of ${live} runs train at a time, taking turns (${new URLSearchParams(location.search).has('parallel') ? `?parallel=${scheduler.slots}` : `this machine has ${cores} cores, one is kept for the page${scheduler.slots < cores - 1 ? ', and each run has several workers (?workers)' : ''}`}); each run's env steps/s counts only its turns`;
}

/** How many workers step a run's envs, where more than one or fewer than asked (the why in its title). */
function workers(r) {
  if (r.workersNote) return ` <small title="${escape(r.workersNote)}">(${r.workers ?? 1} worker${r.workers > 1 ? 's' : ''}: why?)</small>`;
  return r.workers > 1 ? ` <small>(${r.workers} workers)</small>` : '';
}

/** The table's HTML for `runs`, `selected` highlighted, and the scheduler's turns in its caption. */
export function tableHtml(runs, selected, scheduler) {
  const it = (v) => (v === undefined || v === null ? '–' : String(v));
  const rows = runs.map((r, i) => `<tr class="${r === selected ? 'sel' : ''}${r.held ? ' held' : ''}" data-i="${i}" title="click to select this run and watch its walker">
      <td><span class="swatch" style="background:${r.series.colour}"></span>${escape(r.series.label)}${status(r, i)}</td>
      <td>${r.steps.toLocaleString()}</td><td>${r.iteration}</td><td>${r.episodes}</td>
      <td>${Math.round(r.sps).toLocaleString()}${workers(r)}</td><td>${r.seconds.toFixed(1)}</td>
      <td>${it(r.firstMax300)}</td><td>${it(r.firstMean300)}</td>
      <td><button type="button" data-remove="${i}" title="stop and remove this run">✕</button></td></tr>`);
  const solved = solvedThreshold();
  const caption = scheduler ? turns(runs, scheduler) : '';
  return `${caption ? `<caption>${escape(caption)}</caption>` : ''}<thead><tr><th>run (click to select)</th><th>env steps</th><th>iterations</th><th>episodes</th>
      <th>env steps/s</th><th>training s</th><th>${solved} by the study's rule (iteration)</th>
      <th>${solved} by the ${solvedEpisodes()}-episode mean (iteration)</th><th></th></tr></thead>
      <tbody>${rows.join('') || '<tr><td colspan="9">no run yet: press Start</td></tr>'}</tbody>`;
}
