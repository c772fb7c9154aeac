// One training run, off the main thread, at full speed. The page sends
//   { type: 'start', algo, preset, overrides, hardcore, seed }  → replies 'started' or 'error'
//   { type: 'start', checkpoint }    a saved run, resumed bit for bit → 'started' or 'error'
//     (either may say paused: true or held: true, to start without training yet, and
//     workers: N to share the run's envs with N − 1 helper workers, www/shard.js: the same bits,
//     faster; only where the page is cross-origin isolated, else one worker, and 'started'
//     says so: { workers, workersNote }; and evaluate: N to score the policy every N env steps
//     as the CLI's --eval-every does, on the 100 selection seeds: the slice's 'progress' then
//     carries evaluation: { steps, iteration, mean, solved, episodes, stoppedEarly, reason, seconds },
//     evalStop naming the rule by which an evaluation gives up, `wl train --eval-stop`'s)
//   { type: 'pause' } / { type: 'resume' }            'paused' carries a checkpoint
//   { type: 'set', overrides }                                  → replies 'set' or 'error'
//   { type: 'policy' }                                          → replies 'policy' (a download)
//   { type: 'lens', on }      keep each rollout for the page's λ lens (the selected run only)
//   { type: 'hold', on }      the page's scheduler parks a run while others use the cores
//                             (replies 'held' with its checkpoint), and lets it go on
// A run that diverges replies { type: 'diverged', message, iteration } once and stops; one whose
// trainer fails otherwise (a wasm trap) replies { type: 'crashed', message } and stops.
// and receives, as training runs, { type: 'progress', ... } with the episodes that ended in the
// slice (typed arrays for the chart, CSV rows in the CLI's schema for the download), the
// iterations at which 300 was first reached (by an iteration's best episode and by the mean of
// the last 100; undefined until then), and every second or so the newest policy file for the
// viewer, and every few seconds the run's checkpoint (the page saves it with the episodes so far),
// and with the lens on, after each new iteration (at most every LENS_MS) what GAE read of its
// rollout (`Trainer.lensBatch()`, JSON for the page's `Lens`).
// All the maths is in Rust (the wasm Trainer).
import init, { Trainer, envShardBufferBytes, selectionSeeds, solvedEpisodes } from './pkg/walker_lab.js';

let trainer = null;
let running = false; // not paused by the user
let held = false; // parked by the page's scheduler
let lens = false;
let lensIteration = -1; // the iteration whose rollout was last posted for the lens
let lastLensPost = 0;
let lastPolicyPost = 0;
let policyIteration = 0; // the iteration of the last policy posted
let preset = null; // kept in checkpoints, for the policy files of a resumed run
let lastCheckpoint = 0;
let evalEvery = 0; // env steps between evaluations (0: none)
let nextEval = Infinity; // the env step at or after which the next evaluation comes
let evalStop = 'bound'; // when an evaluation gives up (the page sends its rule)
const SLICE = 1024; // env steps per slice: small enough to answer messages within ~0.1 s
const CHECKPOINT_MS = 3000; // how often a running run's checkpoint is posted for saving
const LENS_MS = 1000; // how often at most the lens's rollout is posted

const checkpoint = () => trainer.checkpoint(JSON.stringify({ preset }));

const ready = init();
let wasm = null; // the module's exports, for its memory size
ready.then((exports) => { wasm = exports; });

/** This worker's memory: the wasm module's linear memory and, where the browser says, the JS heap. */
const memory = () => ({ wasm: wasm?.memory.buffer.byteLength ?? 0, heap: self.performance?.memory?.usedJSHeapSize ?? null });

let helpers = []; // the helper workers (www/shard.js), kept from run to run

/** One helper's answer to its share: resolves on 'ready', rejects naming the helper. */
function shareWith(h, msg) {
  return new Promise((resolve, reject) => {
    const w = helpers[h];
    w.onmessage = (e) => {
      if (e.data.type === 'ready') resolve();
      else if (e.data.type === 'error') reject(new Error(`env worker ${h + 1}: ${e.data.message}`));
    };
    w.onerror = (e) => { e.preventDefault?.(); reject(new Error(`env worker ${h + 1} failed: ${e.message ?? 'no message'}`)); };
    w.postMessage(msg);
  });
}

/**
 * Shares the new trainer's envs with helpers so that `workers` workers step them (this one
 * included). Returns { workers, workersNote }: how many step them, and why fewer than asked.
 */
async function shareEnvs(workers) {
  if (workers <= 1) return { workers: 1, workersNote: null };
  if (!self.crossOriginIsolated) {
    return { workers: 1, workersNote: `one worker, not ${workers}: the page is not cross-origin isolated (no SharedArrayBuffer)` };
  }
  const shares = Array.from(trainer.envShares(workers));
  if (shares.length < 2) return { workers: 1, workersNote: 'one worker: the run has a single env' };
  while (helpers.length < shares.length - 1) helpers.push(new Worker(new URL('./shard.js', import.meta.url), { type: 'module' }));
  const env = trainer.envConfigJson();
  const pool = trainer.envPoolJson();
  const buffers = shares.slice(1).map(() => new SharedArrayBuffer(envShardBufferBytes()));
  let from = shares[0];
  const answers = shares.slice(1).map((n, h) => {
    const msg = { type: 'shard', env, pool, from, to: from + n, buffer: buffers[h] };
    from += n;
    return shareWith(h, msg);
  });
  await Promise.all(answers);
  trainer.shareEnvs(buffers, Uint32Array.from(shares));
  const note = shares.length < workers ? `${shares.length} workers, not ${workers}: one env each at most` : null;
  return { workers: shares.length, workersNote: note };
}

function post(msg, transfer) {
  self.postMessage(msg, transfer ?? []);
}

