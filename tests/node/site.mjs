// The static site scripts/build-site.sh writes, checked file by file as a plain host would serve
// it: every file the page loads is there (index.html's <link> and <script>, then the module graph
// from its script: static and dynamic imports, `new URL(..., import.meta.url)` — the worker,
// wasm-bindgen's .wasm — and 'www/...' paths the page fetches, such as the pretrained walker);
// every file under the repo's www/ of a kind the script ships is there; each compressible file
// has a .gz and a .br beside it that decompress to exactly its bytes (the .gz without a name or
// time stamp, as gzip -n writes); and nothing else leaks in (source maps, .d.ts, tests,
// package.json, files from outside www/). Then the same checks run on a copy of the site with one
// planted defect of each kind and must name every one, so this test can fail.
// Usage: node tests/node/site.mjs [dist] [repo root, for its www/; default .]
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';

const site = path.resolve(process.argv[2] ?? 'dist');
const repo = path.resolve(process.argv[3] ?? '.');

const SHIPPED = /\.(html|js|css|json|wasm|png|svg)$/;
const COMPRESSIBLE = /\.(html|js|css|json|wasm|svg)$/;
// The files the brief of the site names; if the crawl below misses one, the crawl is broken.
const MUST_LOAD = ['index.html', 'sw.js', 'www/style.css', 'www/main.js', 'www/wasm.js', 'www/worker.js', 'www/shard.js',
  'www/pkg/walker_lab.js', 'www/pkg/walker_lab_bg.wasm', 'www/pretrained/walker.json'];

/** Every file under `dir`, as '/'-separated paths relative to it (dot files included). */
function walk(dir, prefix = '') {
  return fs.readdirSync(dir, { withFileTypes: true }).flatMap((e) => {
    const rel = prefix + e.name;
    return e.isDirectory() ? walk(path.join(dir, e.name), `${rel}/`) : [rel];
  });
}

