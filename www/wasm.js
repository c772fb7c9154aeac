// The wasm package, initialised once for every module of the page (not the worker, which has
// its own copy). Importing from here rather than from ./pkg/walker_lab.js means a module can call
// the exports at its top level: this module's top-level await finishes before any importer runs.
import init from './pkg/walker_lab.js';

const exports = await init();

export * from './pkg/walker_lab.js';

/** The page's wasm linear memory in bytes (the workers each have their own). */
export const wasmBytes = () => exports.memory.buffer.byteLength;
