// Which runs train at once. Six workers on a 2-core machine leave the page's frames no core
// (18 fps measured), so at most `slots` workers train at a time — one fewer than the machine's
// cores (navigator.hardwareConcurrency − 1, divided by the workers of a run, `?workers=N`; at least 1;
// `?parallel=N` sets it) — and the others
// are parked (www/worker.js 'hold', which saves the parked run's checkpoint). Turns rotate every TURN_MS, the run
// that waited longest going next, so every run keeps progressing; a paused, crashed or diverged
// run takes no turn.
export const TURN_MS = 2000;

/** The slots for this machine: its cores less one for the page, shared by runs of `workers` workers each, at least one. */
export const defaultSlots = (workers = 1) => Math.max(1, Math.floor(((navigator.hardwareConcurrency || 2) - 1) / workers));

export class Scheduler {
  #turnAt = -Infinity;

  constructor(slots = defaultSlots()) {
    this.slots = slots;
    /** How many runs train now. */
    this.active = 0;
  }

  /** Whether a run may train: has a worker and is neither paused, crashed nor diverged. */
  static ready(run) { return !!run.worker && !run.paused && !run.crashed && !run.diverged; }

  /** Gives the runs their turns: at the start of each turn, or at once when `now` is null (a run came or went). */
  tick(now, runs) {
    const t = now ?? performance.now();
    if (now !== null && t - this.#turnAt < TURN_MS) return;
    this.#turnAt = t;
    const ready = runs.filter(Scheduler.ready);
    // Round robin: whoever's turn began longest ago (never: 0) goes first.
    const order = [...ready].sort((a, b) => (a.lastTurn ?? 0) - (b.lastTurn ?? 0) || a.id - b.id);
    const go = new Set(order.slice(0, this.slots));
    for (const r of ready) {
      const hold = !go.has(r);
      if (!hold) r.lastTurn = t;
      if (r.held === hold) continue;
      r.held = hold;
      r.worker.postMessage({ type: 'hold', on: hold });
      if (!hold) r.lastMessageAt = t; // the watchdog counts from the run's turn
    }
    this.active = go.size;
  }
}
