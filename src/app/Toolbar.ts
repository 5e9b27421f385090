/** The toolbar: undo/redo, share link, embed code, clear, export. Embed mode shows only embed code. */
export interface ToolbarEvents {
  undo(): void;
  redo(): void;
  share(): void;
  embedCode(): void;
  clear(): void;
  /** Opens the export dialog (GLB, BVH or NPZ). */
  exportMotion(): void;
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
    this.needMotion.push(button('tb-export', 'Export\u2026', 'Download the motion: GLB, BVH or AMASS NPZ; frame rate, range, root motion', () => events.exportMotion()));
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
