/**
 * The timeline strip: chips laid out on the frame axis (width = frames), the generated transition
 * drawn before each chip, segment states, unseen-pair marks. Pointer gestures (mouse, pen, touch):
 * drag a palette chip in, drag a chip to reorder, drag a chip's right edge to change its duration.
 * Keyboard on a focused chip: Left/Right select, Alt+Left/Right (or Ctrl) move (focus stays on the
 * moved chip), Delete remove, + / - change the duration by 10 frames (0.5 s). The strip is one Tab
 * stop (roving tabindex: the selected chip, else the one focused last, else the first).
 *
 * It only renders what it is given and reports intents: edits go out through `edit`, the drag in
 * progress is ephemeral state kept here (never in the timeline or its history).
 */
import { PAIR_SOURCE_TEXT, pairSource, type Manifest } from '../core/manifest';
import type { SegmentState } from '../core/multiact';
import { defaultStyle, maxDuration, MIN_DURATION, transitionOf, type Edit, type Timeline } from '../core/timeline';
import { labelColor } from './colors';
import { setStyle, setText } from './dom';
import type { Span } from './layout';
import { framesNote, seconds } from './time';

export interface TimelineViewEvents {
  edit(e: Edit): void;
  /**
   * Select chip `id` (null: none). `openSheet` false: select only, without opening the bottom
   * sheet (a finger's press; the sheet opens on its click, see chip()).
   */
  select(id: string | null, openSheet?: boolean): void;
  /** Insert a new chip of `label` at `index` (from a palette drag). */
  insert(label: string, index: number): void;
}

export interface TimelineModel {
  timeline: Timeline;
  spans: Span[];
  states: Map<string, SegmentState>;
  selection: string | null;
  pxPerFrame: number;
}

type Drag =
  | { kind: 'add'; label: string; pointerId: number; ghost: HTMLElement; index: number | null }
  | { kind: 'move'; id: string; pointerId: number; x0: number; started: boolean; index: number | null }
  | { kind: 'resize'; id: string; pointerId: number; x0: number; d0: number; duration: number };

interface ChipEls {
  wrap: HTMLElement;
  trans: HTMLElement;
  chip: HTMLElement;
  name: HTMLElement;
  info: HTMLElement;
  /** State and position, for screen readers only. */
  sr: HTMLElement;
  remove: HTMLButtonElement;
  handle: HTMLElement;
  /** The name and info text last measured by labelScale, and the width they need (px). */
  measured: { text: string; width: number } | null;
}

const STATE_TEXT: Record<SegmentState, string> = {
  pending: 'waiting', generating: 'generating\u2026', ready: 'ready', error: 'failed',
};

export class TimelineView {
  readonly root: HTMLElement;
  readonly track: HTMLElement;
  private readonly empty: HTMLElement;
  private readonly marker: HTMLElement;
  /** One line that says what the transition marks ("?", "~") on the strip mean. */
  private readonly legend: HTMLElement;
  private readonly chips = new Map<string, ChipEls>();
  private model: TimelineModel | null = null;
  private drag: Drag | null = null;
  private readonly doc: Document;

  /** `notes`: where the legend goes (outside the strip's scroller, so that it stays in view). */
  constructor(container: HTMLElement, notes: HTMLElement, private m: Manifest, private events: TimelineViewEvents) {
    this.doc = container.ownerDocument;
    this.root = this.el('div', 'timeline');
    this.track = this.el('div', 'timeline-track');
    this.track.setAttribute('role', 'listbox');
    this.track.setAttribute('aria-label', 'Timeline');
    this.empty = this.el('div', 'timeline-empty');
    const fine = this.el('span', 'empty-fine');
    fine.textContent = 'Drag actions here (or focus one and press Enter) to build a sequence';
    const touch = this.el('span', 'empty-touch');
    touch.textContent = 'Tap an action to add it, or drag it here';
    this.empty.append(fine, touch);
    this.marker = this.el('div', 'timeline-marker');
    this.marker.hidden = true;
    this.track.append(this.empty, this.marker);
    this.legend = this.el('p', 'timeline-legend');
    this.legend.hidden = true;
    this.root.append(this.track);
    container.append(this.root);
    if (notes === container) this.root.append(this.legend); else notes.append(this.legend);
    const win = this.doc.defaultView!;
    win.addEventListener('pointermove', (ev) => this.onMove(ev));
    win.addEventListener('pointerup', (ev) => this.onUp(ev, false));
    win.addEventListener('pointercancel', (ev) => this.onUp(ev, true));
    win.addEventListener('keydown', (ev) => { if (ev.key === 'Escape' && this.drag) this.cancelDrag(); });
  }

