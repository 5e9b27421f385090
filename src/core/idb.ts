/**
 * The IndexedDB plumbing the page's stores share (core/bodyStore, core/stepStore): a request, a
 * transaction's end and a database's opening as promises whose errors name the store (`who`) and
 * what it was doing.
 */

/** The result of `r`; rejects with "<who>: could not <what>: ...". */
export function idbRequest<T>(r: IDBRequest<T>, who: string, what: string): Promise<T> {
  return new Promise((resolve, reject) => {
    r.onsuccess = () => resolve(r.result);
    r.onerror = () => reject(new Error(`${who}: could not ${what}: ${r.error?.message ?? 'unknown IndexedDB error'}`));
  });
}

/** Settles when `tx` completes; rejects on its error or abort. */
export function idbDone(tx: IDBTransaction, who: string, what: string): Promise<void> {
  return new Promise((resolve, reject) => {
    tx.oncomplete = () => resolve();
    tx.onerror = () => reject(new Error(`${who}: could not ${what}: ${tx.error?.message ?? 'unknown IndexedDB error'}`));
    tx.onabort = () => reject(new Error(`${who}: could not ${what}: ${tx.error?.message ?? 'the transaction was aborted (quota?)'}`));
  });
}

/**
 * Opens database `name` (version 1), running `upgrade` on a first open. `blocked` is the message
 * when another tab holds an older version open.
 */
export function idbOpen(idb: IDBFactory, name: string, upgrade: (db: IDBDatabase) => void, who: string, blocked: string): Promise<IDBDatabase> {
  const r = idb.open(name, 1);
  r.onupgradeneeded = () => upgrade(r.result);
  return new Promise<IDBDatabase>((resolve, reject) => {
    r.onsuccess = () => resolve(r.result);
    r.onerror = () => reject(new Error(`${who}: could not open IndexedDB: ${r.error?.message ?? 'unknown error'}`));
    r.onblocked = () => reject(new Error(`${who}: ${blocked}`));
  });
}