/** A URL in the page resolved to a site path ('www/x.js'), or null for data:, other hosts, anchors. */
function sitePath(ref, fromFile) {
  if (/^(data:|[a-z]+:|\/\/|#)/i.test(ref)) return null;
  const u = new URL(ref, new URL(fromFile, 'http://site/'));
  return u.host === 'site' ? decodeURIComponent(u.pathname.slice(1)) : null;
}

/** What a module loads: imports and `new URL(..., import.meta.url)` relative to it, 'www/...' paths relative to the page. */
function moduleRefs(file, text) {
  const code = text.replace(/\/\*[\s\S]*?\*\//g, '').replace(/(^|[^:'"`\\])\/\/.*$/gm, '$1');
  const own = [
    /\bimport\b(?!\s*[.(])[^'"`();]*?\bfrom\s*['"]([^'"]+)['"]/g, // import x from '...'
    /\bimport\s*['"]([^'"]+)['"]/g, // import '...'
    /\bexport\b[^'"`();]*?\bfrom\s*['"]([^'"]+)['"]/g, // export ... from '...'
    /\bimport\s*\(\s*['"]([^'"]+)['"]\s*\)/g, // import('...')
    /\bnew\s+URL\s*\(\s*['"]([^'"]+)['"]\s*,\s*import\.meta\.url\s*\)/g, // new URL('...', import.meta.url)
  ].flatMap((re) => [...code.matchAll(re)].map((m) => sitePath(m[1], file)));
  const page = [...code.matchAll(/['"`](www\/[^'"`\s]+\.[a-z0-9]+)['"`]/g)].map((m) => sitePath(m[1], 'index.html'));
  return [...own, ...page].filter(Boolean);
}

/** The files the page loads, starting from index.html. */
function pageFiles(dir, problems) {
  const seen = new Set(['index.html']);
  const queue = ['index.html'];
  while (queue.length) {
    const file = queue.shift();
    const full = path.join(dir, file);
    if (!fs.existsSync(full)) continue; // reported by the caller
    const text = fs.readFileSync(full, 'utf8');
    let refs = [];
    if (file.endsWith('.html')) {
      refs = [...text.matchAll(/<(?:link|script|img|source)\b[^>]*?\b(?:href|src)\s*=\s*["']([^"']+)["']/gi)]
        .map((m) => sitePath(m[1], file)).filter(Boolean);
    } else if (file.endsWith('.js')) {
      refs = moduleRefs(file, text);
      if (/sourceMappingURL/.test(text)) problems.push(`${file} points at a source map`);
    }
    for (const r of refs) if (!seen.has(r)) { seen.add(r); queue.push(r); }
  }
  return seen;
}

/** Every problem of the site in `dir`, as sentences; empty when it is right. */
function problems(dir) {
  const out = [];
  const files = walk(dir);
  const present = new Set(files);
  const loaded = pageFiles(dir, out);
  for (const f of MUST_LOAD) if (!loaded.has(f)) out.push(`the page no longer loads ${f} (or the crawl missed it)`);
  for (const f of [...loaded].sort()) if (!present.has(f)) out.push(`missing ${f}, which the page loads`);

  const repoWww = path.join(repo, 'www');
  if (fs.existsSync(repoWww)) {
    for (const f of walk(repoWww, 'www/')) {
      if (SHIPPED.test(f) && !/\/\.|\.test\.|\.spec\.|^www\/pkg\/package\.json$/.test(f) && !present.has(f)) {
        out.push(`missing ${f}, which is in the repo's www/`);
      }
    }
  }

  for (const f of files) {
    const base = f.replace(/\.(gz|br)$/, '');
    if (f === '.nojekyll') continue;
    if (f === '_headers') {
      if (!/Cross-Origin-Embedder-Policy: require-corp/.test(fs.readFileSync(path.join(dir, f), 'utf8'))) out.push('_headers does not isolate the page');
      continue;
    }
    if (!['index.html', 'sw.js'].includes(base) && !base.startsWith('www/')) out.push(`${f} is outside index.html, sw.js and www/`);
    if (/\.map$|\.d\.ts$|\.ts$|(^|\/)package(-lock)?\.json$|(^|\/)\.|\.test\.|\.spec\.|(^|\/)tests?\//.test(base)) {
      out.push(`${f} should not be on the site`);
    } else if (!SHIPPED.test(base)) {
      out.push(`${f} is not a kind of file the site ships`);
    }
    if (f !== base) {
      if (!present.has(base)) { out.push(`${f} has no original beside it`); continue; }
      if (!COMPRESSIBLE.test(base)) out.push(`${f} compresses a file that is already compressed`);
      const packed = fs.readFileSync(path.join(dir, f));
      let bytes;
      try {
        bytes = f.endsWith('.gz') ? zlib.gunzipSync(packed) : zlib.brotliDecompressSync(packed);
      } catch (e) {
        out.push(`${f} does not decompress: ${e.message}`);
        continue;
      }
      if (!bytes.equals(fs.readFileSync(path.join(dir, base)))) out.push(`${f} does not decompress to ${base}'s bytes`);
      if (f.endsWith('.gz') && ((packed[3] & 0x08) !== 0 || packed.readUInt32LE(4) !== 0)) {
        out.push(`${f} records a file name or time stamp (gzip -n does not)`);
      }
    } else if (COMPRESSIBLE.test(f)) {
      for (const ext of ['.gz', '.br']) if (!present.has(f + ext)) out.push(`${f} has no ${ext} beside it`);
    }
  }
  if (!present.has('.nojekyll')) out.push('no .nojekyll (GitHub Pages would run Jekyll over the site)');
  if (!present.has('_headers')) out.push('no _headers (the COOP/COEP headers for hosts that read it)');
  return out;
}

assert.ok(fs.existsSync(path.join(site, 'index.html')), `${site} has no index.html: run scripts/build-site.sh first`);
const found = problems(site);
assert.deepEqual(found, [], `the site in ${site} is not right:\n  ${found.join('\n  ')}`);
const loaded = pageFiles(site, []);
const packed = walk(site).filter((f) => /\.(gz|br)$/.test(f));
console.log(`site: the ${loaded.size} files the page loads are in ${process.argv[2] ?? 'dist'}/; `
  + `${packed.length} .gz/.br copies decompress to their originals; nothing else is there`);

// The same checks must catch one planted defect of each kind.
const copy = fs.mkdtempSync(path.join(os.tmpdir(), 'walker-lab-site-'));
try {
  fs.cpSync(site, copy, { recursive: true });
  const at = (f) => path.join(copy, f);
  fs.rmSync(at('www/worker.js')); // loaded only through new Worker(new URL(...))
  fs.rmSync(at('www/pretrained/walker.json.gz'));
  fs.rmSync(at('_headers'));
  fs.writeFileSync(at('www/pkg/walker_lab_bg.wasm.br'), zlib.brotliCompressSync(Buffer.from('not the wasm')));
  fs.writeFileSync(at('www/main.js.gz'), fs.readFileSync(at('www/main.js.gz')).subarray(0, 40));
  fs.writeFileSync(at('www/pkg/walker_lab.d.ts'), 'export {};\n');
  fs.writeFileSync(at('www/main.js.map'), '{}');
  fs.mkdirSync(at('tests'));
  fs.writeFileSync(at('tests/site.mjs'), '');
  const planted = [
    /^missing www\/worker\.js, which the page loads$/,
    /^www\/pretrained\/walker\.json has no \.gz beside it$/,
    /^no _headers /,
    /^www\/pkg\/walker_lab_bg\.wasm\.br does not decompress to /,
    /^www\/main\.js\.gz does not decompress: /,
    /^www\/pkg\/walker_lab\.d\.ts should not be on the site$/,
    /^www\/main\.js\.map should not be on the site$/,
    /^tests\/site\.mjs is outside index\.html, sw\.js and www\/$/,
  ];
  const caught = problems(copy);
  for (const re of planted) assert.ok(caught.some((p) => re.test(p)), `a planted defect went unnoticed (${re}); found:\n  ${caught.join('\n  ')}`);
  console.log(`site: each of ${planted.length} planted defects is named (${caught.length} problems in the damaged copy)`);
} finally {
  fs.rmSync(copy, { recursive: true, force: true });
}
