/**
 * Share links whose every step the step store holds (core/stepStore): a later visit of one shows
 * stored steps and needs no model at first, so the page starts the generator's WASM runtime only
 * after its first motion is on screen (earlyWorker.ts, App). A hint, never the truth: a store that
 * has lost a record since only makes that visit start its runtime a little later.
 *
 * Kept in localStorage (read synchronously by the boot script, before IndexedDB could answer) as a
 * JSON array of FNV-1a hashes of the link's fragment, newest first, at most STORED_LINKS_LIMIT.
 * Headless: takes a Storage-like object; a missing or failing storage is "not stored".
 */
export const STORED_LINKS_KEY = 'multiact-web-stored-links';
export const STORED_LINKS_LIMIT = 64;

type Store = Pick<Storage, 'getItem' | 'setItem'>;

/** FNV-1a (32-bit) of a link fragment, as 8 hex digits. */
export function linkDigest(hash: string): string {
  let h = 0x811c9dc5;
  for (let i = 0; i < hash.length; i++) h = Math.imul(h ^ hash.charCodeAt(i), 0x01000193) >>> 0;
  return h.toString(16).padStart(8, '0');
}

function read(storage: Store): string[] {
  const raw = storage.getItem(STORED_LINKS_KEY);
  if (!raw) return [];
  try {
    const v: unknown = JSON.parse(raw);
    return Array.isArray(v) ? v.filter((x): x is string => typeof x === 'string') : [];
  } catch {
    return []; // not ours, or damaged: start again
  }
}

/** Whether every step of the link with fragment `hash` (`#v1...`) was stored on an earlier visit. */
export function linkStored(storage: Store | null, hash: string): boolean {
  if (!storage || !hash.startsWith('#v')) return false;
  try { return read(storage).includes(linkDigest(hash)); } catch { return false; }
}

/** Notes that every step of the link `hash` is stored (newest first; the oldest beyond the limit go). */
export function rememberStoredLink(storage: Store | null, hash: string, limit = STORED_LINKS_LIMIT): void {
  if (!Number.isInteger(limit) || limit < 1) throw new RangeError(`storedLinks: limit must be a positive integer, got ${limit}`);
  if (!storage || !hash.startsWith('#v')) return;
  try {
    const d = linkDigest(hash);
    const list = [d, ...read(storage).filter((x) => x !== d)].slice(0, limit);
    storage.setItem(STORED_LINKS_KEY, JSON.stringify(list));
  } catch {
    // full or refused storage: the next visit starts its runtime at once, as without the hint
  }
}

/** Drops every note of a stored link (the user deleted the stored steps). */
export function forgetStoredLinks(storage: Pick<Storage, 'removeItem'> | null): void {
  try { storage?.removeItem(STORED_LINKS_KEY); } catch { /* refused storage: nothing was noted */ }
}
