// A run's periodic evaluation, as the CLI's `--eval-every` with `--until-solved`: with the form's
// *Check for solved* box (`?eval=1` in a link) a new run's worker scores its policy every
// EVAL_STEPS env steps on the 100 selection seeds (the CLI's, from Rust), shared with its helper
// workers (www/worker.js), giving up on an evaluation once a solve is out of reach or unlikely
// (EVAL_STOP); the run's row shows the last score and when the run first solved by Rust's rule —
// its training and evaluation seconds to then, and env steps. Evaluations cost time (a few seconds each on one core), so they are
// off by default.
import { solvedThreshold } from './wasm.js';
import { escape } from './html.js';

/** Env steps between evaluations: the CLI's cadence for tuned A2C (1600 iterations of 128 steps) and tuned PPO (50 of 4096). */
export const EVAL_STEPS = 204800;

/**
 * When an evaluation gives up (`wl train --eval-stop`): `likely`, once a solving mean is a
 * less than 1-in-1000 chance as well as once it is out of reach. On the CLI's fifteen runs of
 * seeds 306-320 it cut evaluation by 27% and changed no stop (docs/solve/README.md).
 */
export const EVAL_STOP = 'likely';

/** Takes in an evaluation a run's 'progress' carried. */
export function noteEvaluation(run, e) {
  run.evalSeconds = (run.evalSeconds ?? 0) + e.seconds;
  run.evaluation = e;
  if (e.solved && !run.solvedAt) run.solvedAt = { steps: e.steps, mean: e.mean, trainSeconds: run.seconds, evalSeconds: run.evalSeconds };
}

/** What a run's row says of its evaluations ('' without any). */
export function evaluationHtml(r) {
  const s = r.solvedAt;
  if (s) {
    const total = s.trainSeconds + s.evalSeconds;
    return ` <strong class="solved" title="a mean of ${s.mean.toFixed(1)} over the 100 selection seeds, after ${s.trainSeconds.toFixed(1)} s of training and ${s.evalSeconds.toFixed(1)} s of evaluation">solved after ${total.toFixed(0)} s (${s.steps.toLocaleString()} env steps)</strong>`;
  }
  const e = r.evaluation;
  if (!e) return '';
  // An evaluation that stopped early played only the episodes that made it give up, and says
  // why (Rust's words; one saved before they were kept gave up by the bound).
  const why = e.reason ?? 'it cannot solve';
  const over = e.stoppedEarly ? ` over ${e.episodes} episodes, stopped: ${escape(why)}` : ` (${solvedThreshold()} solves)`;
  return ` <em class="eval">evaluated ${e.mean.toFixed(1)}${over} at ${e.steps.toLocaleString()} env steps</em>`;
}
