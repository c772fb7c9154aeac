// The run form: its fields with the range and default of the knob behind each (from Rust's
// tables, `knobs(algo)`), reading it as config overrides checked by the same Rust code as the
// CLI (`checkConfig`), its messages, the URL that holds it, and the GAE-weights picture.
// Which config knob a field sets, per algorithm, comes from Rust too (`formFields(algo)`).
import { knobs, formFields, checkConfig, gaeWeights, newSeed } from './wasm.js';
import { drawWeights } from './plot.js';
import { EVAL_STEPS } from './evaluation.js';

const $ = (id) => document.getElementById(id);

/** Configs hold f32 values: show them as the short decimals they were written as. */
export const short = (v) => (v === undefined || v === null ? '–' : Number(Number(v).toPrecision(6)));

/** The labels of the learning-rate field, by the knob it sets. */
const LR_LABELS = { alpha: 'α (learning rate)', actor_lr: 'learning rate (actor)' };

/** The form field ids and the config knob each sets for `algo` (null: the algorithm has none). */
export const knobFields = (algo) => JSON.parse(formFields(algo));

/** What a field is called on the page, without its notes: "λ" for "λ (GAE)". */
const fieldLabel = (id) => document.querySelector(`[data-knob="${id}"] label`).textContent.replace(/\(.*\)/, '').trim();

/** The URL's keys that are not form fields, and the values each may take. */
const URL_FLAGS = { run: ['0', '1'], renderer: ['auto', 'webgl2', 'canvas2d'], parallel: ['1', '2', '3', '4', '5', '6'], workers: ['1', '2', '3', '4', '5', '6', '7', '8'], isolate: ['0', '1'], tour: ['0', '1'], large: ['0', '1'] };

/** "a, b or c" */
const orList = (xs) => (xs.length < 2 ? xs.join('') : `${xs.slice(0, -1).join(', ')} or ${xs[xs.length - 1]}`);

/** Why the URL's value `v` cannot go into the form field `el` (null: it can). Numbers are checked by Rust at Start. */
function urlProblem(el, v) {
  if (el.tagName === 'SELECT') {
    const values = [...el.options].map((o) => o.value);
    return values.includes(v) ? null : `"${v}" is not ${orList(values)}`;
  }
  if (el.type === 'checkbox') return v === '0' || v === '1' ? null : `"${v}" is not 0 or 1`;
  return v.length > 64 ? `a value of ${v.length} characters is too long for a number` : null;
}

/**
 * What a knob does, what the study used, and what to expect if you raise it — every word from
 * Rust's knob table (`knobs(algo)`), as the CLI's `--help` and `config --knobs` say it.
 */
export function explain(k) {
  const what = k.doc.charAt(0).toUpperCase() + k.doc.slice(1);
  const raise = k.raise ? ` Raise it: ${k.raise}.` : '';
  const study = k.study ? `The study tried ${k.study.join(', ')} (its default: ${short(k.paper)})` : `The study used ${short(k.paper)}`;
  return `${what}. ${study}; our tuned preset ${short(k.tuned)}.${raise}`;
}

export class RunForm {
  /** The form's elements, by id: every input and select in #controls (they are also the URL's keys). */
  #inputs = [...document.querySelectorAll('#controls input[id], #controls select[id]')];
  /** The URL's query at load; a field given there keeps its value when the preset changes. */
  #params = new URLSearchParams(location.search);
  /** Field id → knob name for the current algorithm. */
  #fields = {};

  /** What was wrong with the URL's fields (each named with its value); the form kept its defaults there. */
  urlErrors = [];

