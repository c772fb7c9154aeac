// Work that is marked due often (new episodes, a row that changed) and done at most every few
// hundred ms on the animation frame's clock, so that drawing it does not cost the page its frame
// rate (www/runs.js: the reward chart and the runs table).

export class Throttle {
  #ms;
  #due = false;
  #at = -Infinity;

  /** `ms`: the least time between two runs of the work. */
  constructor(ms) {
    if (!(ms >= 0)) throw new Error(`a throttle's interval must be a number of ms ≥ 0, not ${ms}`);
    this.#ms = ms;
  }

  /** Whether work is marked and not yet done. */
  get due() { return this.#due; }

  /** Marks the work due. */
  mark() { this.#due = true; }

  /** Whether marked work may be done at `now` (ms); when it may, the mark is taken and the wait starts again. */
  take(now) {
    if (!this.#due || now - this.#at < this.#ms) return false;
    this.#due = false;
    this.#at = now;
    return true;
  }

  /** The work was done at `now` out of turn (the user asked for it): the mark is cleared and the wait starts again. */
  done(now) {
    this.#due = false;
    this.#at = now;
  }
}
