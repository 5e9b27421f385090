/**
 * The inspector: the selected chip's label, style, duration and transition (typed), seed, and the
 * Resample / Alternatives / Remove actions, moving the chip earlier or later and -/+ on its length
 * (so every edit has a button: a phone shows the inspector as a bottom sheet, where a finger cannot
 * drag a chip's 7 px edge). Every change goes out as one `Edit`.
 */
import { PAIR_SOURCE_TEXT, pairCount, pairSource, type Manifest } from '../core/manifest';
import type { SegmentState } from '../core/multiact';
import { MAX_TRANSITION, MIN_DURATION, maxDuration, transitionOf, type Edit, type Segment } from '../core/timeline';
import { framesFromSeconds, framesNote, seconds } from './time';

export interface InspectorEvents {
  edit(e: Edit): void;
  resample(id: string): void;
  alternatives(id: string): void;
  /** Preview alternative k (or null: back to the chip's own seed), keep it. */
  previewAlternative(k: number | null): void;
  keepAlternative(k: number): void;
  /** Close the panel (deselect the chip). */
  close(): void;
  /** Loop playback over the selected chip's frames (on) or the whole motion (off). */
  loopChip(on: boolean): void;
}

export class Inspector {
  readonly root: HTMLElement;
  private readonly title: HTMLElement;
  private readonly note: HTMLElement;
  private readonly style: HTMLSelectElement;
  private readonly duration: HTMLInputElement;
  private readonly transition: HTMLInputElement;
  private readonly transDefault: HTMLInputElement;
  private readonly loop: HTMLInputElement;
  private readonly seed: HTMLElement;
  private readonly alts: HTMLElement;
  private readonly finish: HTMLElement;
  private readonly buttons: Record<'resample' | 'alternatives' | 'remove' | 'earlier' | 'later' | 'shorter' | 'longer', HTMLButtonElement>;
  private seg: Segment | null = null;
  private index = -1;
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
    this.duration.type = 'number'; this.duration.min = seconds(MIN_DURATION, false); this.duration.step = '0.05';
    this.duration.inputMode = 'decimal';
    this.transition = el('input', 'insp-transition');
    this.transition.type = 'number'; this.transition.min = '0'; this.transition.max = seconds(MAX_TRANSITION, false); this.transition.step = '0.05';
    this.transition.inputMode = 'decimal';
    this.transDefault = el('input', 'insp-trans-default');
    this.transDefault.type = 'checkbox';
    const defLabel = el('label', 'insp-check');
    defLabel.append(this.transDefault, doc.createTextNode(' default'));
    this.loop = el('input', 'insp-loop');
    this.loop.type = 'checkbox';
    const loopLabel = el('label', 'insp-loop-label');
    loopLabel.title = 'Play this chip over and over, its transition included (L); the share link does not keep it';
    loopLabel.append(this.loop, doc.createTextNode(' Loop this chip'));
    this.loop.addEventListener('change', () => this.events.loopChip(this.loop.checked));
    this.seed = el('code', 'insp-seed');
    const row = el('div', 'insp-row');
    const button = (cls: string, text: string, title: string) => {
      const b = el('button', `button ${cls}`); b.type = 'button'; b.textContent = text; b.title = title; return b;
    };
    this.buttons = {
      resample: button('insp-resample', 'Resample', 'Draw new noise for this step (a different take of the same action)'),
      alternatives: button('insp-alts', 'Alternatives', 'Generate 4 takes of this step at once and pick one'),
      remove: button('insp-remove', 'Remove', 'Remove this chip (Delete)'),
      earlier: button('insp-earlier', '\u25c0 Earlier', 'Move this chip one place earlier (Alt+Left)'),
      later: button('insp-later', 'Later \u25b6', 'Move this chip one place later (Alt+Right)'),
      shorter: button('insp-shorter', '\u2212', 'Shorter by 0.5 s (\u2212)'),
      longer: button('insp-longer', '+', 'Longer by 0.5 s (+)'),
    };
    this.buttons.shorter.setAttribute('aria-label', 'Shorter by 0.5 s');
    this.buttons.longer.setAttribute('aria-label', 'Longer by 0.5 s');
    row.append(this.buttons.earlier, this.buttons.later, this.buttons.resample, this.buttons.alternatives, this.buttons.remove);
    const close = button('insp-close', 'Done', 'Close this panel (deselect the chip)');
    close.addEventListener('click', () => this.events.close());
    const head = el('div', 'insp-head');
    head.append(this.title, close);
    this.alts = el('div', 'insp-alts-list');
    this.finish = el('p', 'insp-finish');
    const transWrap = el('span', 'insp-inline');
    transWrap.append(this.transition, defLabel);
    const durWrap = el('span', 'insp-inline');
    durWrap.append(this.buttons.shorter, this.duration, this.buttons.longer);
    this.root.append(head, this.note, loopLabel);
    if (m.styles.length > 1) this.root.append(field('Style', this.style));
    this.root.append(field('Action (s)', durWrap), field('Transition (s)', transWrap), field('Seed', this.seed), row, this.alts, this.finish);
    this.help = el('div', 'insp-help');
    const h = el('h2', 'side-title');
    h.textContent = 'Chip';
    const p = el('p', 'insp-help-text');
    p.textContent = 'Select a chip on the timeline to change its style, length or take.';
    const keys = el('ul', 'insp-keys');
    for (const line of [
      'Enter on an action: add it', 'Left / Right: select chip', 'Alt + Left / Right: move chip',
      '+ / \u2212: longer / shorter', 'Delete: remove', 'L: loop the selected chip', 'Ctrl+Z / Ctrl+Shift+Z: undo / redo',
      'Space: play / pause', 'Left / Right on the view: previous / next frame', '0 / 1 / 3 / 7: camera reset / front / side / top',
    ]) { const li = el('li', ''); li.textContent = line; keys.append(li); }
    this.help.append(h, p, keys);
    container.append(this.help, this.root);

