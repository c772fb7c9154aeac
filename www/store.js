// The page's saved runs, in IndexedDB: one record per run with its config, colour, table row,
// episodes (the CLI's CSV rows, from which the curve is rebuilt) and latest checkpoint (the
// wasm Trainer's, the CLI's format). When the storage quota runs out, the oldest runs'
// checkpoints go first; their curves and rows stay.
const DB_NAME = 'walker-lab';
const STORE = 'runs';
const VERSION = 1;

function request(r) {
  return new Promise((resolve, reject) => {
    r.onsuccess = () => resolve(r.result);
    r.onerror = () => reject(r.error);
  });
}

function done(tx) {
  return new Promise((resolve, reject) => {
    tx.oncomplete = () => resolve();
    tx.onerror = () => reject(tx.error);
    tx.onabort = () => reject(tx.error ?? new Error('transaction aborted'));
  });
}

const isQuota = (e) => e?.name === 'QuotaExceededError';

/** What a stored record must hold to be a run; the reason it is refused otherwise. */
export function checkRecord(r) {
  if (typeof r !== 'object' || r === null) return 'not an object';
  if (!Number.isFinite(r.id)) return `id ${JSON.stringify(r.id)} is not a number`;
  const c = r.cfg;
  if (typeof c !== 'object' || c === null) return 'no config';
  for (const [field, type] of [['algo', 'string'], ['preset', 'string'], ['seed', 'number'], ['hardcore', 'boolean'], ['overrides', 'object']]) {
    if (typeof c[field] !== type) return `config field ${field} is ${JSON.stringify(c[field])}, not a ${type}`;
  }
  if (c.evaluate !== undefined && !(Number.isInteger(c.evaluate) && c.evaluate >= 0)) return `config field evaluate is ${JSON.stringify(c.evaluate)}, not a whole number of env steps`;
  if (typeof r.csv !== 'string') return 'no episodes';
  if (r.checkpoint !== null && typeof r.checkpoint !== 'string') return 'its checkpoint is not text';
  if (typeof r.row !== 'object' || r.row === null) return 'no table row';
  // The row's scores (www/evaluation.js draws them): numbers where it reads numbers.
  for (const [name, fields] of [['evaluation', ['steps', 'mean']], ['solvedAt', ['steps', 'mean', 'trainSeconds', 'evalSeconds']]]) {
    const v = r.row[name];
    if (v === null || v === undefined) continue;
    if (typeof v !== 'object') return `row field ${name} is ${JSON.stringify(v)}, not an object`;
    const bad = fields.concat(v.stoppedEarly ? ['episodes'] : []).find((f) => !Number.isFinite(v[f]));
    if (bad) return `row field ${name}.${bad} is ${JSON.stringify(v[bad])}, not a number`;
    if (v.reason !== undefined && v.reason !== null && typeof v.reason !== 'string') return `row field ${name}.reason is ${JSON.stringify(v.reason)}, not text`;
  }
  return null;
}

/**
 * The record saved for `run` (www/runs.js's run object) with its worker's `checkpoint`: what a
 * reload or a restart goes back to. A run marked unsaved keeps no checkpoint; without a new
 * one, the last saved one stays.
 */
export function recordOf(run, checkpoint) {
  return {
    id: run.id, label: run.series.label, cfg: run.cfg, colour: run.series.colour, paused: run.paused,
    checkpoint: run.unsaved ? null : checkpoint ?? run.saved?.checkpoint ?? null, csv: run.csv.join(''),
    row: {
      steps: run.steps, iteration: run.iteration, seconds: run.seconds, firstMax300: run.firstMax300 ?? null,
      firstMean300: run.firstMean300 ?? null, diverged: run.diverged ?? null,
      evaluation: run.evaluation ?? null, solvedAt: run.solvedAt ?? null, evalSeconds: run.evalSeconds ?? 0,
    },
    savedAt: Date.now(),
  };
}

/**
 * A saved row's fields as the run object holds them (the inverse of `recordOf`'s row). The
 * evaluations are those up to the checkpoint: a resumed worker repeats the later ones, to the
 * same scores.
 */
export function rowFields(row) {
  const steps = row.steps ?? 0, seconds = row.seconds ?? 0;
  return {
    steps, iteration: row.iteration ?? 0, seconds, sps: steps / Math.max(seconds, 1e-9),
    firstMax300: row.firstMax300 ?? undefined, firstMean300: row.firstMean300 ?? undefined,
    evaluation: row.evaluation ?? undefined, solvedAt: row.solvedAt ?? undefined, evalSeconds: row.evalSeconds ?? 0,
  };
}

export class RunStore {
  #db;

  constructor(db) { this.#db = db; }

  /** The store, or null (with the reason) where IndexedDB is missing or refuses. */
  static async open() {
    if (typeof indexedDB === 'undefined') return { store: null, why: 'this browser has no IndexedDB' };
    try {
      const open = indexedDB.open(DB_NAME, VERSION);
      open.onupgradeneeded = () => open.result.createObjectStore(STORE, { keyPath: 'id' });
      return { store: new RunStore(await request(open)), why: null };
    } catch (e) {
      return { store: null, why: `IndexedDB refused: ${e?.message ?? e}` };
    }
  }

  /** Every stored record, oldest run first (ids are creation times). */
  async all() {
    const tx = this.#db.transaction(STORE, 'readonly');
    const records = await request(tx.objectStore(STORE).getAll());
    return records.sort((a, b) => (a?.id ?? 0) - (b?.id ?? 0));
  }

  /**
   * Saves `record`. When the quota runs out, drops the oldest other run's checkpoint (keeping
   * its curve and row) and tries again; returns the { id, label } of each run whose checkpoint
   * was dropped. Throws the quota error if the record does not fit even then.
   */
  async put(record) {
    const dropped = [];
    for (;;) {
      try {
        await this.#write((s) => s.put(record));
        return dropped;
      } catch (e) {
        if (!isQuota(e)) throw e;
        const victim = (await this.all()).find((r) => r.id !== record.id && typeof r.checkpoint === 'string');
        if (!victim) throw e;
        victim.checkpoint = null;
        victim.checkpointDropped = true;
        await this.#write((s) => s.put(victim));
        dropped.push({ id: victim.id, label: victim.label ?? `run ${victim.id}` });
      }
    }
  }

  async delete(id) { await this.#write((s) => s.delete(id)); }

  async clear() { await this.#write((s) => s.clear()); }

  async #write(action) {
    // 'strict': the transaction completes once the write is flushed to disk, so a run the page
    // calls saved survives a browser or machine crash, not only a reload.
    const tx = this.#db.transaction(STORE, 'readwrite', { durability: 'strict' });
    const finished = done(tx);
    action(tx.objectStore(STORE));
    await finished;
  }
}

/** The episodes of a record's CSV rows (the CLI's columns) as the chart's arrays. */
export function episodesOf(csv) {
  const returns = [], steps = [], iterations = [];
  for (const line of csv.split('\n')) {
    if (!line) continue;
    const [, step, iteration, ret] = line.split(',');
    steps.push(Number(step));
    iterations.push(Number(iteration));
    returns.push(Number(ret));
  }
  return { returns, steps, iterations };
}
