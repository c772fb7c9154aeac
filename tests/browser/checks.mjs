// The checks of a browser test that lists its failures together (lesson.mjs, look.mjs): every
// check runs, a failure is printed and kept and the next check still runs, and `finish` names the
// failed ones and exits 1 if there were any.

/** The checks of the test `who` (the name its lines start with). */
export function checks(who) {
  const failures = [];
  /** Runs one check: `fn` throws to fail it, and may return a note for the ok line. */
  async function check(name, fn) {
    try {
      const said = await fn();
      console.log(`${who}: ok: ${name}${said ? ` (${said})` : ''}`);
    } catch (e) {
      failures.push(name);
      console.log(`${who}: FAILED: ${name}: ${e.message ?? e}`);
    }
  }
  const fail = (message) => { throw new Error(message); };
  function finish() {
    if (failures.length) {
      console.log(`${who}: ${failures.length} check(s) failed: ${failures.join('; ')}`);
      process.exit(1);
    }
    console.log(`${who}: all checks passed`);
  }
  return { check, fail, finish };
}
