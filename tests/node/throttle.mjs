// The page's redraw throttle (www/throttle.js) without a browser: marked work runs at once the
// first time, then at most once per interval however often it is marked, never when unmarked,
// and work done out of turn restarts the wait. Usage: node tests/node/throttle.mjs
import assert from 'node:assert/strict';
import { Throttle } from '../../www/throttle.js';

const t = new Throttle(250);
assert.equal(t.take(0), false, 'nothing marked: nothing to do');
t.mark();
assert.equal(t.due, true);
assert.equal(t.take(10), true, 'the first marked work runs at once');
assert.equal(t.due, false, 'taking it clears the mark');
assert.equal(t.take(20), false, 'unmarked, it does not run again');

// Marked on every 16 ms frame for a second: it runs at 10 (above), then every ≥ 250 ms.
const ran = [];
for (let now = 26; now <= 1010; now += 16) {
  t.mark();
  if (t.take(now)) ran.push(now);
}
assert.deepEqual(ran, [266, 522, 778], 'at most once per 250 ms');
for (let i = 1; i < ran.length; i++) assert.ok(ran[i] - ran[i - 1] >= 250);
assert.equal(t.due, true, 'the last frames\' mark is still due');

// Done out of turn (the user selected a run): the mark is cleared and the wait starts again.
t.done(1020);
assert.equal(t.due, false);
t.mark();
assert.equal(t.take(1100), false, 'within 250 ms of the out-of-turn run');
assert.equal(t.take(1270), true, '250 ms after it');

assert.throws(() => new Throttle(NaN), /must be a number of ms ≥ 0, not NaN/);
assert.throws(() => new Throttle(-1), /not -1/);
console.log('throttle: ok');