  private el<K extends keyof HTMLElementTagNameMap>(tag: K, cls: string): HTMLElementTagNameMap[K] {
    const e = this.doc.createElement(tag);
    e.className = cls;
    return e;
  }

  /** True while a gesture is in progress (the app holds re-layouts that would move chips). */
  get dragging(): boolean {
    return this.drag !== null;
  }

  render(model: TimelineModel): void {
    this.model = model;
    const { timeline, spans, states, selection, pxPerFrame } = model;
    this.empty.hidden = timeline.segments.length > 0;
    // (a listbox must hold options: an empty strip is a plain group)
    this.track.setAttribute('role', timeline.segments.length > 0 ? 'listbox' : 'group');
    if (timeline.segments.length > 0) this.track.setAttribute('aria-orientation', 'horizontal');
    else this.track.removeAttribute('aria-orientation');
    const alive = new Set<string>();
    const ids = timeline.segments.map((x) => x.id);
    const stop = selection !== null && ids.includes(selection) ? selection
      : this.lastFocused !== null && ids.includes(this.lastFocused) ? this.lastFocused : ids[0];
    // A focused chip that the re-ordering below moves in the DOM would lose focus: give it back.
    const active = this.doc.activeElement;
    const focusedId = [...this.chips].find(([, c]) => c.chip === active)?.[0] ?? null;
    timeline.segments.forEach((seg, i) => {
      alive.add(seg.id);
      let c = this.chips.get(seg.id);
      if (!c) { c = this.makeChip(seg.id); this.chips.set(seg.id, c); }
      const sp = spans[i];
      const resizing = this.drag?.kind === 'resize' && this.drag.id === seg.id ? this.drag.duration : null;
      const dur = resizing ?? seg.duration;
      const tFrames = sp.actionStart - sp.start;
      setStyle(c.wrap, 'left', `${sp.start * pxPerFrame}px`);
      setStyle(c.trans, 'width', `${tFrames * pxPerFrame}px`);
      c.trans.hidden = tFrames === 0;
      setStyle(c.chip, 'width', `${Math.max(24, dur * pxPerFrame)}px`);
      setStyle(c.chip, '--chip-color', labelColor(this.m, seg.label));
      setText(c.name, seg.label);
      const st = states.get(seg.id) ?? 'pending';
      // (the default style goes unsaid: it is on every chip, and the room is the label's)
      setText(c.info, `${seconds(dur)}${seg.style && this.m.styles.length > 1 && seg.style !== defaultStyle(this.m) ? ` \u00b7 ${seg.style}` : ''}`);
      c.wrap.dataset.state = st;
      c.chip.setAttribute('aria-selected', String(selection === seg.id));
      // (the accessible name is the visible text and then this, as WCAG 2.5.3 asks)
      setText(c.sr, `, step ${i + 1} of ${timeline.segments.length}, ${STATE_TEXT[st]}`);
      c.chip.title = `${seg.label}: ${framesNote(dur)}, ${seg.style || defaultStyle(this.m)}`;
      c.chip.tabIndex = seg.id === stop ? 0 : -1;
      const prev = i > 0 ? timeline.segments[i - 1].label : null;
      const source = prev === null ? 'unknown' : pairSource(this.m, prev, seg.label);
      const unseen = source === 'never';
      c.trans.classList.toggle('unseen', unseen);
      c.trans.classList.toggle('synthetic', source === 'synthetic');
      c.trans.dataset.pairSource = source;
      c.trans.title = tFrames === 0 ? '' : unseen
        ? `${prev} \u2192 ${seg.label}: ${PAIR_SOURCE_TEXT.never} in training; this ${seconds(tFrames)} transition (${framesNote(tFrames)}) is the model's guess, not learned from examples.`
        : `generated transition ${prev ?? 'standing'} \u2192 ${seg.label}: ${seconds(tFrames)}, ${framesNote(tFrames)} (${STATE_TEXT[st]})`
          + (source === 'real' || source === 'synthetic' ? `; ${PAIR_SOURCE_TEXT[source]}` : '');
      setText(c.trans, unseen ? '?' : source === 'synthetic' ? '~' : '');
      if (c.wrap.parentElement !== this.track) this.track.append(c.wrap);
    });
    for (const [id, c] of this.chips) {
      if (!alive.has(id)) { c.wrap.remove(); this.chips.delete(id); }
    }
    const marks = new Set([...this.chips.values()].filter((c) => !c.trans.hidden).map((c) => c.trans.dataset.pairSource));
    const legend = [
      marks.has('never') ? `? ${PAIR_SOURCE_TEXT.never} in training: the model guesses this transition` : '',
      marks.has('synthetic') ? `~ ${PAIR_SOURCE_TEXT.synthetic} only` : '',
    ].filter(Boolean).join('  \u00b7  ');
    setText(this.legend, legend);
    this.legend.hidden = legend === '';
    const total = spans.length ? spans[spans.length - 1].end : 0;
    setStyle(this.track, 'min-width', `${total * pxPerFrame + 120}px`);
    // Keep DOM order equal to timeline order (for screen readers and Tab), except mid-gesture.
    if (!this.drag) {
      let prevEl: Element = this.marker;
      for (const seg of timeline.segments) {
        const w = this.chips.get(seg.id)!.wrap;
        if (prevEl.nextElementSibling !== w) prevEl.after(w);
        prevEl = w;
      }
    }
    if (focusedId !== null && this.doc.activeElement !== this.chips.get(focusedId)?.chip) this.focusChip(focusedId, false);
  }

