/**
 * Generated steps kept across visits: IndexedDB (database `multiact-web-steps`, store `steps`), so
 * a returning visitor (a reload, a share link opened again, the embed on a page seen before) sees
 * the motion without waiting for the runtime and the model. A record is one StepResult under
 * `scope|key`: the scope names the bundle by its models' sha256 (`bundleScope`), the key is the
 * loop's prefix key (the model id and every step's spec up to this one), so a new bundle or any
 * upstream edit misses. The loop checks a record against its step before using it
 * (multiact.storedStepProblem). At most `limit` records: the oldest written go first.
 *
 * Headless: takes an `IDBFactory` (the browser's `indexedDB`); every failure is a rejected promise
 * naming what went wrong, which the loop treats as a miss.
 */
import { idbDone, idbOpen, idbRequest } from './idb';
import type { Manifest } from './manifest';
import type { StepResult, StepStore } from './multiact';

const DB = 'multiact-web-steps';
const STORE = 'steps';
const BY_TIME = 'at';
const W = 'stepStore';
/** Records kept (a step is ~25-150 KB: 30-120 frames of 315 floats). */
export const STEP_STORE_LIMIT = 256;

interface StepRecord { id: string; at: number; result: StepResult }

/** The bundle a stored step belongs to: its id and its models' content hashes. */
export function bundleScope(m: Manifest): string {
  return `${m.id}:${m.models.map((e) => `${e.kind}=${e.sha256}`).sort().join(',')}`;
}

export class IdbStepStore implements StepStore {
  private db: Promise<IDBDatabase> | null = null;

  constructor(private readonly scope: string, private readonly limit = STEP_STORE_LIMIT,
    private readonly idb: IDBFactory | null = (globalThis as { indexedDB?: IDBFactory }).indexedDB ?? null) {
    if (!Number.isInteger(limit) || limit < 1) throw new RangeError(`${W}: limit must be a positive integer, got ${limit}`);
  }

  /** Opens the database now (the first get then waits on nothing else). */
  warm(): void { this.open().catch(() => {}); }

  private open(): Promise<IDBDatabase> {
    if (!this.idb) return Promise.reject(new Error(`${W}: this browser gives no IndexedDB (private mode?)`));
    if (!this.db) {
      const upgrade = (db: IDBDatabase) => {
        if (!db.objectStoreNames.contains(STORE)) db.createObjectStore(STORE, { keyPath: 'id' }).createIndex(BY_TIME, 'at');
      };
      this.db = idbOpen(this.idb, DB, upgrade, W, 'IndexedDB is blocked by another tab of this page');
      this.db.catch(() => { this.db = null; });
    }
    return this.db;
  }

  async get(key: string): Promise<StepResult | undefined> {
    const db = await this.open();
    const rec = await idbRequest(db.transaction(STORE, 'readonly').objectStore(STORE).get(`${this.scope}|${key}`), W, `read step ${key}`) as StepRecord | undefined;
    return rec?.result;
  }

  async put(result: StepResult): Promise<void> {
    const db = await this.open();
    const tx = db.transaction(STORE, 'readwrite');
    const st = tx.objectStore(STORE);
    const { stored: _, ...plain } = result;
    st.put({ id: `${this.scope}|${result.key}`, at: Date.now(), result: plain } satisfies StepRecord);
    // over the limit: delete the oldest written
    const count = await idbRequest(st.count(), W, 'count the stored steps');
    let extra = count - this.limit;
    if (extra > 0) {
      const cur = st.index(BY_TIME).openKeyCursor();
      await new Promise<void>((resolve, reject) => {
        cur.onsuccess = () => {
          const c = cur.result;
          if (!c || extra <= 0) { resolve(); return; }
          st.delete(c.primaryKey);
          extra--;
          c.continue();
        };
        cur.onerror = () => reject(new Error(`${W}: could not trim the stored steps: ${cur.error?.message ?? 'unknown error'}`));
      });
    }
    await idbDone(tx, W, `store step ${result.key}`);
  }

  /** Deletes every stored step (of every bundle). */
  async clear(): Promise<void> {
    const db = await this.open();
    const tx = db.transaction(STORE, 'readwrite');
    tx.objectStore(STORE).clear();
    await idbDone(tx, W, 'clear the stored steps');
  }
}
