import type { Viewer } from './Viewer';

/**
 * Playback controls for a Viewer: play/pause, previous / next frame, scrub bar, time readout (the frame in its
 * tooltip), loop, speed, camera follow; keyboard: Space play/pause, Left/Right step one frame (Shift: 10), Home/End.
 * Builds its own DOM inside `container`; `dispose()` removes it and every listener.
 */
export interface PlayerControlsOptions {
  /** Where keyboard shortcuts are listened for (default: window). */
  keyTarget?: Window | HTMLElement;
  speeds?: number[];
}

export class PlayerControls {
  readonly root: HTMLDivElement;
  private readonly viewer: Viewer;
  private readonly playBtn: HTMLButtonElement;
  private readonly prevBtn: HTMLButtonElement;
  private readonly nextBtn: HTMLButtonElement;
  private readonly scrub: HTMLInputElement;
  private readonly readout: HTMLOutputElement;
  private readonly loopBox: HTMLInputElement;
  private readonly followBox: HTMLInputElement;
  private readonly speedSel: HTMLSelectElement;
  private readonly keyTarget: Window | HTMLElement;
  private readonly offs: (() => void)[] = [];
  private resumeAfterScrub = false;

  constructor(container: HTMLElement, viewer: Viewer, opts: PlayerControlsOptions = {}) {
    this.viewer = viewer;
    const doc = container.ownerDocument;
    const el = <K extends keyof HTMLElementTagNameMap>(tag: K, cls: string, attrs: Record<string, string> = {}) => {
      const e = doc.createElement(tag);
      e.className = cls;
      for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
      return e;
    };
    this.root = el('div', 'player-controls', { role: 'group', 'aria-label': 'Playback' });
    this.playBtn = el('button', 'pc-play', { type: 'button', 'aria-label': 'Play', title: 'Play / pause (Space)' });
    this.prevBtn = el('button', 'pc-step pc-prev', { type: 'button', 'aria-label': 'Previous frame', title: 'Previous frame (\u2190; Shift: 10)' });
    this.prevBtn.textContent = '\u25c0|';
    this.nextBtn = el('button', 'pc-step pc-next', { type: 'button', 'aria-label': 'Next frame', title: 'Next frame (\u2192; Shift: 10)' });
    this.nextBtn.textContent = '|\u25b6';
    this.scrub = el('input', 'pc-scrub', { type: 'range', min: '0', max: '0', step: '1', value: '0', 'aria-label': 'Frame' });
    this.readout = el('output', 'pc-readout', { 'aria-live': 'off' });
    const loopLabel = el('label', 'pc-toggle');
    this.loopBox = el('input', 'pc-loop', { type: 'checkbox' });
    loopLabel.append(this.loopBox, doc.createTextNode(' Loop'));
    const speedLabel = el('label', 'pc-speed-label');
    this.speedSel = el('select', 'pc-speed', { 'aria-label': 'Playback speed' });
    for (const s of opts.speeds ?? [0.25, 0.5, 1, 1.5, 2]) {
      const o = doc.createElement('option');
      o.value = String(s); o.textContent = `${s}\u00d7`;
      this.speedSel.append(o);
    }
    speedLabel.append(doc.createTextNode('Speed '), this.speedSel);
    const followLabel = el('label', 'pc-toggle');
    this.followBox = el('input', 'pc-follow', { type: 'checkbox' });
    followLabel.append(this.followBox, doc.createTextNode(' Follow'));
    this.root.append(this.playBtn, this.prevBtn, this.nextBtn, this.scrub, this.readout, loopLabel, speedLabel, followLabel);
    container.append(this.root);

    this.loopBox.checked = viewer.loop;
    this.followBox.checked = viewer.follow;
    this.speedSel.value = String(viewer.speed);
    if (this.speedSel.selectedIndex < 0) this.speedSel.value = '1';

    this.listen(this.playBtn, 'click', () => viewer.toggle());
    this.listen(this.prevBtn, 'click', (e) => viewer.step((e as MouseEvent).shiftKey ? -10 : -1));
    this.listen(this.nextBtn, 'click', (e) => viewer.step((e as MouseEvent).shiftKey ? 10 : 1));
    this.listen(this.scrub, 'pointerdown', () => { this.resumeAfterScrub = viewer.playing; viewer.pause(); });
    this.listen(this.scrub, 'input', () => viewer.seek(Number(this.scrub.value)));
    this.listen(this.scrub, 'change', () => { if (this.resumeAfterScrub) viewer.play(); this.resumeAfterScrub = false; });
    this.listen(this.loopBox, 'change', () => { viewer.loop = this.loopBox.checked; });
    this.listen(this.followBox, 'change', () => { viewer.follow = this.followBox.checked; });
    this.listen(this.speedSel, 'change', () => { viewer.speed = Number(this.speedSel.value); });
    this.keyTarget = opts.keyTarget ?? doc.defaultView ?? window;
    this.listen(this.keyTarget, 'keydown', (e) => this.onKey(e as KeyboardEvent));

    const refresh = () => this.refresh();
    for (const t of ['frame', 'play', 'pause', 'ended', 'motion', 'append'] as const) this.offs.push(viewer.on(t, refresh));
    this.refresh();
  }

