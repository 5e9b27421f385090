import type { Viewer } from './Viewer';

/**
 * A small readout over the 3D view: the frames drawn per second while the view is moving, and,
 * where WebGL runs on the CPU (SwiftShader, llvmpipe: no GPU), "Software rendering" with the
 * renderer's name in its tooltip and a "Full quality" button (the viewer stays cheap there until
 * asked: Viewer.autoEnhanceSoftware). Updated once a second by a timer of its own, never from the
 * render loop. `dispose()` stops it and removes its element.
 */
export class RenderStats {
  readonly root: HTMLElement;
  private readonly text: HTMLElement;
  private readonly full: HTMLButtonElement;
  private readonly timer: ReturnType<typeof setInterval>;
  private lastCount: number;
  private lastAt: number;
  /** The last second's drawing rate (frames per second). */
  fps = 0;

  constructor(container: HTMLElement, private readonly viewer: Viewer) {
    const doc = container.ownerDocument;
    this.root = doc.createElement('div');
    this.root.className = 'view-stats';
    this.text = doc.createElement('span');
    this.text.className = 'view-stats-text';
    this.text.setAttribute('aria-live', 'off');
    this.full = doc.createElement('button');
    this.full.type = 'button';
    this.full.className = 'view-full';
    this.full.textContent = 'Full quality';
    this.full.title = 'Add the environment light and shadows. Without a GPU this can stop the page for 20 s or more.';
    this.full.addEventListener('click', () => { viewer.enhance(); this.full.hidden = true; });
    this.root.append(this.text, this.full);
    const info = viewer.rendererInfo;
    this.root.classList.toggle('software', info.software);
    this.text.title = info.software
      ? `WebGL runs in software here (${info.renderer}): no GPU is in use, so drawing is slow. Turn on hardware acceleration in the browser's settings for smooth playback.`
      : `WebGL renderer: ${info.renderer || 'unknown'}. Frames drawn per second while the view moves.`;
    container.append(this.root);
    this.lastCount = viewer.drawCount;
    this.lastAt = performance.now();
    this.timer = setInterval(() => this.update(), 1000);
    this.update();
  }

  private update(): void {
    const now = performance.now(), n = this.viewer.drawCount;
    this.fps = now > this.lastAt ? ((n - this.lastCount) * 1000) / (now - this.lastAt) : 0;
    this.lastCount = n;
    this.lastAt = now;
    const soft = this.viewer.rendererInfo.software;
    // (the view draws on demand: a still view draws nothing, and 0 fps would read as a fault)
    const rate = this.viewer.playing && this.fps > 0 ? `${Math.round(this.fps)} fps` : '';
    const text = soft ? `Software rendering${rate ? ` \u00b7 ${rate}` : ''}` : rate;
    if (this.text.textContent !== text) this.text.textContent = text;
    this.full.hidden = !soft || this.viewer.isEnhanced;
    this.root.hidden = text === '';
  }

  dispose(): void {
    clearInterval(this.timer);
    this.root.remove();
  }
}