  /**
   * Pixels per frame at which every chip's name and info line fit (measured from the last render;
   * 0 without chips). The text does not wrap, so its width does not depend on the scale: a chip is
   * measured again only when its text has changed, so a render that changed no text forces no
   * layout here (a generated step changes a chip's state, not its text).
   */
  labelScale(): number {
    let need = 0;
    for (const seg of this.model?.timeline.segments ?? []) {
      const c = this.chips.get(seg.id);
      if (!c) continue;
      const text = `${this.doc.defaultView!.innerWidth}|${c.name.textContent}\n${c.info.textContent}`; // (a narrower window may change the font)
      if (c.measured?.text !== text) {
        if (this.chipPad < 0) {
          const st = this.doc.defaultView!.getComputedStyle(c.chip);
          this.chipPad = (parseFloat(st.paddingLeft) || 0) + (parseFloat(st.paddingRight) || 0) + 2;
        }
        c.measured = { text, width: Math.max(c.name.scrollWidth, c.info.scrollWidth) + this.chipPad };
      }
      need = Math.max(need, c.measured.width / seg.duration);
    }
    return need;
  }
  /** A chip's horizontal padding and border (px), read once. */
  private chipPad = -1;

  /** Focuses chip `id`; focusing selects it unless `select` is false (closing the inspector). */
  focusChip(id: string, select = true): void {
    this.quietFocus = !select;
    try { this.chips.get(id)?.chip.focus(); } finally { this.quietFocus = false; }
  }
  private quietFocus = false;
  /** The chip focused last (the strip's Tab stop when none is selected). */
  private lastFocused: string | null = null;

