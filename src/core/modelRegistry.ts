/**
 * Which model folders the page can open, and how `?model=<id>` (or a share link's model id)
 * resolves to one. A folder holds manifest.json plus the files it names (docs/contracts.md).
 *
 * - `default`: the bundled models in public/models/.
 * - `official`: a converted official MultiAct folder at public/models/official/
 *   (`python -m export official convert --out public/models/official`; docs/official.md).
 * - any same-origin relative folder URL, e.g. `?model=my-models/multiact/`.
 * - a local folder the user picks in the browser (files never leave the machine): `localSource`.
 *
 * Headless: no DOM; object URLs are made by the caller and passed in.
 */
import { show } from './manifest';

export interface ModelFolder {
  /** What `?model=` says for this folder. */
  id: string;
  title: string;
  /** Folder URL relative to the page, ending in '/'. */
  url: string;
  /** Manifest ids known to live in this folder (share links carry the manifest id). */
  manifestIds: string[];
}

/** Where the files of an opened model come from: a folder URL or the user's picked files. */
export interface ModelSource {
  /** The `?model=` value that reopens it, or null for local files (they cannot be linked). */
  param: string | null;
  /** Short human description (folder URL or "local files"). */
  describe: string;
  /** URL of a file of the bundle (manifest.json, macvae.onnx, ...), absolute. */
  resolve(file: string): string;
  /** The user's picked files (nothing of theirs is kept, generated steps included: core/stepStore). */
  local?: boolean;
}

export const DEFAULT_MODEL = 'default';

export const KNOWN_MODELS: readonly ModelFolder[] = [
  { id: DEFAULT_MODEL, title: 'Bundled model (models/)', url: 'models/', manifestIds: [] },
  { id: 'official', title: 'Official MultiAct, converted (models/official/)', url: 'models/official/', manifestIds: ['multiact-official'] },
];

const ID_RE = /^[A-Za-z0-9._-]{1,64}$/;

/**
 * Problem with a user-given folder URL, or null when it is a safe same-origin relative folder:
 * no scheme, no leading '/' or '\\', no '..' segment, no query or fragment, printable ASCII.
 */
export function folderUrlProblem(url: string): string | null {
  if (url.length === 0 || url.length > 200) return `model folder ${show(url)} must be 1..200 characters`;
  if (!/^[\x21-\x7e]+$/.test(url)) return `model folder ${show(url)} has spaces or non-ASCII characters`;
  if (/^[a-z][a-z0-9+.-]*:/i.test(url)) return `model folder ${show(url)} must be a relative path on this site (no scheme)`;
  if (url.startsWith('/') || url.startsWith('\\') || url.includes('\\')) return `model folder ${show(url)} must be relative (no leading / or backslashes)`;
  if (url.split('/').some((s) => s === '..')) return `model folder ${show(url)} must not contain ".."`;
  if (/[?#]/.test(url)) return `model folder ${show(url)} must not have a query or fragment`;
  return null;
}

export interface Resolved {
  folder: ModelFolder;
  /** Set when the request could not be honoured and the default was chosen instead. */
  problem: string | null;
}

function folderFor(known: readonly ModelFolder[], id: string): ModelFolder {
  const f = known.find((k) => k.id === id);
  if (!f) throw new Error(`modelRegistry: no folder with id ${show(id)}`);
  return f;
}

/**
 * Resolves a `?model=` value: a known id, a manifest id of a known folder, or a relative folder
 * URL (anything containing '/'). Unknown or unsafe values give the default folder and a problem.
 */
export function resolveModel(param: string | null | undefined, known: readonly ModelFolder[] = KNOWN_MODELS): Resolved {
  const def = folderFor(known, DEFAULT_MODEL);
  if (param === null || param === undefined || param === '') return { folder: def, problem: null };
  const byId = known.find((k) => k.id === param) ?? known.find((k) => k.manifestIds.includes(param));
  if (byId) return { folder: byId, problem: null };
  if (param.includes('/')) {
    const p = folderUrlProblem(param);
    if (p) return { folder: def, problem: `${p}; opened the default model instead` };
    const url = param.endsWith('/') ? param : `${param}/`;
    const same = known.find((k) => k.url === url);
    if (same) return { folder: same, problem: null };
    return { folder: { id: param, title: `Model folder ${url}`, url, manifestIds: [] }, problem: null };
  }
  const names = known.map((k) => k.id).join(', ');
  const why = ID_RE.test(param) ? `unknown model ${show(param)}` : `model ${show(param)} is not a model id or folder`;
  return { folder: def, problem: `${why} (known: ${names}, or a folder such as models/official/); opened the default model instead` };
}

/**
 * The folder a share link's model id asks for when the URL names none: a known folder holding
 * that manifest id, else null (the page then opens the default and reconciles the link).
 */
export function folderForManifestId(manifestId: string | undefined, known: readonly ModelFolder[] = KNOWN_MODELS): ModelFolder | null {
  if (!manifestId) return null;
  return known.find((k) => k.manifestIds.includes(manifestId)) ?? null;
}

/** A folder as a source of files (absolute URLs against `pageUrl`). */
export function folderSource(folder: ModelFolder, pageUrl: string): ModelSource {
  const base = new URL(folder.url, pageUrl);
  return {
    param: folder.id === DEFAULT_MODEL ? null : folder.id,
    describe: folder.url,
    resolve: (file) => new URL(file, base).href,
  };
}

/**
 * The user's picked files as a source. `files` maps a file's name (as the manifest names it) to a
 * URL the page can fetch (an object URL). Folder pickers give relative paths "folder/name": only
 * the name after the last '/' counts. Throws when manifest.json is missing or a name is doubled.
 */
export function localSource(files: ReadonlyMap<string, string>): ModelSource {
  const byName = new Map<string, string>();
  for (const [path, url] of files) {
    const name = path.slice(path.lastIndexOf('/') + 1);
    if (byName.has(name)) throw new Error(`modelRegistry: two picked files are named ${show(name)}; pick one model folder at a time`);
    byName.set(name, url);
  }
  if (!byName.has('manifest.json')) {
    const got = [...byName.keys()].slice(0, 6).map((n) => show(n)).join(', ') || 'none';
    throw new Error(`modelRegistry: the picked files have no manifest.json (got ${got}); pick the model folder, or its manifest.json and macvae.onnx together`);
  }
  return {
    param: null,
    local: true,
    describe: `local files (${[...byName.keys()].map((n) => show(n)).join(', ')})`,
    resolve: (file) => {
      const u = byName.get(file.slice(file.lastIndexOf('/') + 1));
      if (!u) throw new Error(`modelRegistry: the manifest names ${show(file)}, which is not among the picked files; pick it too`);
      return u;
    },
  };
}

/** Files a manifest needs that a local pick lacks (so the page can say so before loading). */
export function missingFiles(needed: readonly string[], picked: Iterable<string>): string[] {
  const names = new Set([...picked].map((p) => p.slice(p.lastIndexOf('/') + 1)));
  return needed.filter((f) => !names.has(f.slice(f.lastIndexOf('/') + 1)));
}

/** The page URL with `?model=` set to `param` (removed for the default), hash kept. */
export function withModelParam(pageUrl: string, param: string | null): string {
  const u = new URL(pageUrl);
  if (param === null || param === DEFAULT_MODEL) u.searchParams.delete('model');
  else u.searchParams.set('model', param);
  return u.toString();
}
