/**
 * The timeline strip's horizontal view: its scale (pixels per frame: fit to the width, widened so
 * chip labels fit, times the user's zoom), zoom with Ctrl+wheel (a trackpad pinch sends the same)
 * or a two-finger pinch, and following the playhead while the motion plays. A scroll that the user
 * makes (wheel, scroll bar, a swipe, focus moving to a chip) pauses following for a few seconds.
 */
export interface ViewportEvents {
  /** The zoom changed: lay the strip out again (then scale() gives the new pixels per frame). */
  zoomed(): void;
}

/** Fit scale bounds (the strip as before zoom existed) and the zoom range. */
const FIT_MIN = 1.5, FIT_MAX = 6;
/** Labels widen the strip up to this many pixels per frame (a chip too short even then is cut). */
const LABEL_MAX = 6;
const ZOOM_MIN = 0.25, ZOOM_MAX = 16;
/** How long a user's own scroll pauses following the playhead (ms). */
const USER_PAUSE_MS = 3000;

export class TimelineViewport {
  /** The user's zoom, a factor on the fitted scale. */
  zoom = 1;
  /** The last scale handed out (pixels per frame). */
  px = 2;
  private userUntil = 0;
  /** scrollLeft as this class last set it (a scroll event elsewhere is the user's). */
  private expected = -1;
  private pinchDist = 0;
  private readonly abort = new AbortController();
  /**
   * The scroller's clientWidth, scrollWidth and scrollLeft as last seen after a layout (a
   * ResizeObserver on it and its children, its scroll events, setScroll); NaN until then. Reading
   * them from the element after the page changed the DOM lays the page out again at once: follow()
   * runs on every played frame and scale() on every render, while steps land.
   */
  private width = NaN;
  private content = NaN;
  private left = NaN;
  private readonly sizes: ResizeObserver | null;
  private readonly observed = new WeakSet<Element>();

  constructor(private readonly scroller: HTMLElement, private readonly events: ViewportEvents) {
    const signal = this.abort.signal;
    const pause = () => { this.userUntil = performance.now() + USER_PAUSE_MS; };
    scroller.addEventListener('wheel', (ev) => {
      if (!ev.ctrlKey && !ev.metaKey) { pause(); return; }
      ev.preventDefault(); // (the page itself does not zoom)
      this.zoomAt(Math.exp(-ev.deltaY * 0.0025), ev.clientX);
    }, { passive: false, signal });
    scroller.addEventListener('scroll', () => {
      this.left = scroller.scrollLeft;
      if (Math.abs(this.left - this.expected) > 1) pause();
    }, { passive: true, signal });
    this.sizes = typeof ResizeObserver === 'undefined' ? null : new ResizeObserver(() => {
      // (called after layout: these reads are free)
      this.width = scroller.clientWidth;
      this.content = scroller.scrollWidth;
      this.left = scroller.scrollLeft;
    });
    this.watch();
    scroller.addEventListener('focusin', pause, { signal });
    scroller.addEventListener('touchstart', (ev) => {
      pause();
      this.pinchDist = ev.touches.length === 2 ? dist(ev.touches) : 0;
    }, { passive: true, signal });
    scroller.addEventListener('touchmove', (ev) => {
      if (ev.touches.length !== 2 || this.pinchDist === 0) return;
      ev.preventDefault(); // a pinch zooms the strip, it does not pan it
      const d = dist(ev.touches);
      this.zoomAt(d / this.pinchDist, (ev.touches[0].clientX + ev.touches[1].clientX) / 2);
      this.pinchDist = d;
      pause();
    }, { passive: false, signal });
    scroller.addEventListener('touchend', (ev) => { if (ev.touches.length < 2) this.pinchDist = 0; }, { passive: true, signal });
  }

  /** Removes the listeners (the app re-mounts on another model). */
  dispose(): void {
    this.abort.abort();
    this.sizes?.disconnect();
  }

  /**
   * Observes the scroller, its children and theirs (the strip's track, whose min-width sets the
   * scroll width) where not yet observed: the view adds them after this class starts.
   */
  private watch(): void {
    if (!this.sizes) return;
    const els = [this.scroller, ...Array.from(this.scroller.children)];
    for (const c of Array.from(this.scroller.children)) els.push(...Array.from(c.children));
    for (const el of els) {
      if (!this.observed.has(el)) { this.observed.add(el); this.sizes.observe(el); }
    }
  }

  /**
   * Pixels per frame for `total` frames in the strip's width, at least `labelPx` (what the chip
   * labels need, capped), times the zoom.
   */
  scale(total: number, labelPx = 0): number {
    this.watch();
    const width = (Number.isNaN(this.width) ? this.scroller.clientWidth : this.width) || 800;
    const fit = Math.max(FIT_MIN, Math.min(FIT_MAX, (width - 40) / Math.max(total, 240)));
    this.px = Math.max(fit, Math.min(LABEL_MAX, labelPx)) * this.zoom;
    return this.px;
  }

  /** Zooms by `factor` keeping the frame under `clientX` where it is. */
  zoomAt(factor: number, clientX: number): void {
    const z = Math.max(ZOOM_MIN, Math.min(ZOOM_MAX, this.zoom * factor));
    if (z === this.zoom) return;
    const x = clientX - this.scroller.getBoundingClientRect().left;
    const pad = parseFloat(this.scroller.ownerDocument.defaultView!.getComputedStyle(this.scroller).paddingLeft) || 0;
    const frame = (this.scroller.scrollLeft + x - pad) / this.px;
    this.zoom = z;
    this.events.zoomed();
    this.setScroll(frame * this.px + pad - x);
  }

  /**
   * While playing: keeps `frame` in view, scrolling the strip a page on when the playhead nears
   * its right edge (or is left of the view). Allocation-free (runs on every played frame).
   */
  follow(frame: number): void {
    if (performance.now() < this.userUntil) return;
    const s = this.scroller;
    const w = Number.isNaN(this.width) ? s.clientWidth : this.width;
    if ((Number.isNaN(this.content) ? s.scrollWidth : this.content) <= w) return;
    const x = frame * this.px;
    const left = Number.isNaN(this.left) ? s.scrollLeft : this.left;
    if (x < left || x > left + w - 60) this.setScroll(x - w * 0.15);
  }

  private setScroll(v: number): void {
    const s = this.scroller;
    s.scrollLeft = Math.max(0, v);
    this.expected = this.left = s.scrollLeft;
  }
}

function dist(t: TouchList): number {
  return Math.hypot(t[0].clientX - t[1].clientX, t[0].clientY - t[1].clientY);
}
