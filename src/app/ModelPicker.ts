/**
 * Which model the page runs: the bundled default, a converted official MultiAct folder
 * (public/models/official/), a same-origin folder URL, or the user's own local files
 * (manifest.json + macvae.onnx picked together; they are read as object URLs, never uploaded).
 *
 * - `chooseStartModel` resolves `?model=<id|folder>` (or, without one, the model id inside a share
 *   link), checks the folder's manifest before the app starts, and falls back to the default
 *   bundle with a message when it cannot be used (the timeline in the link or autosave is kept).
 * - `ModelPicker` is the control: picking a folder reloads the page with `?model=` and the
 *   current timeline as a share link; picking local files hands a checked source to the page,
 *   which re-mounts the app on it in place.
 */
import { parseManifest, show, type Manifest } from '../core/manifest';
import {
  DEFAULT_MODEL, KNOWN_MODELS, folderForManifestId, folderSource, localSource, missingFiles, resolveModel,
  withModelParam, type ModelFolder, type ModelSource,
} from '../core/modelRegistry';
import { decodeRaw } from '../core/shareLink';
import './modelBar.css';
import { elementMaker, fileButton } from './dom';

export interface StartChoice {
  folder: ModelFolder;
  source: ModelSource;
  /** The folder's manifest, when it was read here (null for the default: the app reads it). */
  manifest: Manifest | null;
  /** What could not be honoured (shown to the user). */
  problems: string[];
}

async function fetchManifest(source: ModelSource): Promise<Manifest> {
  const url = source.resolve('manifest.json');
  let res: Response;
  try {
    res = await fetch(url);
  } catch (e) {
    throw new Error(`could not fetch ${source.describe}manifest.json: ${(e as Error).message}`);
  }
  if (!res.ok) throw new Error(`${source.describe}manifest.json answered HTTP ${res.status}${res.status === 404 ? ' (no model folder there)' : ''}`);
  return parseManifest(await res.text());
}

/**
 * The model to start with. Never throws: a bad `?model=` or an unreadable folder gives the default
 * bundle and a problem; the bad parameter is removed from the address bar (the hash is kept).
 */
export async function chooseStartModel(win: Window): Promise<StartChoice> {
  const params = new URLSearchParams(win.location.search);
  const asked = params.get('model');
  const problems: string[] = [];
  let { folder, problem } = resolveModel(asked);
  if (problem) problems.push(problem);
  if (asked === null) {
    const linked = folderForManifestId(decodeRaw(win.location.hash).modelId);
    if (linked) folder = linked;
  }
  const def = KNOWN_MODELS.find((k) => k.id === DEFAULT_MODEL)!;
  if (folder.id === DEFAULT_MODEL) {
    if (problem) win.history.replaceState(null, '', withModelParam(win.location.href, null));
    return { folder, source: folderSource(folder, win.location.href), manifest: null, problems };
  }
  const source = folderSource(folder, win.location.href);
  try {
    const manifest = await fetchManifest(source);
    return { folder, source, manifest, problems };
  } catch (e) {
    problems.push(`model ${show(folder.id)}: ${(e as Error).message}; opened the default model instead`);
    if (asked !== null) win.history.replaceState(null, '', withModelParam(win.location.href, null));
    return { folder: def, source: folderSource(def, win.location.href), manifest: null, problems };
  }
}

/** A checked local pick: the source (object URLs) and its manifest. */
export interface LocalPick {
  source: ModelSource;
  manifest: Manifest;
  /** Object URLs to revoke when the pick is replaced. */
  urls: string[];
  names: string[];
}

/** Reads the picked files' manifest and checks every file it names is among them. Throws with the reason. */
export async function checkLocalPick(files: readonly File[], createUrl: (f: File) => string = (f) => URL.createObjectURL(f)): Promise<LocalPick> {
  if (files.length === 0) throw new Error('no files were picked');
  const path = (f: File) => (f as File & { webkitRelativePath?: string }).webkitRelativePath || f.name;
  const mf = files.find((f) => f.name === 'manifest.json');
  if (!mf) throw new Error(`the picked files have no manifest.json (got ${files.slice(0, 6).map((f) => show(f.name)).join(', ')}); pick manifest.json and macvae.onnx together`);
  let manifest: Manifest;
  try {
    manifest = parseManifest(await mf.text());
  } catch (e) {
    throw new Error(`manifest.json: ${(e as Error).message}`);
  }
  const needed = manifest.models.map((m) => m.file);
  const missing = missingFiles(needed, files.map(path));
  if (missing.length) throw new Error(`manifest.json of ${show(manifest.id)} names ${missing.map((f) => show(f)).join(', ')}, not among the picked files; pick ${missing.length > 1 ? 'them' : 'it'} too`);
  const urls: string[] = [];
  const map = new Map<string, string>();
  for (const f of files) {
    const u = createUrl(f);
    urls.push(u);
    map.set(path(f), u);
  }
  return { source: localSource(map), manifest, urls, names: files.map((f) => f.name) };
}

