/**
 * The inspector: the selected chip's label, style, duration and transition (typed), seed, and the
 * Resample / Alternatives / Remove actions. Every change goes out as one `Edit`.
 */
import { pairCount, type Manifest } from '../core/manifest';
import type { SegmentState } from '../core/multiact';
import { MAX_TRANSITION, MIN_DURATION, maxDuration, transitionOf, type Edit, type Segment } from '../core/timeline';

export interface InspectorEvents {
  edit(e: Edit): void;
  resample(id: string): void;
  alternatives(id: string): void;
  /** Preview alternative k (or null: back to the chip's own seed), keep it. */
  previewAlternative(k: number | null): void;
  keepAlternative(k: number): void;
}

export class Inspector {
  readonly root: HTMLElement;
  private readonly title: HTMLElement;
  private readonly note: HTMLElement;
  private readonly style: HTMLSelectElement;
  private readonly duration: HTMLInputElement;
  private readonly transition: HTMLInputElement;
  private readonly transDefault: HTMLInputElement;
  private readonly seed: HTMLElement;
  private readonly alts: HTMLElement;
  private readonly finish: HTMLElement;
  private readonly buttons: Record<'resample' | 'alternatives' | 'remove', HTMLButtonElement>;
  private seg: Segment | null = null;
  private readonly help: HTMLElement;

  constructor(container: HTMLElement, private m: Manifest, private events: InspectorEvents) {
    const doc = container.ownerDocument;
    const el = <K extends keyof HTMLElementTagNameMap>(tag: K, cls: string) => {
      const e = doc.createElement(tag); e.className = cls; return e;
    };
    const field = (text: string, input: HTMLElement) => {
      const l = el('label', 'insp-field');
      const s = el('span', 'insp-label'); s.textContent = text;
      l.append(s, input);
      return l;
    };
    this.root = el('section', 'inspector');
    this.root.setAttribute('aria-label', 'Selected chip');
    this.title = el('h2', 'insp-title');
    this.note = el('p', 'insp-note');
    this.style = el('select', 'insp-style');
    for (const s of m.styles) { const o = doc.createElement('option'); o.value = s; o.textContent = s; this.style.append(o); }
    this.duration = el('input', 'insp-duration');
    this.duration.type = 'number'; this.duration.min = String(MIN_DURATION); this.duration.step = '1';
    this.transition = el('input', 'insp-transition');
    this.transition.type = 'number'; this.transition.min = '0'; this.transition.max = String(MAX_TRANSITION); this.transition.step = '1';
    this.transDefault = el('input', 'insp-trans-default');
    this.transDefault.type = 'checkbox';
    const defLabel = el('label', 'insp-check');
    defLabel.append(this.transDefault, doc.createTextNode(' default'));
    this.seed = el('code', 'insp-seed');
    const row = el('div', 'insp-row');
    const button = (cls: string, text: string, title: string) => {
      const b = el('button', `button ${cls}`); b.type = 'button'; b.textContent = text; b.title = title; return b;
    };
    this.buttons = {
      resample: button('insp-resample', 'Resample', 'Draw new noise for this step (a different take of the same action)'),
      alternatives: button('insp-alts', 'Alternatives', 'Generate 4 takes of this step at once and pick one'),
      remove: button('insp-remove', 'Remove', 'Remove this chip (Delete)'),
    };
    row.append(this.buttons.resample, this.buttons.alternatives, this.buttons.remove);
    this.alts = el('div', 'insp-alts-list');
    this.finish = el('p', 'insp-finish');
    const transWrap = el('span', 'insp-inline');
    transWrap.append(this.transition, defLabel);
    this.root.append(this.title, this.note);
    if (m.styles.length > 1) this.root.append(field('Style', this.style));
    this.root.append(field('Action frames', this.duration), field('Transition frames', transWrap), field('Seed', this.seed), row, this.alts, this.finish);
    this.help = el('div', 'insp-help');
    const h = el('h2', 'side-title');
    h.textContent = 'Chip';
    const p = el('p', 'insp-help-text');
    p.textContent = 'Select a chip on the timeline to change its style, length or take.';
    const keys = el('ul', 'insp-keys');
    for (const line of [
      'Enter on an action: add it', 'Left / Right: select chip', 'Alt + Left / Right: move chip',
      '+ / \u2212: longer / shorter', 'Delete: remove', 'Ctrl+Z / Ctrl+Shift+Z: undo / redo', 'Space: play / pause',
    ]) { const li = el('li', ''); li.textContent = line; keys.append(li); }
    this.help.append(h, p, keys);
    container.append(this.help, this.root);

    this.style.addEventListener('change', () => this.patch({ style: this.style.value }));
    this.duration.addEventListener('change', () => {
      const s = this.seg;
      if (!s) return;
      const v = Math.round(Number(this.duration.value));
      const hi = maxDuration(transitionOf(s, this.m));
      if (!Number.isFinite(v) || v < MIN_DURATION || v > hi) {
        this.note.textContent = `Action frames must be ${MIN_DURATION}..${hi} (got ${this.duration.value}); kept ${s.duration}.`;
        this.duration.value = String(s.duration);
        return;
      }
      this.patch({ duration: v });
    });
    this.transition.addEventListener('change', () => {
      const s = this.seg;
      if (!s) return;
      const v = Math.round(Number(this.transition.value));
      if (!Number.isFinite(v) || v < 0 || v > Math.min(MAX_TRANSITION, maxDuration(0) - s.duration)) {
        this.note.textContent = `Transition frames must be 0..${Math.min(MAX_TRANSITION, maxDuration(0) - s.duration)} (got ${this.transition.value}).`;
        this.transition.value = String(transitionOf(s, this.m));
        return;
      }
      this.patch({ transition: v });
    });
    this.transDefault.addEventListener('change', () => {
      const s = this.seg;
      if (!s) return;
      if (this.transDefault.checked) this.patch({ transition: null });
      else this.patch({ transition: transitionOf(s, this.m) });
    });
    this.buttons.resample.addEventListener('click', () => { if (this.seg) this.events.resample(this.seg.id); });
    this.buttons.alternatives.addEventListener('click', () => { if (this.seg) this.events.alternatives(this.seg.id); });
    this.buttons.remove.addEventListener('click', () => { if (this.seg) this.events.edit({ kind: 'remove', id: this.seg.id }); });
  }

