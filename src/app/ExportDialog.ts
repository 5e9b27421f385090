/**
 * The export dialog: format (GLB, BVH, NPZ), frame rate (20, 30, 60; resampled with slerp), range
 * (whole timeline or the selected chips), root motion (kept or in place) and BVH units (cm or m).
 * The choices are remembered in localStorage; the file name that will be written is shown as they
 * change. The export itself is the host's (app/exportMotion through App).
 */
import {
  DEFAULT_EXPORT_OPTIONS, EXPORT_FPS, type ExportOptions, normalizeOptions,
} from '../core/motionExport';
import { elementMaker } from './dom';

export const EXPORT_KEY = 'multiact-web.export.v1';

export interface ExportDialogHost {
  /** How many chips the range "selected" would take (0 disables it), and what they are. */
  selection(): { count: number; labels: string[] };
  /** The file name these options give (throws with a reason when they cannot be exported). */
  fileName(opts: ExportOptions): string;
  /** Builds and downloads the file; returns a line for the dialog (or throws). */
  run(opts: ExportOptions): Promise<string>;
}

type Choice<K extends keyof ExportOptions> = [ExportOptions[K], string, string];

export class ExportDialog {
  readonly root: HTMLDialogElement;
  private readonly form: HTMLFormElement;
  private readonly nameEl: HTMLElement;
  private readonly msg: HTMLElement;
  private readonly go: HTMLButtonElement;
  private readonly unitsSet: HTMLFieldSetElement;
  private readonly selectedInput: HTMLInputElement;
  private readonly selectedLabel: HTMLElement;
  private opts: ExportOptions;

  constructor(parent: HTMLElement, private host: ExportDialogHost, private storage: Storage | null = null) {
    const doc = parent.ownerDocument;
    const el = elementMaker(doc);
    this.opts = this.load();
    this.root = el('dialog', 'export-dialog');
    this.root.setAttribute('aria-labelledby', 'export-title');
    this.form = el('form', 'export-form');
    this.form.method = 'dialog';
    const title = el('h2', 'export-title', 'Export motion');
    title.id = 'export-title';
    this.form.append(title);
    const group = <K extends keyof ExportOptions>(key: K, legend: string, choices: Choice<K>[]) => {
      const fs = el('fieldset', `export-${key}`);
      fs.append(el('legend', '', legend));
      for (const [value, text, tip] of choices) {
        const l = el('label', 'export-opt');
        l.title = tip;
        const r = el('input', '');
        r.type = 'radio';
        r.name = key;
        r.value = String(value);
        r.addEventListener('change', () => this.changed());
        l.append(r, doc.createTextNode(` ${text}`));
        fs.append(l);
      }
      this.form.append(fs);
      return fs;
    };
    group('format', 'Format', [
      ['glb', 'GLB', 'Skinned body with one animation for the range and one per chip (Blender, Unity, Unreal, three.js)'],
      ['bvh', 'BVH', 'The skeleton animation (52 joints, Y up)'],
      ['npz', 'NPZ', 'AMASS SMPL-H layout: poses, trans, betas, gender, mocap_framerate, dmpls'],
    ]);
    group('fps', 'Frame rate', EXPORT_FPS.map((f): Choice<'fps'> => [f, `${f} fps`, f === 20 ? 'As generated' : `Resampled from 20 fps (slerp)`]));
    const range = group('range', 'Range', [
      ['all', 'Whole timeline', 'Every generated frame'],
      ['selected', 'Selected chip', 'Only the selected chip (select one on the timeline first)'],
    ]);
    this.selectedInput = range.querySelector<HTMLInputElement>('input[value="selected"]')!;
    this.selectedLabel = this.selectedInput.parentElement!;
    group('root', 'Root motion', [
      ['keep', 'Kept', 'The body travels as generated'],
      ['inPlace', 'In place', 'The root\'s horizontal travel removed, as game engines want (height kept)'],
    ]);
    this.unitsSet = group('bvhUnits', 'BVH units', [
      ['cm', 'Centimetres', 'Most BVH tools and MotionBuilder'],
      ['m', 'Metres', 'Blender\'s BVH import (scale 1.0) gives a figure of human size'],
    ]);
    this.nameEl = el('p', 'export-name');
    this.msg = el('p', 'export-msg');
    this.msg.setAttribute('role', 'status');
    const buttons = el('div', 'export-buttons');
    const cancel = el('button', 'button secondary export-cancel', 'Cancel');
    cancel.type = 'button';
    cancel.addEventListener('click', () => this.close());
    this.go = el('button', 'button primary export-go', 'Download');
    this.go.type = 'button';
    this.go.addEventListener('click', () => void this.download());
    buttons.append(cancel, this.go);
    this.form.append(this.nameEl, this.msg, buttons);
    this.root.append(this.form);
    parent.append(this.root);
  }

