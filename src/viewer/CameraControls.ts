import type { CameraView, Viewer } from './Viewer';

/**
 * Camera buttons over the 3D view: reset (the three-quarter framing on the body) and the front,
 * side and top views; keys 0 (reset), 1 (front), 3 (side), 7 (top), as on Blender's number pad.
 * The group is one Tab stop (a toolbar: Left/Right, Home/End move between its buttons). Builds its own DOM inside `container`; `dispose()` removes it and every listener.
 */
export interface CameraButton { key: string; view: CameraView | 'reset'; text: string; label: string }

export const CAMERA_BUTTONS: readonly CameraButton[] = [
  { key: '0', view: 'reset', text: '\u27f2', label: 'Reset the camera' },
  { key: '1', view: 'front', text: 'Front', label: 'Front view' },
  { key: '3', view: 'side', text: 'Side', label: 'Side view' },
  { key: '7', view: 'top', text: 'Top', label: 'Top view' },
];

export class CameraControls {
  readonly root: HTMLDivElement;
  private readonly offs: (() => void)[] = [];

  constructor(container: HTMLElement, private readonly viewer: Viewer, opts: { keyTarget?: Window | HTMLElement } = {}) {
    const doc = container.ownerDocument;
    this.root = doc.createElement('div');
    this.root.className = 'camera-controls';
    this.root.setAttribute('role', 'toolbar');
    this.root.setAttribute('aria-label', 'Camera');
    for (const [i, b] of CAMERA_BUTTONS.entries()) {
      const btn = doc.createElement('button');
      btn.type = 'button';
      btn.className = `cam-btn cam-${b.view}`;
      btn.textContent = b.text;
      btn.setAttribute('aria-label', b.label);
      btn.title = `${b.label} (${b.key})`;
      btn.tabIndex = i === 0 ? 0 : -1;
      this.listen(btn, 'click', () => this.apply(b.view));
      this.listen(btn, 'keydown', (e) => this.onToolbarKey(e as KeyboardEvent, i));
      this.root.append(btn);
    }
    container.append(this.root);
    this.listen(opts.keyTarget ?? doc.defaultView ?? window, 'keydown', (e) => this.onKey(e as KeyboardEvent));
  }

  apply(view: CameraView | 'reset'): void {
    if (view === 'reset') this.viewer.resetCamera(); else this.viewer.view(view);
  }

  dispose(): void {
    for (const off of this.offs.splice(0)) off();
    this.root.remove();
  }

  private onKey(e: KeyboardEvent): void {
    if (e.defaultPrevented || e.ctrlKey || e.metaKey || e.altKey) return;
    const t = e.target as HTMLElement | null;
    const tag = t?.tagName;
    if (tag === 'TEXTAREA' || tag === 'SELECT' || t?.isContentEditable) return;
    if (tag === 'INPUT' && (t as HTMLInputElement).type !== 'range' && (t as HTMLInputElement).type !== 'checkbox') return;
    const b = CAMERA_BUTTONS.find((x) => x.key === e.key);
    if (!b) return;
    this.apply(b.view);
    e.preventDefault();
  }

  /** Roving tabindex: the arrows move focus (and the Tab stop) between the buttons. */
  private onToolbarKey(e: KeyboardEvent, i: number): void {
    const n = CAMERA_BUTTONS.length;
    const j = e.key === 'ArrowRight' ? (i + 1) % n : e.key === 'ArrowLeft' ? (i + n - 1) % n : e.key === 'Home' ? 0 : e.key === 'End' ? n - 1 : -1;
    if (j < 0 || e.altKey || e.ctrlKey || e.metaKey) return;
    const btns = this.root.querySelectorAll<HTMLButtonElement>('button');
    btns.forEach((b, k) => { b.tabIndex = k === j ? 0 : -1; });
    btns[j].focus();
    e.preventDefault(); // (not a frame step: PlayerControls leaves handled keys alone)
  }

  private listen(target: EventTarget, type: string, fn: (e: Event) => void): void {
    target.addEventListener(type, fn);
    this.offs.push(() => target.removeEventListener(type, fn));
  }
}