  private patch(p: Extract<Edit, { kind: 'update' }>['patch']): void {
    if (this.seg) this.events.edit({ kind: 'update', id: this.seg.id, patch: p });
  }

  show(seg: Segment | null, index: number, prevLabel: string | null, state: SegmentState | undefined, firstIsActor: boolean): void {
    const changed = seg?.id !== this.seg?.id;
    this.seg = seg;
    this.root.hidden = seg === null;
    this.help.hidden = seg !== null;
    if (!seg) return;
    if (changed) this.alts.replaceChildren();
    this.title.textContent = `${index + 1}. ${seg.label}`;
    const unseen = prevLabel !== null && this.m.pairsSeen.length > 0 && pairCount(this.m, prevLabel, seg.label) === 0;
    this.note.textContent = index === 0 && firstIsActor
      ? 'The first action comes from ACTOR (no transition).'
      : unseen
        ? `${prevLabel} \u2192 ${seg.label} never occurs in the training data: the transition is the model's guess, not learned.`
        : prevLabel && this.m.pairsSeen.length === 0
          ? 'This model bundle does not list which pairs it saw in training.'
          : prevLabel ? `${prevLabel} \u2192 ${seg.label} was seen ${pairCount(this.m, prevLabel, seg.label)} time(s) in training.` : '';
    if (state === 'error') this.note.textContent += ' This step failed; see the status line.';
    this.style.value = seg.style;
    this.duration.max = String(maxDuration(transitionOf(seg, this.m)));
    if (this.root.ownerDocument.activeElement !== this.duration) this.duration.value = String(seg.duration);
    const tr = transitionOf(seg, this.m);
    if (this.root.ownerDocument.activeElement !== this.transition) this.transition.value = String(tr);
    this.transition.disabled = index === 0 && firstIsActor;
    this.transDefault.checked = seg.transition === undefined;
    this.seed.textContent = String(seg.seed);
    this.buttons.alternatives.disabled = state !== 'ready' && state !== 'error';
  }

  /** What clean-up (motion finishing) did to the selected step, as text ('' for nothing to say). */
  showFinish(text: string): void {
    this.finish.textContent = text;
    this.finish.hidden = text === '';
  }

  /** Lists generated alternatives (their seeds) with preview / keep buttons. */
  showAlternatives(seeds: number[] | null, busy: boolean, previewing: number | null): void {
    const doc = this.root.ownerDocument;
    this.alts.replaceChildren();
    if (busy) { const p = doc.createElement('p'); p.textContent = 'Generating 4 alternatives\u2026'; this.alts.append(p); return; }
    if (!seeds) return;
    seeds.forEach((seed, k) => {
      const b = doc.createElement('button');
      b.type = 'button';
      b.className = `button alt-preview${previewing === k ? ' active' : ''}`;
      b.textContent = `Take ${k + 1}`;
      b.title = `Preview take ${k + 1} (seed ${seed})`;
      b.addEventListener('click', () => this.events.previewAlternative(previewing === k ? null : k));
      this.alts.append(b);
    });
    if (previewing !== null) {
      const keep = doc.createElement('button');
      keep.type = 'button';
      keep.className = 'button primary alt-keep';
      keep.textContent = `Keep take ${previewing + 1}`;
      keep.addEventListener('click', () => this.events.keepAlternative(previewing));
      this.alts.append(keep);
    }
  }
}
