// The guided tour on a first visit: five steps, each outlining one part of the page — the trained
// walker, Start, the λ sweep, the λ lens, the study's answer. It sits in a corner (it covers
// none of the controls), can be dismissed, is remembered in this browser, and the header's "?"
// opens it again. `?tour=0` in a link keeps it closed; `?tour=1` opens it.
const KEY = 'walkerLab.tour';

const STEPS = [
  ['view', 'A trained walker', 'This walker learned here: PPO, trained on a fresh seed across two physics solvers, solves BipedalWalker-v3 in our Rust port and in Gymnasium\'s own Box2D env. Watch it, then press Start to grow your own.'],
  ['start', 'Start a run', 'Start trains a fresh agent in a Web Worker while you watch. Its curve appears on the chart; click its row in the table to watch its walker, in its colour. Hover any field to see what it does.'],
  ['sweep', 'The study\'s λ sweep', 'The question of the study: how does GAE\'s λ change learning? This starts one agent per λ the study used. The dotted curves behind them are what the full study measured for the same settings.'],
  ['lens-box', 'The λ lens', 'Why λ matters: the advantages the selected run learns from, on its latest rollout. Drag λ: small λ trusts the critic, λ near 1 adds up the real rewards and their noise.'],
  ['study-box', 'The study\'s answer', 'The final score of every λ the study tried (3 seeds each), and where your runs stand now. That is the whole tour: the "?" at the top brings it back.'],
];

export class Tour {
  #at = 0;
  #box;
  #lit = null;

  /** `choice`: the URL's `tour` ('0', '1' or null); opens on a first visit unless '0'. */
  constructor(openButton, choice) {
    this.#box = document.createElement('aside');
    this.#box.id = 'tour';
    this.#box.setAttribute('role', 'dialog');
    this.#box.hidden = true;
    document.body.append(this.#box);
    this.#box.addEventListener('click', (ev) => {
      const act = ev.target.closest('[data-tour]')?.dataset.tour;
      if (act === 'next') this.#show(this.#at + 1);
      else if (act === 'back') this.#show(this.#at - 1);
      else if (act === 'close') this.close();
    });
    addEventListener('keydown', (ev) => { if (ev.key === 'Escape' && !this.#box.hidden) this.close(); });
    openButton.addEventListener('click', () => this.open());
    let seen = null;
    try { seen = localStorage.getItem(KEY); } catch { /* storage off: show it every time */ }
    if (choice === '1' || (choice !== '0' && seen !== 'done')) this.open();
  }

  get isOpen() { return !this.#box.hidden; }
  /** The step shown (0-based), null when closed. */
  get step() { return this.isOpen ? this.#at : null; }

  open() { this.#box.hidden = false; this.#show(0); }

  /** Closes the tour and remembers that it was seen. */
  close() {
    this.#box.hidden = true;
    this.#lit?.classList.remove('tour-lit');
    try { localStorage.setItem(KEY, 'done'); } catch { /* not remembered */ }
  }

  #show(i) {
    if (i >= STEPS.length) { this.close(); return; }
    this.#at = Math.max(0, i);
    const [id, title, text] = STEPS[this.#at];
    this.#lit?.classList.remove('tour-lit');
    this.#lit = document.getElementById(id);
    this.#lit?.classList.add('tour-lit');
    this.#lit?.scrollIntoView({ block: 'nearest', behavior: 'smooth' });
    const last = this.#at === STEPS.length - 1;
    this.#box.innerHTML = `<strong>${this.#at + 1}/${STEPS.length} · ${title}</strong><p>${text}</p>
      <div class="buttons">${this.#at > 0 ? '<button type="button" data-tour="back">Back</button>' : ''}
      <button type="button" data-tour="next">${last ? 'Done' : 'Next'}</button>
      <button type="button" data-tour="close">${last ? 'Close' : 'Skip the tour'}</button></div>`;
  }
}