  constructor() {
    this.load(location.search);
    for (const id of ['algo', 'preset']) {
      $(id).addEventListener('change', () => {
        for (const f of Object.keys(this.#fields)) this.#params.delete(f);
        this.#describeKnobs();
        this.saveUrl();
      });
    }
    $('new-seed').addEventListener('click', () => this.newSeed());
    for (const el of this.#inputs) {
      if (el.tagName === 'INPUT') el.addEventListener('input', () => { this.#redrawWeights(); this.saveUrl(); });
    }
  }

  /**
   * Fills the form from a URL query (`?algo=a2c&lambda=0.9`). A value a field cannot take is
   * named with its value in `urlErrors` and dropped, so a bad link still gives a working page.
   */
  load(search) {
    this.#params = new URLSearchParams(search);
    this.urlErrors = [];
    for (const el of this.#inputs) {
      if (!this.#params.has(el.id)) continue;
      const v = this.#params.get(el.id);
      const problem = urlProblem(el, v);
      if (problem) {
        this.urlErrors.push(`${el.id}: ${problem}`);
        this.#params.delete(el.id);
      } else if (el.type === 'checkbox') el.checked = v === '1';
      else el.value = v;
    }
    for (const [key, allowed] of Object.entries(URL_FLAGS)) {
      const v = this.#params.get(key);
      if (v !== null && !allowed.includes(v)) {
        this.urlErrors.push(`${key}: "${v}" is not ${orList(allowed)}`);
        this.#params.delete(key);
      }
    }
    this.#describeKnobs();
  }

  /** `?run=1`: the link asks to start training at once. */
  get autorun() { return this.#params.get('run') === '1'; }

  /** `?renderer=…`: the viewer's renderer ('auto' unless forced). */
  get renderer() { return this.#params.get('renderer') ?? 'auto'; }

  /** `?large=0|1`: large text (a projector link) or not, for this visit (null: as remembered). */
  get large() { const v = this.#params.get('large'); return v === null ? null : v === '1'; }

  /** `?tour=0|1`: keep the guided tour closed, or open it (null: open on a first visit). */
  get tour() { return this.#params.get('tour'); }

  /** `?parallel=N`: how many runs may train at once (null: the machine's cores less one). */
  get parallel() { const n = this.#params.get('parallel'); return n === null ? null : Number(n); }

  /** The *solved* box (`?eval=1`): a new run evaluates its policy periodically (www/evaluation.js). */
  get evaluate() { return $('eval').checked; }

  /** `?workers=N`: how many workers share a run's envs (null: www/isolation.js's default). */
  get workers() { const n = this.#params.get('workers'); return n === null || !URL_FLAGS.workers.includes(n) ? null : Number(n); }

  get hardcore() { return $('hardcore').checked; }

  /** Shows each knob field's range and the preset's default, and enables the fields the algorithm has. */
  #describeKnobs() {
    const algo = $('algo').value, preset = $('preset').value;
    const table = Object.fromEntries(JSON.parse(knobs(algo)).map((k) => [k.name, k]));
    this.#fields = knobFields(algo);
    for (const [id, name] of Object.entries(this.#fields)) {
      const box = document.querySelector(`[data-knob="${id}"] .range`);
      $(id).disabled = name === null;
      if (name === null) { box.textContent = `${$('algo').selectedOptions[0].text} has no ${fieldLabel(id)}`; continue; }
      if (id === 'lr') $('lr-label').textContent = LR_LABELS[name] ?? name;
      const k = table[name];
      const help = explain(k);
      $(id).title = help;
      const field = document.querySelector(`[data-knob="${id}"]`);
      (field.querySelector('.help') ?? field.appendChild(Object.assign(document.createElement('small'), { className: 'help' }))).textContent = help;
      const lo = k.min_inclusive ? '[' : '(', hi = k.max_inclusive ? ']' : ')';
      const def = short(k[preset]);
      box.textContent = `in ${lo}${k.min}, ${k.max}${hi}; default ${def} (${preset})`;
      if (!this.#params.has(id) && document.activeElement !== $(id)) $(id).placeholder = String(def);
    }
    this.#redrawWeights();
  }

  /** A fresh seed from the OS (Rust's `newSeed`, getrandom's browser backend) in the Seed field and the URL. */
  newSeed() {
    try {
      $('seed').value = String(newSeed());
      this.showError('seed', '');
      this.saveUrl();
      this.showInfo(`seed ${$('seed').value}: drawn from this computer's randomness; the link keeps it, so the run can be repeated`);
    } catch (e) {
      this.showError('seed', `no new seed: ${e.message ?? e}`);
    }
  }

  /** Shows a message next to the field `id`, or under the form if `id` is null. */
  showError(id, message) {
    const el = id ? document.querySelector(`[data-knob="${id}"] .err`) : $('form-error');
    el.textContent = message;
    if (!id) el.className = 'err';
  }

  /** A note under the form that is not an error (what a button did). */
  showInfo(message) {
    $('form-error').textContent = message;
    $('form-error').className = 'info';
  }

  #clearErrors() {
    document.querySelectorAll('#controls .err').forEach((e) => (e.textContent = ''));
  }

  /**
   * The knob fields `ids` as config overrides ({ knob: number }; an empty field is the preset's
   * default) and a message for each field that is not a number.
   */
  #parse(ids = Object.keys(this.#fields)) {
    const overrides = {}, errors = [];
    for (const id of ids) {
      const name = this.#fields[id];
      const text = $(id).value.trim();
      if (name === null || text === '') continue;
      const v = Number(text);
      if (Number.isFinite(v)) overrides[name] = v;
      else errors.push([id, `"${text}" is not a number`]);
    }
    return { overrides, errors };
  }

  /**
   * The form as { algo, preset, overrides, seed, hardcore, evaluate }, checked by Rust (evaluate:
   * env steps between evaluations, 0 for none); null (with messages shown) if invalid.
   */
  read() {
    this.#clearErrors();
    const algo = $('algo').value, preset = $('preset').value;
    const { overrides, errors } = this.#parse();
    const seed = Number($('seed').value.trim() || '1');
    if (!Number.isInteger(seed) || seed < 0) errors.push(['seed', 'the seed must be a whole number ≥ 0']);
    for (const [id, message] of errors) this.showError(id, message);
    if (errors.length > 0) return null;
    const check = this.#check(algo, preset, overrides);
    if (!check.ok) {
      const id = Object.keys(this.#fields).find((i) => check.field !== null && this.#fields[i] === check.field);
      this.showError(id ?? null, check.error);
      return null;
    }
    return { algo, preset, overrides, seed, hardcore: this.hardcore, evaluate: this.evaluate ? EVAL_STEPS : 0 };
  }

  /** Rust's verdict on overrides of a preset: { ok, config } or { ok: false, error, field }. */
  #check(algo, preset, overrides) {
    try {
      return JSON.parse(checkConfig(algo, preset, JSON.stringify(overrides)));
    } catch (e) {
      return { ok: false, error: String(e.message ?? e), field: null };
    }
  }

  /** Puts the form in the URL, so that a link reproduces it. */
  saveUrl() {
    const p = new URLSearchParams();
    for (const el of this.#inputs) {
      if (el.type === 'checkbox') { if (el.checked) p.set(el.id, '1'); } else if (el.value.trim() !== '') p.set(el.id, el.value.trim());
    }
    // The link keeps the page's flags as they came, all but the tour: a saved link that
    // reopened it would reopen it on every visit.
    for (const flag of Object.keys(URL_FLAGS)) if (flag !== 'tour' && this.#params.has(flag)) p.set(flag, this.#params.get(flag));
    history.replaceState(null, '', `${location.pathname}?${p}`);
  }

  /** GAE's weights for the λ and γ in the form (or the preset's), if the algorithm has a λ and both are valid. */
  #redrawWeights() {
    const { lambda, gamma } = this.#fields;
    if (!lambda || !gamma) return;
    const { overrides, errors } = this.#parse(['lambda', 'gamma']);
    if (errors.length > 0) return;
    const check = this.#check($('algo').value, $('preset').value, overrides);
    if (check.ok) drawWeights($('weights'), gaeWeights(check.config[gamma], check.config[lambda], 50));
  }
}
