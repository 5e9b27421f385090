/**
 * A scrub bar on the timeline's frame axis (same pixels per frame, same scroll), so the playhead
 * sits over the chip being played. Shows seconds, how much is generated, and seeks on drag
 * (pointer) or with the arrow keys when focused.
 */
export interface ScrubEvents {
  seek(frame: number): void;
  scrub(active: boolean): void;
}

export class ScrubBar {
  readonly root: HTMLElement;
  private readonly ticks: HTMLElement;
  private readonly generated: HTMLElement;
  private readonly head: HTMLElement;
  private pxPerFrame = 4;
  private available = 0;
  private planned = 0;
  private frame = 0;
  private pointer: number | null = null;
  /** Per-frame style and ARIA strings, built at layout so playback allocates nothing per frame. */
  private headX: string[] = [];
  private frameText: string[] = [];

  constructor(container: HTMLElement, private events: ScrubEvents) {
    const doc = container.ownerDocument;
    const el = (cls: string) => { const e = doc.createElement('div'); e.className = cls; return e; };
    this.root = el('scrub');
    this.root.tabIndex = 0;
    this.root.setAttribute('role', 'slider');
    this.root.setAttribute('aria-label', 'Playback position');
    this.root.setAttribute('aria-valuemin', '0');
    this.ticks = el('scrub-ticks');
    this.generated = el('scrub-generated');
    this.head = el('scrub-head');
    this.root.append(this.ticks, this.generated, this.head);
    container.append(this.root);
    this.root.addEventListener('pointerdown', (ev) => {
      if (ev.button !== 0) return;
      this.pointer = ev.pointerId;
      this.root.setPointerCapture?.(ev.pointerId);
      this.events.scrub(true);
      this.seekAt(ev.clientX);
    });
    this.root.addEventListener('pointermove', (ev) => { if (ev.pointerId === this.pointer) this.seekAt(ev.clientX); });
    const end = (ev: PointerEvent) => {
      if (ev.pointerId !== this.pointer) return;
      this.pointer = null;
      this.events.scrub(false);
    };
    this.root.addEventListener('pointerup', end);
    this.root.addEventListener('pointercancel', end);
    this.root.addEventListener('keydown', (ev) => {
      const step = ev.shiftKey ? 20 : 1;
      if (ev.key === 'ArrowLeft') this.events.seek(Math.max(0, this.frame - step));
      else if (ev.key === 'ArrowRight') this.events.seek(Math.min(Math.max(0, this.available - 1), this.frame + step));
      else return;
      ev.preventDefault();
      ev.stopPropagation();
    });
  }

  private seekAt(clientX: number): void {
    if (this.available === 0) return;
    const r = this.root.getBoundingClientRect();
    const f = Math.round((clientX - r.left) / this.pxPerFrame);
    this.events.seek(Math.max(0, Math.min(this.available - 1, f)));
  }

  /** Layout: planned frames, frames generated so far, pixels per frame. */
  layout(planned: number, available: number, pxPerFrame: number): void {
    const doc = this.root.ownerDocument;
    if (planned !== this.planned || pxPerFrame !== this.pxPerFrame) {
      this.ticks.replaceChildren();
      for (let s = 0; s * 20 <= planned; s++) {
        const t = doc.createElement('span');
        t.className = 'scrub-tick';
        t.style.left = `${s * 20 * pxPerFrame}px`;
        t.textContent = s % 2 === 0 || pxPerFrame >= 3 ? `${s}s` : '';
        this.ticks.append(t);
      }
    }
    if (planned !== this.planned || pxPerFrame !== this.pxPerFrame || this.headX.length === 0) {
      this.headX = Array.from({ length: planned + 1 }, (_, f) => `translateX(${f * pxPerFrame}px)`);
      this.frameText = Array.from({ length: planned + 1 }, (_, f) => String(f));
    }
    this.planned = planned;
    this.available = available;
    this.pxPerFrame = pxPerFrame;
    this.root.style.width = `${Math.max(planned, 1) * pxPerFrame}px`;
    this.generated.style.width = `${available * pxPerFrame}px`;
    this.root.setAttribute('aria-valuemax', String(Math.max(0, available - 1)));
    this.setFrame(this.frame, true);
  }

  /** Moves the playhead (called on every viewer frame; allocates nothing for laid-out frames). */
  setFrame(frame: number, force = false): void {
    if (frame === this.frame && !force) return;
    this.frame = frame;
    this.head.style.transform = this.headX[frame] ?? `translateX(${frame * this.pxPerFrame}px)`;
    this.root.setAttribute('aria-valuenow', this.frameText[frame] ?? String(frame));
  }
}
