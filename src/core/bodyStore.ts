/**
 * Keeping the user's SMPL-H npz on this device, only when they opt in ("keep on this device"):
 * one record in IndexedDB (database `multiact-web`, store `body`, key `smplh`) holding the file's
 * name and bytes. Nothing is uploaded; `forget()` deletes it. The SMPL-H model is MPI-licensed:
 * it is the user's file, stored in their browser profile only.
 *
 * Headless: takes an `IDBFactory` (the browser's `indexedDB`); every failure is a rejected
 * promise with a message naming what went wrong (private mode, quota, blocked upgrade).
 */
import { idbDone, idbOpen, idbRequest } from './idb';

export interface StoredBody {
  name: string;
  bytes: Uint8Array;
  /** ms since the epoch. */
  savedAt: number;
}

const DB = 'multiact-web';
const STORE = 'body';
const KEY = 'smplh';
const W = 'bodyStore';

export class BodyStore {
  private db: Promise<IDBDatabase> | null = null;

  constructor(private idb: IDBFactory | null = (globalThis as { indexedDB?: IDBFactory }).indexedDB ?? null) {}

  get available(): boolean {
    return this.idb !== null;
  }

  private open(): Promise<IDBDatabase> {
    if (!this.idb) return Promise.reject(new Error(`${W}: this browser gives no IndexedDB (private mode?); the body cannot be kept`));
    if (!this.db) {
      const upgrade = (db: IDBDatabase) => { if (!db.objectStoreNames.contains(STORE)) db.createObjectStore(STORE); };
      this.db = idbOpen(this.idb, DB, upgrade, W, 'IndexedDB is blocked by another tab of this page; close it and retry');
      this.db.catch(() => { this.db = null; });
    }
    return this.db;
  }

  /** Stores the file (replacing any kept one). */
  async save(name: string, bytes: Uint8Array): Promise<void> {
    const db = await this.open();
    const tx = db.transaction(STORE, 'readwrite');
    const copy = new Uint8Array(bytes); // own buffer: the caller's may be transferred or reused
    tx.objectStore(STORE).put({ name, bytes: copy, savedAt: Date.now() }, KEY);
    await idbDone(tx, W, 'keep the body file');
  }

  /** The kept file, or null when none was kept. */
  async load(): Promise<StoredBody | null> {
    const db = await this.open();
    const tx = db.transaction(STORE, 'readonly');
    const v = await idbRequest(tx.objectStore(STORE).get(KEY), W, 'read the kept body file') as unknown;
    if (v === undefined || v === null) return null;
    const o = v as { name?: unknown; bytes?: unknown; savedAt?: unknown };
    if (typeof o.name !== 'string' || !(o.bytes instanceof Uint8Array) || typeof o.savedAt !== 'number') {
      throw new Error(`${W}: the kept body record is not {name, bytes, savedAt}; forget it and load the file again`);
    }
    return { name: o.name, bytes: o.bytes, savedAt: o.savedAt };
  }

  /** Deletes the kept file (no error when none was kept). */
  async forget(): Promise<void> {
    const db = await this.open();
    const tx = db.transaction(STORE, 'readwrite');
    tx.objectStore(STORE).delete(KEY);
    await idbDone(tx, W, 'forget the kept body file');
  }
}