export interface ModelPickerHost {
  /** The current timeline as a share-link fragment (carried across a folder switch). */
  shareFragment(): string;
  /** Re-mount the app on checked local files. */
  openLocal(pick: LocalPick): void;
  /** Navigate (page reload). */
  navigate(url: string): void;
}

export class ModelPicker {
  readonly root: HTMLElement;
  private readonly select: HTMLSelectElement;
  private readonly urlInput: HTMLInputElement;
  private readonly msg: HTMLElement;
  private readonly fileInput: HTMLInputElement;
  private local: LocalPick | null = null;
  lastMessage = '';
  lastError = false;

  constructor(parent: HTMLElement, private host: ModelPickerHost, current: StartChoice, private win: Window = parent.ownerDocument.defaultView!) {
    const doc = parent.ownerDocument;
    const el = elementMaker(doc);
    this.root = el('div', 'model-picker');
    this.root.setAttribute('role', 'group');
    this.root.setAttribute('aria-label', 'Model');
    const lab = el('label', 'model-label', 'Model');
    this.select = el('select', 'model-select');
    this.select.id = 'model-select';
    lab.htmlFor = this.select.id;
    for (const k of KNOWN_MODELS) this.option(k.id, k.title);
    if (!KNOWN_MODELS.some((k) => k.id === current.folder.id)) this.option(current.folder.id, current.folder.title);
    this.option('__url', 'Folder URL on this site\u2026');
    this.select.value = current.folder.id;
    this.urlInput = el('input', 'model-url');
    this.urlInput.type = 'text';
    this.urlInput.placeholder = 'models/official/';
    this.urlInput.setAttribute('aria-label', 'Model folder URL (relative to this page)');
    this.urlInput.hidden = true;
    const go = el('button', 'button secondary model-go', 'Open');
    go.type = 'button';
    go.hidden = true;
    this.fileInput = el('input', 'visually-hidden model-files');
    this.fileInput.type = 'file';
    this.fileInput.multiple = true;
    this.fileInput.accept = '.json,.onnx,.bin,application/json,application/octet-stream';
    this.fileInput.id = 'model-files';
    const fileLabel = fileButton(doc, 'button secondary model-local', 'Open local model\u2026', this.fileInput);
    fileLabel.title = 'Pick manifest.json and macvae.onnx of a converted model folder (they stay on this machine)';
    this.msg = el('span', 'model-msg');
    this.msg.setAttribute('role', 'status');
    this.root.append(lab, this.select, this.urlInput, go, fileLabel, this.fileInput, this.msg);
    parent.append(this.root);

    this.select.addEventListener('change', () => {
      const v = this.select.value;
      const isUrl = v === '__url';
      this.urlInput.hidden = !isUrl;
      go.hidden = !isUrl;
      if (isUrl) { this.urlInput.focus(); return; }
      if (v === '__local') return;
      this.openFolder(v);
    });
    const submit = () => { const v = this.urlInput.value.trim(); if (v) this.openFolder(v); };
    go.addEventListener('click', submit);
    this.urlInput.addEventListener('keydown', (ev) => { if (ev.key === 'Enter') submit(); });
    this.fileInput.addEventListener('change', () => {
      const files = Array.from(this.fileInput.files ?? []);
      this.fileInput.value = '';
      void this.openFiles(files);
    });
    if (current.problems.length) this.say(current.problems.join('; '), true);
  }

  private option(value: string, text: string): void {
    const o = this.select.ownerDocument.createElement('option');
    o.value = value;
    o.textContent = text;
    this.select.append(o);
  }

  say(text: string, error = false): void {
    this.lastMessage = text;
    this.lastError = error;
    this.msg.textContent = text;
    this.msg.classList.toggle('error', error);
  }

  /** Reopen the page on a folder (id or relative URL), carrying the timeline in the hash. */
  openFolder(param: string): void {
    const r = resolveModel(param);
    if (r.problem) { this.say(r.problem.replace(/; opened the default model instead$/, ''), true); return; }
    const u = new URL(withModelParam(this.win.location.href, r.folder.id === DEFAULT_MODEL ? null : r.folder.id));
    u.hash = this.host.shareFragment();
    this.host.navigate(u.toString());
  }

  async openFiles(files: File[]): Promise<void> {
    let pick: LocalPick;
    try {
      pick = await checkLocalPick(files);
    } catch (e) {
      this.say(`Could not open the local model: ${(e as Error).message}. The current model keeps running.`, true);
      return;
    }
    const old = this.local;
    this.local = pick;
    if (!this.select.querySelector('option[value="__local"]')) this.option('__local', 'Local files');
    this.select.value = '__local';
    this.say(`Local model ${show(pick.manifest.id)} (${pick.names.map((n) => show(n)).join(', ')}): read in this browser, not uploaded. Links cannot carry local files.`);
    this.host.openLocal(pick);
    if (old) for (const u of old.urls) URL.revokeObjectURL(u);
  }
}