  private makeChip(id: string): ChipEls {
    const wrap = this.el('div', 'seg');
    wrap.dataset.id = id;
    const trans = this.el('div', 'seg-transition');
    const chip = this.el('div', 'chip seg-chip');
    chip.setAttribute('role', 'option');
    const name = this.el('span', 'seg-name');
    const info = this.el('span', 'seg-info');
    const dot = this.el('span', 'seg-state');
    const sr = this.el('span', 'visually-hidden');
    const remove = this.el('button', 'seg-remove');
    remove.type = 'button';
    remove.textContent = '\u00d7';
    remove.title = 'Remove (Delete)';
    remove.setAttribute('aria-label', 'Remove');
    // a pointer shortcut beside the chip (not inside the option: no nested control); keyboard and
    // screen reader users have Delete, touch users the inspector's Remove
    remove.tabIndex = -1;
    remove.setAttribute('aria-hidden', 'true');
    const handle = this.el('div', 'seg-handle');
    handle.title = 'Drag to change the duration';
    chip.append(dot, name, info, sr, handle);
    wrap.append(trans, chip, remove);
    remove.addEventListener('pointerdown', (ev) => ev.stopPropagation());
    remove.addEventListener('click', (ev) => { ev.stopPropagation(); this.events.edit({ kind: 'remove', id }); });
    handle.addEventListener('pointerdown', (ev) => {
      if (ev.button !== 0) return;
      ev.stopPropagation();
      ev.preventDefault();
      const seg = this.model?.timeline.segments.find((s) => s.id === id);
      if (!seg) return;
      handle.setPointerCapture?.(ev.pointerId);
      this.drag = { kind: 'resize', id, pointerId: ev.pointerId, x0: ev.clientX, d0: seg.duration, duration: seg.duration };
      this.root.classList.add('resizing');
    });
    chip.addEventListener('pointerdown', (ev) => {
      if (ev.button !== 0) return;
      // A finger selects on press but opens the bottom sheet on its click: opened at the press, the
      // sheet would lie under the finger when the tap's mouse events and click come, and the click
      // would land on whatever sheet button is there (it moved the chip with "Later").
      this.events.select(id, ev.pointerType === 'mouse');
      chip.setPointerCapture?.(ev.pointerId);
      this.drag = { kind: 'move', id, pointerId: ev.pointerId, x0: ev.clientX, started: false, index: null };
    });
    chip.addEventListener('click', () => this.events.select(id, true));
    chip.addEventListener('keydown', (ev) => this.onKey(id, ev));
    chip.addEventListener('focus', () => {
      this.lastFocused = id;
      if (!this.quietFocus && this.model?.selection !== id) this.events.select(id);
    });
    return { wrap, trans, chip, name, info, sr, remove, handle, measured: null };
  }

  /** Begins dragging a new chip of `label` from the palette. */
  beginAdd(label: string, ev: PointerEvent): void {
    const ghost = this.el('div', 'chip drag-ghost');
    ghost.textContent = label;
    ghost.style.setProperty('--chip-color', labelColor(this.m, label));
    this.doc.body.append(ghost);
    this.drag = { kind: 'add', label, pointerId: ev.pointerId, ghost, index: null };
    this.root.classList.add('drop-target');
    this.onMove(ev);
  }

  /** Insertion index for a pointer at clientX/clientY over the track, or null when outside it. */
  private indexAt(x: number, y: number, slack: number): number | null {
    const r = this.track.getBoundingClientRect();
    const r2 = this.root.getBoundingClientRect();
    if (y < Math.min(r.top, r2.top) - slack || y > Math.max(r.bottom, r2.bottom) + slack || x < r2.left - slack || x > r2.right + slack) return null;
    const segs = this.model?.timeline.segments ?? [];
    for (let i = 0; i < segs.length; i++) {
      const c = this.chips.get(segs[i].id);
      if (!c) continue;
      const b = c.chip.getBoundingClientRect();
      if (x < b.left + b.width / 2) return i;
    }
    return segs.length;
  }

  private showMarker(index: number | null): void {
    const segs = this.model?.timeline.segments ?? [];
    if (index === null || !this.model) { this.marker.hidden = true; return; }
    const sp = this.model.spans;
    const f = index < segs.length ? sp[index].start : (sp.length ? sp[sp.length - 1].end : 0);
    this.marker.style.left = `${f * this.model.pxPerFrame}px`;
    this.marker.hidden = false;
  }