  /** Bring the DOM in line with the viewer (called on every viewer event, i.e. at most 20 times/s). */
  refresh(): void {
    const v = this.viewer;
    const n = v.numFrames;
    const playing = v.playing && !(v.player.atEnd);
    this.playBtn.textContent = playing ? '\u275a\u275a' : '\u25b6';
    this.playBtn.setAttribute('aria-label', playing ? 'Pause' : 'Play');
    this.playBtn.disabled = n === 0;
    this.prevBtn.disabled = n === 0;
    this.nextBtn.disabled = n === 0;
    this.scrub.disabled = n === 0;
    const max = String(Math.max(0, n - 1));
    if (this.scrub.max !== max) this.scrub.max = max;
    this.scrub.value = String(v.frame);
    this.scrub.setAttribute('aria-valuetext', n === 0 ? 'no motion' : `frame ${v.frame + 1} of ${n}, ${v.time.toFixed(1)} seconds`);
    // seconds on screen; the frame in the tooltip
    this.readout.textContent = n === 0 ? 'rest pose' : `${v.time.toFixed(2)} / ${v.duration.toFixed(2)} s`;
    this.readout.title = n === 0 ? '' : `frame ${v.frame + 1} of ${n}`;
  }

  dispose(): void {
    for (const off of this.offs.splice(0)) off();
    this.root.remove();
  }

  private onKey(e: KeyboardEvent): void {
    if (e.defaultPrevented || e.ctrlKey || e.metaKey || e.altKey) return;
    const t = e.target as HTMLElement | null;
    const tag = t?.tagName;
    // Leave keys to text fields, selects and buttons (Space on a focused button clicks it natively).
    if (tag === 'TEXTAREA' || tag === 'SELECT' || t?.isContentEditable) return;
    if (tag === 'INPUT' && (t as HTMLInputElement).type !== 'range' && (t as HTMLInputElement).type !== 'checkbox') return;
    const v = this.viewer;
    switch (e.key) {
      case ' ':
        // Space clicks a focused button or checkbox natively; on the scrub bar it is ours.
        if (tag === 'BUTTON' || (tag === 'INPUT' && (t as HTMLInputElement).type !== 'range')) return;
        v.toggle(); break;
      case 'ArrowRight': v.step(e.shiftKey ? 10 : 1); break;
      case 'ArrowLeft': v.step(e.shiftKey ? -10 : -1); break;
      case 'Home': v.pause(); v.seek(0); break;
      case 'End': v.pause(); v.seek(v.numFrames - 1); break;
      default: return;
    }
    e.preventDefault();
  }

  private listen(target: EventTarget, type: string, fn: (e: Event) => void): void {
    target.addEventListener(type, fn);
    this.offs.push(() => target.removeEventListener(type, fn));
  }
}