    this.style.addEventListener('change', () => this.patch({ style: this.style.value }));
    this.duration.addEventListener('change', () => {
      const s = this.seg;
      if (!s) return;
      const v = framesFromSeconds(this.duration.value);
      const hi = maxDuration(transitionOf(s, this.m));
      if (v === null || v < MIN_DURATION || v > hi) {
        this.note.textContent = `The action must last ${seconds(MIN_DURATION, false)} to ${seconds(hi)} (got ${this.duration.value || 'nothing'}); kept ${seconds(s.duration)}.`;
        this.duration.value = seconds(s.duration, false);
        return;
      }
      this.patch({ duration: v });
    });
    this.transition.addEventListener('change', () => {
      const s = this.seg;
      if (!s) return;
      const v = framesFromSeconds(this.transition.value);
      const hi = Math.min(MAX_TRANSITION, maxDuration(0) - s.duration);
      if (v === null || v < 0 || v > hi) {
        this.note.textContent = `The transition must last 0 to ${seconds(hi)} (got ${this.transition.value || 'nothing'}); kept ${seconds(transitionOf(s, this.m))}.`;
        this.transition.value = seconds(transitionOf(s, this.m), false);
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
    const move = (d: number) => { if (this.seg) this.events.edit({ kind: 'move', id: this.seg.id, to: this.index + d }); };
    this.buttons.earlier.addEventListener('click', () => move(-1));
    this.buttons.later.addEventListener('click', () => move(1));
    const resize = (d: number) => {
      const s = this.seg;
      if (!s) return;
      const v = Math.max(MIN_DURATION, Math.min(maxDuration(transitionOf(s, this.m)), s.duration + d));
      if (v !== s.duration) this.patch({ duration: v });
    };
    this.buttons.shorter.addEventListener('click', () => resize(-10));
    this.buttons.longer.addEventListener('click', () => resize(10));
  }

  private patch(p: Extract<Edit, { kind: 'update' }>['patch']): void {
    if (this.seg) this.events.edit({ kind: 'update', id: this.seg.id, patch: p });
  }

  show(seg: Segment | null, index: number, count: number, prevLabel: string | null, state: SegmentState | undefined, firstIsActor: boolean): void {
    const changed = seg?.id !== this.seg?.id;
    this.seg = seg;
    this.index = index;
    this.root.hidden = seg === null;
    this.help.hidden = seg !== null;
    if (!seg) return;
    this.buttons.earlier.disabled = index <= 0;
    this.buttons.later.disabled = index >= count - 1;
    const hi = maxDuration(transitionOf(seg, this.m));
    this.buttons.shorter.disabled = seg.duration <= MIN_DURATION;
    this.buttons.longer.disabled = seg.duration >= hi;
    if (changed) this.alts.replaceChildren();
    this.title.textContent = `${index + 1}. ${seg.label}`;
    const source = prevLabel === null ? 'unknown' : pairSource(this.m, prevLabel, seg.label);
    this.note.textContent = index === 0 && firstIsActor
      ? 'The first action comes from ACTOR (no transition).'
      : source === 'never'
        ? `${prevLabel} \u2192 ${seg.label}: ${PAIR_SOURCE_TEXT.never} in training; the transition is the model's guess, not learned.`
        : prevLabel && source === 'unknown'
          ? 'This model bundle does not list which pairs it saw in training.'
          : prevLabel ? `${prevLabel} \u2192 ${seg.label}: ${PAIR_SOURCE_TEXT[source]} (${pairCount(this.m, prevLabel, seg.label)} training window(s)).` : '';
    if (state === 'error') this.note.textContent += ' This step failed; see the status line.';
    this.style.value = seg.style;
    this.duration.max = seconds(hi, false);
    if (this.root.ownerDocument.activeElement !== this.duration) this.duration.value = seconds(seg.duration, false);
    this.duration.title = `${framesNote(seg.duration)} (${seconds(MIN_DURATION)} to ${seconds(hi)})`;
    const tr = transitionOf(seg, this.m);
    if (this.root.ownerDocument.activeElement !== this.transition) this.transition.value = seconds(tr, false);
    this.transition.title = `${framesNote(tr)}${seg.transition === undefined ? ', this pair\'s default' : ''}`;
    this.transition.disabled = index === 0 && firstIsActor;
    this.transDefault.checked = seg.transition === undefined;
    this.seed.textContent = String(seg.seed);
    this.buttons.alternatives.disabled = state !== 'ready' && state !== 'error';
  }

  /** Whether playback loops over the selected chip (the checkbox follows the app's state). */
  showLoop(on: boolean): void { this.loop.checked = on; }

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