  private onMove(ev: PointerEvent): void {
    const d = this.drag;
    if (!d || ev.pointerId !== d.pointerId) return;
    if (d.kind === 'add') {
      d.ghost.style.transform = `translate(${ev.clientX + 6}px, ${ev.clientY + 6}px)`;
      d.index = this.indexAt(ev.clientX, ev.clientY, 60);
      this.showMarker(d.index);
    } else if (d.kind === 'move') {
      if (!d.started && Math.abs(ev.clientX - d.x0) > 6) { d.started = true; this.root.classList.add('reordering'); }
      if (!d.started) return;
      d.index = this.indexAt(ev.clientX, ev.clientY, 200);
      const c = this.chips.get(d.id);
      if (c) c.wrap.style.transform = `translateX(${ev.clientX - d.x0}px)`;
      this.showMarker(d.index);
    } else {
      const model = this.model;
      const seg = model?.timeline.segments.find((s) => s.id === d.id);
      if (!model || !seg) return;
      const hi = maxDuration(transitionOf(seg, this.m));
      d.duration = Math.max(MIN_DURATION, Math.min(hi, Math.round(d.d0 + (ev.clientX - d.x0) / model.pxPerFrame)));
      this.render(model);
    }
  }

  private onUp(ev: PointerEvent, cancelled: boolean): void {
    const d = this.drag;
    if (!d || ev.pointerId !== d.pointerId) return;
    if (cancelled) { this.cancelDrag(); return; }
    this.drag = null;
    this.cleanup(d);
    if (d.kind === 'add') {
      if (d.index !== null) this.events.insert(d.label, d.index);
    } else if (d.kind === 'move') {
      if (!d.started || d.index === null || !this.model) return;
      const from = this.model.timeline.segments.findIndex((s) => s.id === d.id);
      const to = d.index > from ? d.index - 1 : d.index;
      if (from >= 0 && to !== from) this.events.edit({ kind: 'move', id: d.id, to });
    } else if (d.duration !== d.d0) {
      this.events.edit({ kind: 'update', id: d.id, patch: { duration: d.duration } });
    }
    if (this.model) this.render(this.model);
  }

  private cleanup(d: Drag): void {
    this.marker.hidden = true;
    this.root.classList.remove('drop-target', 'reordering', 'resizing');
    if (d.kind === 'add') d.ghost.remove();
    if (d.kind === 'move') { const c = this.chips.get(d.id); if (c) c.wrap.style.transform = ''; }
  }

  private cancelDrag(): void {
    const d = this.drag;
    if (!d) return;
    this.drag = null;
    this.cleanup(d);
    if (this.model) this.render(this.model);
  }

  private onKey(id: string, ev: KeyboardEvent): void {
    const model = this.model;
    if (!model) return;
    const segs = model.timeline.segments;
    const i = segs.findIndex((s) => s.id === id);
    if (i < 0) return;
    const seg = segs[i];
    const mod = ev.altKey || ev.ctrlKey || ev.metaKey;
    let handled = true;
    if ((ev.key === 'ArrowLeft' || ev.key === 'ArrowRight') && mod) {
      const to = i + (ev.key === 'ArrowLeft' ? -1 : 1);
      if (to >= 0 && to < segs.length) this.events.edit({ kind: 'move', id, to });
    } else if (ev.key === 'ArrowLeft' || ev.key === 'ArrowRight' || ev.key === 'Home' || ev.key === 'End') {
      const j = ev.key === 'Home' ? 0 : ev.key === 'End' ? segs.length - 1 : i + (ev.key === 'ArrowLeft' ? -1 : 1);
      if (j >= 0 && j < segs.length) { this.events.select(segs[j].id); this.focusChip(segs[j].id); }
    } else if (ev.key === 'Delete' || ev.key === 'Backspace') {
      const next = segs[i + 1] ?? segs[i - 1];
      this.events.edit({ kind: 'remove', id });
      if (next) { this.events.select(next.id); this.focusChip(next.id); } else this.events.select(null);
    } else if (ev.key === '+' || ev.key === '=' || ev.key === '-') {
      const hi = maxDuration(transitionOf(seg, this.m));
      const d = Math.max(MIN_DURATION, Math.min(hi, seg.duration + (ev.key === '-' ? -10 : 10)));
      if (d !== seg.duration) this.events.edit({ kind: 'update', id, patch: { duration: d } });
    } else {
      handled = false;
    }
    if (handled) { ev.preventDefault(); ev.stopPropagation(); }
  }
}
