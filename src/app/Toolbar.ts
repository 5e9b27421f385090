/** The toolbar: undo/redo, share link, embed code, clear, export. Embed mode shows only embed code. */
export interface ToolbarEvents {
  undo(): void;
  redo(): void;
  share(): void;
  embedCode(): void;
  clear(): void;
  exportAs(kind: 'glb' | 'bvh' | 'npz'): void;
}

export class Toolbar {
  readonly root: HTMLElement;
  private readonly undoBtn: HTMLButtonElement;
  private readonly redoBtn: HTMLButtonElement;
  private readonly needMotion: HTMLButtonElement[] = [];

  constructor(container: HTMLElement, embed: boolean, events: ToolbarEvents) {
    const doc = container.ownerDocument;
    this.root = doc.createElement('div');
    this.root.className = 'toolbar';
    this.root.setAttribute('role', 'toolbar');
    this.root.setAttribute('aria-label', 'Timeline actions');
    const button = (cls: string, text: string, title: string, fn: () => void) => {
      const b = doc.createElement('button');
      b.type = 'button';
      b.className = `button ${cls}`;
      b.textContent = text;
      b.title = title;
      b.addEventListener('click', fn);
      this.root.append(b);
      return b;
    };
    this.undoBtn = button('tb-undo', '\u21b6 Undo', 'Undo (Ctrl+Z)', () => events.undo());
    this.redoBtn = button('tb-redo', '\u21b7 Redo', 'Redo (Ctrl+Shift+Z)', () => events.redo());
    this.needMotion.push(button('tb-share', 'Share link', 'Copy a link that replays this timeline exactly', () => events.share()));
    this.needMotion.push(button('tb-embed', 'Embed code', 'Copy an <iframe> snippet for a web page', () => events.embedCode()));
    this.needMotion.push(button('tb-glb', 'GLB', 'Download the skinned body with its animation (glTF binary)', () => events.exportAs('glb')));
    this.needMotion.push(button('tb-bvh', 'BVH', 'Download the SMPL-H skeleton animation (BVH, Y up, cm)', () => events.exportAs('bvh')));
    this.needMotion.push(button('tb-npz', 'NPZ', 'Download AMASS-style poses/trans (npz)', () => events.exportAs('npz')));
    this.needMotion.push(button('tb-clear', 'Clear', 'Remove every chip (undoable)', () => events.clear()));
    if (embed) for (const b of this.root.querySelectorAll('button')) if (!b.classList.contains('tb-embed')) b.hidden = true;
    container.append(this.root);
  }

  update(canUndo: boolean, canRedo: boolean, hasChips: boolean): void {
    this.undoBtn.disabled = !canUndo;
    this.redoBtn.disabled = !canRedo;
    for (const b of this.needMotion) b.disabled = !hasChips;
  }
}
