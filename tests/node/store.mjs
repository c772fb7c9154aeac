// The page's saved-run record (www/store.js) without a browser: what `recordOf` writes passes
// `checkRecord`, `rowFields` reads back the row it wrote, and records that are not runs are
// refused by name. Usage: node tests/node/store.mjs
import assert from 'node:assert/strict';
import { checkRecord, episodesOf, recordOf, rowFields } from '../../www/store.js';

const run = {
  id: 1766570000000, cfg: { algo: 'a2c', preset: 'tuned', seed: 3, hardcore: false, overrides: { lambda: 0.9 }, evaluate: 204800 },
  series: { label: 'a2c tuned λ 0.9 seed 3', colour: '#1f77b4' }, paused: true, unsaved: null, saved: null,
  csv: ['0,812,6,-97.5,812\n', '1,1650,12,-101.25,838\n'],
  steps: 4096, iteration: 32, seconds: 2.5, firstMax300: undefined, firstMean300: 17, diverged: null,
  evaluation: { steps: 2048, mean: 12.5 }, solvedAt: undefined, evalSeconds: 0.75,
};

const rec = recordOf(run, 'CHECKPOINT');
assert.equal(checkRecord(rec), null, 'a written record is a run');
assert.equal(rec.checkpoint, 'CHECKPOINT');
assert.equal(rec.csv, run.csv.join(''));
const back = rowFields(rec.row);
for (const k of ['steps', 'iteration', 'seconds', 'firstMax300', 'firstMean300', 'evaluation', 'solvedAt', 'evalSeconds']) {
  assert.deepEqual(back[k], run[k], `row field ${k} reads back as written`);
}
assert.equal(back.sps, 4096 / 2.5);
assert.deepEqual(episodesOf(rec.csv), { returns: [-97.5, -101.25], steps: [812, 1650], iterations: [6, 12] });

// Without a new checkpoint the last saved one stays; a run marked unsaved keeps none.
assert.equal(recordOf({ ...run, saved: rec }, null).checkpoint, 'CHECKPOINT');
assert.equal(recordOf({ ...run, saved: rec, unsaved: 'storage is full' }, 'NEWER').checkpoint, null);
// A row saved before the evaluation fields existed reads as no evaluations.
assert.deepEqual(rowFields({ steps: 10, iteration: 1, seconds: 0 }).evaluation, undefined);
assert.equal(rowFields({}).steps, 0);

const refused = (r) => checkRecord(r) ?? assert.fail(`accepted ${JSON.stringify(r)}`);
assert.match(refused(null), /not an object/);
assert.match(refused({ ...rec, id: 'x' }), /id "x" is not a number/);
assert.match(refused({ ...rec, cfg: { ...rec.cfg, seed: '3' } }), /config field seed is "3", not a number/);
assert.match(refused({ ...rec, cfg: { ...rec.cfg, evaluate: -1 } }), /config field evaluate is -1/);
assert.match(refused({ ...rec, checkpoint: 7 }), /checkpoint is not text/);
assert.match(refused({ ...rec, row: { ...rec.row, evaluation: { steps: 1, mean: 'NaN' } } }), /row field evaluation.mean is "NaN", not a number/);
assert.match(refused({ ...rec, row: { ...rec.row, evaluation: { steps: 1, mean: 2, reason: 7 } } }), /row field evaluation.reason is 7, not text/);
console.log('store: a saved record reads back as written; bad records are refused by name');
