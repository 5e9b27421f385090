/**
 * "Load SMPL-H": the user's SMPL-H model npz (AMASS/MANO or smplx layout) becomes the body the
 * viewer skins, live, without touching the timeline or the generated motion. The file is read in
 * the page (FileReader / File.arrayBuffer) and never uploaded; it is kept in IndexedDB only when
 * the user ticks "keep on this device", and "Forget" deletes it. A wrong file leaves the current
 * body in place and says what is wrong (missing key, wrong shape) in this panel's status line.
 *
 * Honest limits: joint positions come from the file's J_regressor (rest shape, zero betas). The
 * pose correctives (posedirs), when present, are applied before the viewer's GPU linear blend
 * skinning (src/viewer/PoseCorrectives.ts); normals stay the rest normals. The status text says so.
 */
import type { Body } from '../core/body';
import { BodyStore } from '../core/bodyStore';
import { show } from '../core/manifest';
import { parseSmplhNpz, type SmplhBody } from '../core/smplh';
import { elementMaker, fileButton } from './dom';

export interface SmplhLoaderHost {
  /** Show the body in the viewer (keeps the motion). */
  setBody(body: Body): void;
  /** The body the page started with (the bundled CC0 body), to go back to on Forget. */
  fallbackBody(): Body | null;
}

const MAX_BYTES = 512 * 1024 * 1024;

export class SmplhLoader {
  readonly root: HTMLElement;
  private readonly input: HTMLInputElement;
  private readonly keep: HTMLInputElement;
  private readonly forgetBtn: HTMLButtonElement;
  private readonly msg: HTMLElement;
  private readonly prompt: HTMLElement;
  /** The SMPL-H body in use, or null (the bundled body is shown). */
  current: SmplhBody | null = null;
  currentName = '';
  private bytes: Uint8Array | null = null;
  /** Last message shown, and whether it was an error (for tests and the debug hook). */
  lastMessage = '';
  lastError = false;

  constructor(parent: HTMLElement, private host: SmplhLoaderHost, private store = new BodyStore()) {
    const doc = parent.ownerDocument;
    const el = elementMaker(doc);
    this.root = el('div', 'smplh-loader');
    this.root.setAttribute('role', 'group');
    this.root.setAttribute('aria-label', 'Body');
    this.input = el('input', 'visually-hidden smplh-file');
    this.input.type = 'file';
    this.input.accept = '.npz,application/octet-stream';
    this.input.id = 'smplh-file';
    const label = fileButton(doc, 'button secondary smplh-load', 'Load SMPL-H\u2026', this.input);
    label.title = 'Your SMPL-H model .npz (e.g. smplh/male/model.npz from MANO, or an smplx-style npz). It stays in this browser.';
    const keepLabel = el('label', 'smplh-keep');
    this.keep = el('input', 'smplh-keep-box');
    this.keep.type = 'checkbox';
    keepLabel.append(this.keep, doc.createTextNode(' keep on this device'));
    keepLabel.title = 'Store the file in this browser (IndexedDB) so the next visit uses it. Never uploaded.';
    this.forgetBtn = el('button', 'button secondary smplh-forget', 'Forget');
    this.forgetBtn.type = 'button';
    this.forgetBtn.title = 'Delete the kept SMPL-H file from this browser and show the bundled body';
    this.forgetBtn.hidden = true;
    this.prompt = el('span', 'smplh-prompt');
    this.prompt.hidden = true;
    this.msg = el('span', 'smplh-msg');
    this.msg.setAttribute('role', 'status');
    this.msg.setAttribute('aria-live', 'polite');
    this.root.append(label, this.input, keepLabel, this.forgetBtn, this.prompt, this.msg);
    parent.append(this.root);
    if (!store.available) { this.keep.disabled = true; keepLabel.title = 'This browser gives no IndexedDB: the file cannot be kept.'; }

    this.input.addEventListener('change', () => {
      const f = this.input.files?.[0];
      this.input.value = '';
      if (f) void this.loadFile(f);
    });
    this.keep.addEventListener('change', () => void this.onKeepChanged());
    this.forgetBtn.addEventListener('click', () => void this.forget());
  }

  private say(text: string, error = false): void {
    this.lastMessage = text;
    this.lastError = error;
    this.msg.textContent = text;
    this.msg.classList.toggle('error', error);
  }