  get options(): ExportOptions { return { ...this.opts }; }

  private load(): ExportOptions {
    try {
      const raw = this.storage?.getItem(EXPORT_KEY);
      return normalizeOptions(raw ? JSON.parse(raw) : DEFAULT_EXPORT_OPTIONS);
    } catch {
      return normalizeOptions(DEFAULT_EXPORT_OPTIONS);
    }
  }

  private save(): void {
    try { this.storage?.setItem(EXPORT_KEY, JSON.stringify(this.opts)); } catch { /* storage unavailable */ }
  }

  /** Shows the dialog with the remembered choices. */
  open(): void {
    const sel = this.host.selection();
    this.selectedInput.disabled = sel.count === 0;
    this.selectedLabel.lastChild!.textContent = sel.count === 0 ? ' Selected chip (none selected)' : ` Selected: ${sel.labels.join(', ')}`;
    if (sel.count === 0 && this.opts.range === 'selected') this.opts.range = 'all';
    for (const [k, v] of Object.entries(this.opts)) {
      const r = this.form.querySelector<HTMLInputElement>(`input[name="${k}"][value="${v}"]`);
      if (r) r.checked = true;
    }
    this.msg.textContent = '';
    this.msg.classList.remove('error');
    this.refresh();
    if (!this.root.open) {
      if (typeof this.root.showModal === 'function') this.root.showModal(); else this.root.setAttribute('open', '');
    }
    this.go.focus();
  }

  close(): void {
    if (this.root.open && typeof this.root.close === 'function') this.root.close(); else this.root.removeAttribute('open');
  }

  private changed(): void {
    const fd = new FormData(this.form);
    this.opts = normalizeOptions({
      format: fd.get('format') as ExportOptions['format'], fps: Number(fd.get('fps')) as ExportOptions['fps'],
      range: fd.get('range') as ExportOptions['range'], root: fd.get('root') as ExportOptions['root'],
      bvhUnits: fd.get('bvhUnits') as ExportOptions['bvhUnits'],
    });
    this.save();
    this.refresh();
  }

  private refresh(): void {
    this.unitsSet.hidden = this.opts.format !== 'bvh';
    try {
      this.nameEl.textContent = `File: ${this.host.fileName(this.opts)}`;
      this.nameEl.classList.remove('error');
      this.go.disabled = false;
    } catch (e) {
      this.nameEl.textContent = (e as Error).message.replace(/^[a-zA-Z.]+: /, '');
      this.nameEl.classList.add('error');
      this.go.disabled = true;
    }
  }

  private async download(): Promise<void> {
    this.go.disabled = true;
    try {
      const line = await this.host.run(this.opts);
      this.msg.textContent = line;
      this.msg.classList.remove('error');
      this.close();
    } catch (e) {
      this.msg.textContent = `Export failed: ${(e as Error).message}`;
      this.msg.classList.add('error');
    } finally {
      this.go.disabled = false;
    }
  }
}
