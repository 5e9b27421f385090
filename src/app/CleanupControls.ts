/**
 * "Clean-up: seams · ground · feet" (motion finishing, core/finish), three checkboxes, default on,
 * and the researchers' "as generated" switch that shows the raw model output. Changing them never
 * regenerates: the app re-finishes the frames it has.
 */
import type { FinishSettings } from '../core/finish/options';

export class CleanupControls {
  readonly root: HTMLElement;
  private readonly boxes: Record<keyof FinishSettings, HTMLInputElement>;

  constructor(container: HTMLElement, where: 'append' | 'before', onChange: (s: FinishSettings) => void) {
    const doc = container.ownerDocument;
    this.root = doc.createElement('div');
    this.root.className = 'cleanup';
    this.root.setAttribute('role', 'group');
    this.root.setAttribute('aria-label', 'Clean-up of the generated motion');
    const title = doc.createElement('span');
    title.className = 'cleanup-title';
    title.textContent = 'Clean-up:';
    this.root.append(title);
    const box = (key: keyof FinishSettings, text: string, tip: string) => {
      const l = doc.createElement('label');
      l.className = `cleanup-opt cleanup-${key}`;
      l.title = tip;
      const b = doc.createElement('input');
      b.type = 'checkbox';
      b.name = key;
      b.addEventListener('change', () => onChange(this.value()));
      l.append(b, doc.createTextNode(` ${text}`));
      return { l, b };
    };
    const seams = box('seams', 'seams', 'Blend each step into the one before (no pop at the seams)');
    const ground = box('ground', 'ground', 'Put the feet in contact on the floor at every step');
    const feet = box('feet', 'feet', 'Pin planted feet (no foot sliding), legs follow by IK');
    const raw = box('asGenerated', 'as generated', 'Show the raw model output (no clean-up), e.g. for research');
    raw.l.classList.add('cleanup-raw');
    const dot = () => { const s = doc.createElement('span'); s.className = 'cleanup-sep'; s.textContent = '\u00b7'; return s; };
    this.root.append(seams.l, dot(), ground.l, dot(), feet.l, raw.l);
    this.boxes = { seams: seams.b, ground: ground.b, feet: feet.b, asGenerated: raw.b };
    if (where === 'before') container.before(this.root);
    else container.append(this.root);
  }

  value(): FinishSettings {
    return { seams: this.boxes.seams.checked, ground: this.boxes.ground.checked, feet: this.boxes.feet.checked, asGenerated: this.boxes.asGenerated.checked };
  }

  set(s: FinishSettings): void {
    for (const k of Object.keys(this.boxes) as (keyof FinishSettings)[]) this.boxes[k].checked = s[k];
    for (const k of ['seams', 'ground', 'feet'] as const) this.boxes[k].disabled = s.asGenerated;
    this.root.classList.toggle('raw', s.asGenerated);
  }

  dispose(): void {
    this.root.remove();
  }
}