  /**
   * For a body-null bundle (the converted official folder): ask for SMPL-H, and say the bundled
   * CC0 body stands in meanwhile. `needed` false hides the prompt.
   */
  setNeeded(needed: boolean, modelId: string): void {
    this.prompt.hidden = !needed || this.current !== null;
    this.prompt.textContent = needed
      ? `Model ${show(modelId)} brings no body: load your SMPL-H .npz. Meanwhile the bundled CC0 MakeHuman body stands in (same 52 joints, not SMPL-H's proportions).`
      : '';
  }

  /** Uses a kept file from an earlier visit, if the user chose to keep one. */
  async restore(): Promise<void> {
    if (!this.store.available) return;
    let kept;
    try {
      kept = await this.store.load();
    } catch (e) {
      this.say(`Could not read the kept SMPL-H file: ${(e as Error).message}`, true);
      return;
    }
    if (!kept) return;
    this.keep.checked = true;
    this.forgetBtn.hidden = false;
    this.use(kept.bytes, kept.name, ' (kept on this device)');
  }

  async loadFile(f: File): Promise<void> {
    if (f.size > MAX_BYTES) { this.say(`"${f.name}" is ${(f.size / 1e6).toFixed(0)} MB: too large for an SMPL-H model (at most ${MAX_BYTES / 1e6} MB). The body is unchanged.`, true); return; }
    let bytes: Uint8Array;
    try {
      bytes = new Uint8Array(await f.arrayBuffer());
    } catch (e) {
      this.say(`Could not read "${f.name}": ${(e as Error).message}. The body is unchanged.`, true);
      return;
    }
    if (this.use(bytes, f.name, '') && this.keep.checked) await this.save();
  }

  /** Parses and shows a body; true on success. Never throws. */
  use(bytes: Uint8Array, name: string, suffix: string): boolean {
    let body: SmplhBody;
    const t0 = performance.now();
    try {
      body = parseSmplhNpz(bytes, { name: `SMPL-H (${name})` });
    } catch (e) {
      const what = (e as Error).message.replace(/^smplh\.parseSmplhNpz: /, '').replace(/^npy\.[a-zA-Z]+: /, '');
      this.say(`"${name}" is not a usable SMPL-H model: ${what}. The body is unchanged.`, true);
      return false;
    }
    this.host.setBody(body);
    this.current = body;
    this.currentName = name;
    this.bytes = bytes;
    this.prompt.hidden = true;
    const n = body.positions.length / 3;
    const pd = body.posedirs
      ? 'pose correctives (posedirs) are in the file and applied before linear blend skinning'
      : 'the file has no pose correctives (posedirs)';
    const dropped = body.droppedWeight > 0.01 ? `; skin weights reduced to 4 per vertex (largest dropped ${body.droppedWeight.toFixed(2)})` : '';
    this.say(`Body: SMPL-H "${name}"${suffix}, ${n} vertices, joints from its J_regressor; ${pd}${dropped}. Parsed in ${(performance.now() - t0).toFixed(0)} ms, in this browser only.`);
    return true;
  }

  private async save(): Promise<void> {
    if (!this.bytes) return;
    try {
      await this.store.save(this.currentName, this.bytes);
      this.forgetBtn.hidden = false;
      this.say(`${this.lastMessage} Kept on this device (IndexedDB); Forget deletes it.`);
    } catch (e) {
      this.keep.checked = false;
      this.say(`The body is shown but could not be kept: ${(e as Error).message}`, true);
    }
  }

  private async onKeepChanged(): Promise<void> {
    if (this.keep.checked) {
      if (this.current) await this.save();
      return;
    }
    // Unticking removes what was kept (the body stays shown for this visit).
    try {
      await this.store.forget();
      this.forgetBtn.hidden = true;
      if (this.current) this.say(`Body: SMPL-H "${this.currentName}" for this visit only; nothing is kept on this device.`);
    } catch (e) {
      this.say(`Could not forget the kept file: ${(e as Error).message}`, true);
    }
  }

  /** Deletes the kept file and goes back to the bundled body. */
  async forget(): Promise<void> {
    try {
      await this.store.forget();
    } catch (e) {
      this.say(`Could not forget the kept file: ${(e as Error).message}`, true);
      return;
    }
    this.keep.checked = false;
    this.forgetBtn.hidden = true;
    this.current = null;
    this.bytes = null;
    const fb = this.host.fallbackBody();
    if (fb) this.host.setBody(fb);
    this.say('Forgot the SMPL-H file (deleted from this browser); showing the bundled body.');
  }
}
