// SvgContext: the few CanvasRenderingContext2D calls the reward chart makes (www/plot.js),
// recorded and written out as an SVG document, so "Save plot: SVG" is the same drawing code as
// the screen and the PNG, not a second chart. Supported: fillStyle, strokeStyle, lineWidth,
// lineCap, lineJoin, globalAlpha, font ("[bold] 11px family"), textAlign, textBaseline,
// setLineDash, save/restore, fillRect, strokeRect, beginPath/moveTo/lineTo/rect/closePath,
// stroke, fill, fillText and measureText (a real canvas's widths when there is one, else an
// estimate). Transforms and clipping are not: the chart draws in its own units without them.

import { escape as escapeXml } from './html.js';

const num = (v) => String(Math.round(v * 100) / 100);
const ANCHOR = { start: 'start', left: 'start', center: 'middle', right: 'end', end: 'end' };
const BASELINE = { top: 'hanging', hanging: 'hanging', middle: 'middle', alphabetic: 'auto', ideographic: 'auto', bottom: 'text-after-edge' };
const STATE = ['fillStyle', 'strokeStyle', 'lineWidth', 'lineCap', 'lineJoin', 'globalAlpha', 'font', 'textAlign', 'textBaseline'];

let measurer = null;
/** A 2D context to measure text with, where the environment has one. */
function measuringContext() {
  if (measurer === null) {
    try {
      measurer = typeof OffscreenCanvas === 'undefined' ? false : new OffscreenCanvas(1, 1).getContext('2d') ?? false;
    } catch {
      measurer = false;
    }
  }
  return measurer || null;
}

/** "bold 11px sans-serif" → its weight, size in px and family. */
function parseFont(font) {
  const m = /^\s*(?:(normal|bold|bolder|lighter|[1-9]00)\s+)?(\d+(?:\.\d+)?)px\s+(.+)$/.exec(font);
  return m ? { weight: m[1] ?? 'normal', size: Number(m[2]), family: m[3].trim() } : { weight: 'normal', size: 10, family: 'sans-serif' };
}

export class SvgContext {
  #out = [];
  #path = [];
  #dash = [];
  #stack = [];
  // Consecutive fillRects in one style become one <path> (the chart's columns are thousands of them).
  #rects = null;

  constructor(width, height) {
    this.width = width;
    this.height = height;
    this.fillStyle = '#000';
    this.strokeStyle = '#000';
    this.lineWidth = 1;
    this.lineCap = 'butt';
    this.lineJoin = 'miter';
    this.globalAlpha = 1;
    this.font = '10px sans-serif';
    this.textAlign = 'start';
    this.textBaseline = 'alphabetic';
  }

  save() { this.#stack.push({ ...Object.fromEntries(STATE.map((k) => [k, this[k]])), dash: this.#dash }); }
  restore() {
    const s = this.#stack.pop();
    if (!s) return;
    for (const k of STATE) this[k] = s[k];
    this.#dash = s.dash;
  }
  setLineDash(segments) { this.#dash = [...segments]; }
  getLineDash() { return [...this.#dash]; }

  fillRect(x, y, w, h) {
    const key = `${this.fillStyle}|${this.globalAlpha}`;
    if (this.#rects?.key !== key) {
      this.#flush();
      this.#rects = { key, d: [], attrs: this.#fillAttrs() };
    }
    this.#rects.d.push(`M${num(x)} ${num(y)}h${num(w)}v${num(h)}h${num(-w)}z`);
  }
  strokeRect(x, y, w, h) {
    this.#emit(`<rect x="${num(x)}" y="${num(y)}" width="${num(w)}" height="${num(h)}" fill="none"${this.#strokeAttrs()}/>`);
  }

  beginPath() { this.#path = []; }
  moveTo(x, y) { this.#path.push(`M${num(x)} ${num(y)}`); }
  lineTo(x, y) { this.#path.push(`L${num(x)} ${num(y)}`); }
  rect(x, y, w, h) { this.#path.push(`M${num(x)} ${num(y)}h${num(w)}v${num(h)}h${num(-w)}z`); }
  closePath() { this.#path.push('Z'); }
  stroke() {
    if (this.#path.length > 1) this.#emit(`<path d="${this.#path.join('')}" fill="none"${this.#strokeAttrs()}/>`);
  }
  fill() {
    if (this.#path.length > 1) this.#emit(`<path d="${this.#path.join('')}"${this.#fillAttrs()}/>`);
  }

  fillText(text, x, y) {
    const f = parseFont(this.font);
    const anchor = ANCHOR[this.textAlign] ?? 'start';
    const base = BASELINE[this.textBaseline] ?? 'auto';
    this.#emit(`<text x="${num(x)}" y="${num(y)}" font-family="${escapeXml(f.family)}" font-size="${num(f.size)}"`
      + `${f.weight !== 'normal' ? ` font-weight="${f.weight}"` : ''}${anchor !== 'start' ? ` text-anchor="${anchor}"` : ''}`
      + `${base !== 'auto' ? ` dominant-baseline="${base}"` : ''}${this.#fillAttrs()}>${escapeXml(text)}</text>`);
  }

  measureText(text) {
    const real = measuringContext();
    if (real) {
      real.font = this.font;
      return { width: real.measureText(text).width };
    }
    return { width: String(text).length * parseFont(this.font).size * 0.55 };
  }

  /** The drawing as a standalone SVG document. */
  toString() {
    this.#flush();
    const [w, h] = [num(this.width), num(this.height)];
    return `<svg xmlns="http://www.w3.org/2000/svg" width="${w}" height="${h}" viewBox="0 0 ${w} ${h}">\n${this.#out.join('\n')}\n</svg>\n`;
  }

  #emit(element) {
    this.#flush();
    this.#out.push(element);
  }
  #flush() {
    if (this.#rects) this.#out.push(`<path d="${this.#rects.d.join('')}"${this.#rects.attrs}/>`);
    this.#rects = null;
  }
  #opacity() { return this.globalAlpha < 1 ? ` opacity="${num(this.globalAlpha)}"` : ''; }
  #fillAttrs() { return ` fill="${escapeXml(this.fillStyle)}"${this.#opacity()}`; }
  #strokeAttrs() {
    const dash = this.#dash.length ? ` stroke-dasharray="${this.#dash.map(num).join(' ')}"` : '';
    const cap = this.lineCap !== 'butt' ? ` stroke-linecap="${this.lineCap}"` : '';
    const join = this.lineJoin !== 'miter' ? ` stroke-linejoin="${this.lineJoin}"` : '';
    return ` stroke="${escapeXml(this.strokeStyle)}" stroke-width="${num(this.lineWidth)}"${dash}${cap}${join}${this.#opacity()}`;
  }
}
