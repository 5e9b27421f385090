/**
 * The palette: one chip per manifest label (labels never come from code). A chip is dragged onto
 * the timeline with a pointer (mouse, pen or touch), or added with Enter/Space/click. One Tab stop
 * (roving tabindex): the arrow keys, Home and End move between the chips.
 */
import type { Manifest } from '../core/manifest';
import { labelColor } from './colors';

export interface PaletteEvents {
  /** Add the label at the end of the timeline (keyboard, click). */
  add(label: string): void;
  /** A pointer drag of the label began. */
  dragStart(label: string, ev: PointerEvent, chip: HTMLElement): void;
}

export class Palette {
  readonly root: HTMLElement;

  constructor(container: HTMLElement, m: Manifest, events: PaletteEvents) {
    const doc = container.ownerDocument;
    this.root = doc.createElement('div');
    this.root.className = 'palette';
    this.root.setAttribute('role', 'toolbar');
    this.root.setAttribute('aria-label', 'Actions: drag one onto the timeline, or press Enter to add it at the end');
    for (const label of m.labels) {
      const chip = doc.createElement('button');
      chip.type = 'button';
      chip.className = 'chip palette-chip';
      chip.dataset.label = label;
      chip.textContent = label;
      chip.style.setProperty('--chip-color', labelColor(m, label));
      chip.title = `${label}: drag onto the timeline, or press Enter to add it at the end`;
      let downAt: { x: number; y: number; id: number } | null = null;
      chip.addEventListener('pointerdown', (ev) => {
        if (ev.button !== 0) return;
        downAt = { x: ev.clientX, y: ev.clientY, id: ev.pointerId };
        chip.setPointerCapture?.(ev.pointerId); // keep getting moves once the pointer leaves the chip
      });
      chip.addEventListener('pointermove', (ev) => {
        if (!downAt || ev.pointerId !== downAt.id) return;
        if (Math.hypot(ev.clientX - downAt.x, ev.clientY - downAt.y) > 4) {
          downAt = null;
          events.dragStart(label, ev, chip);
        }
      });
      chip.addEventListener('pointerup', (ev) => {
        if (downAt && ev.pointerId === downAt.id) events.add(label); // a tap or click adds
        downAt = null;
      });
      chip.addEventListener('pointercancel', () => { downAt = null; });
      chip.addEventListener('keydown', (ev) => {
        if (ev.key === 'Enter' || ev.key === ' ') {
          ev.preventDefault();
          events.add(label);
        } else if (!ev.altKey && !ev.ctrlKey && !ev.metaKey && this.onArrow(chip, ev.key)) {
          ev.preventDefault();
          ev.stopPropagation();
        }
      });
      chip.addEventListener('focus', () => this.setCurrent(chip));
      chip.tabIndex = this.root.childElementCount === 0 ? 0 : -1;
      this.root.append(chip);
    }
    container.append(this.root);
  }

  private get chips(): HTMLElement[] {
    return Array.from(this.root.children) as HTMLElement[];
  }

  /** The chip that Tab lands on: the one focused last. */
  private setCurrent(chip: HTMLElement): void {
    for (const c of this.chips) c.tabIndex = c === chip ? 0 : -1;
  }

  private onArrow(chip: HTMLElement, key: string): boolean {
    const all = this.chips;
    const i = all.indexOf(chip);
    const j = key === 'ArrowRight' || key === 'ArrowDown' ? i + 1 : key === 'ArrowLeft' || key === 'ArrowUp' ? i - 1
      : key === 'Home' ? 0 : key === 'End' ? all.length - 1 : null;
    if (j === null) return false;
    const next = all[Math.max(0, Math.min(all.length - 1, j))];
    this.setCurrent(next);
    next.focus();
    next.scrollIntoView?.({ block: 'nearest', inline: 'nearest' });
    return true;
  }
}