/** Scores the policy as it is now on the selection seeds (shared with the helpers). */
function evaluate() {
  const t0 = performance.now();
  // Racing to *solved*, as the CLI's --until-solved: an evaluation gives up by the page's rule.
  const r = trainer.evaluate(selectionSeeds(), solvedEpisodes(), evalStop);
  nextEval = (Math.floor(trainer.globalStep / evalEvery) + 1) * evalEvery;
  return { steps: trainer.globalStep, iteration: trainer.iteration, mean: r.mean, solved: r.solved, episodes: r.returns.length, stoppedEarly: r.stoppedEarly, reason: r.reason, seconds: (performance.now() - t0) / 1000 };
}

let generation = 0;
/** Trains slice after slice while the run is neither paused nor held; a newer call takes over. */
async function loop() {
  const me = ++generation;
  while (me === generation && running && !held && trainer) {
    const t0 = performance.now();
    let ended, seconds, evaluation;
    try {
      ended = trainer.train(SLICE);
      seconds = (performance.now() - t0) / 1000; // training only: an evaluation is timed apart
      if (trainer.globalStep >= nextEval) evaluation = evaluate();
    } catch (e) {
      running = false;
      // A diverged run (a non-finite loss, gradient, parameter or action) stops for good.
      const diverged = trainer.diverged;
      if (diverged) post({ type: 'diverged', message: diverged, iteration: trainer.iteration });
      else post({ type: 'crashed', message: String(e.message ?? e) });
      return;
    }
    const msg = {
      type: 'progress',
      globalStep: trainer.globalStep,
      iteration: trainer.iteration,
      sliceSeconds: seconds,
      episodes: ended,
      returns: trainer.episodeReturns(),
      steps: trainer.episodeSteps(),
      episodeIterations: trainer.episodeIterations(),
      csv: trainer.episodesCsv(),
      firstMax300: trainer.firstMax300,
      firstMean300: trainer.firstMean300,
      memory: memory(),
      evaluation,
    };
    const now = performance.now();
    if (trainer.iteration !== policyIteration && now - lastPolicyPost > 1000) {
      msg.policy = trainer.exportPolicy();
      lastPolicyPost = now;
      policyIteration = trainer.iteration;
    }
    if (lens && trainer.iteration - 1 !== lensIteration && now - lastLensPost > LENS_MS) {
      msg.lens = trainer.lensBatch();
      if (msg.lens) { lensIteration = trainer.iteration - 1; lastLensPost = now; }
    }
    if (now - lastCheckpoint > CHECKPOINT_MS) {
      msg.checkpoint = checkpoint();
      lastCheckpoint = now;
    }
    post(msg, [msg.returns.buffer, msg.steps.buffer, msg.episodeIterations.buffer]);
    // Yield so that messages (pause, a new λ) are handled between slices.
    await new Promise((r) => setTimeout(r, 0));
  }
}

// Messages are handled one after another: a start waits for its helpers before the next message.
let queue = ready;
self.onmessage = (ev) => { queue = queue.then(() => handle(ev.data)); };

async function handle(m) {
  try {
    if (m.type === 'start') {
      running = false;
      trainer?.free();
      trainer = null;
      if (m.checkpoint !== undefined) {
        trainer = Trainer.fromCheckpoint(m.checkpoint);
        preset = JSON.parse(trainer.checkpointRun ?? '{}').preset ?? null;
      } else {
        trainer = new Trainer(m.algo, m.preset, JSON.stringify(m.overrides ?? {}), !!m.hardcore, m.seed);
        preset = m.preset;
      }
      let sharing;
      try {
        sharing = await shareEnvs(Math.max(1, Math.floor(m.workers ?? 1)));
      } catch (e) {
        // Helpers that took their share serve it until stopped: start afresh without them.
        for (const w of helpers) w.terminate();
        helpers = [];
        sharing = { workers: 1, workersNote: `one worker: ${e.message ?? e}` };
      }
      policyIteration = trainer.iteration;
      lastCheckpoint = performance.now();
      evalEvery = Math.max(0, Math.floor(m.evaluate ?? 0));
      evalStop = m.evalStop ?? 'bound';
      nextEval = evalEvery > 0 ? (Math.floor(trainer.globalStep / evalEvery) + 1) * evalEvery : Infinity;
      trainer.keepLens(lens);
      lensIteration = -1;
      post({
        type: 'started', config: JSON.parse(trainer.configJson()), policy: trainer.exportPolicy(),
        globalStep: trainer.globalStep, iteration: trainer.iteration, ...sharing,
      });
      running = !m.paused;
      held = !!m.held;
      if (running) loop();
    } else if (m.type === 'pause') {
      running = false;
      post({ type: 'paused', checkpoint: trainer && !trainer.diverged ? checkpoint() : undefined });
    } else if (m.type === 'resume') {
      if (trainer && !running) {
        running = true;
        loop();
      }
    } else if (m.type === 'set') {
      trainer.setConfig(JSON.stringify(m.overrides));
      post({ type: 'set', config: JSON.parse(trainer.configJson()) });
    } else if (m.type === 'lens') {
      lens = !!m.on;
      trainer?.keepLens(lens);
      lensIteration = -1;
    } else if (m.type === 'hold') {
      const was = held;
      held = !!m.on;
      // Parked between two slices: its checkpoint now, so a reload while it waits loses nothing.
      if (held && !was && trainer && !trainer.diverged) post({ type: 'held', checkpoint: checkpoint() });
      if (!held && running) loop();
    } else if (m.type === 'policy') {
      post({ type: 'policy', policy: trainer.exportPolicy() });
    }
  } catch (e) {
    post({ type: 'error', where: m.type, message: String(e.message ?? e) });
  }
}
