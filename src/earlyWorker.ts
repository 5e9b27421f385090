/**
 * The generator worker, created when this module is first evaluated: by boot.ts, before the page's
 * own code downloads. main.ts imports the same instance.
 *
 * A visit of a link whose steps were all stored on an earlier one (core/storedLinks; not with
 * `?stored=0`) needs no model for its first motion: its worker is named DEFERRED_WORKER_NAME and
 * starts its WASM runtime only when the page asks it to load (App: once that motion is on screen, or
 * when a step misses the store). On a 2-core machine the runtime's compile had taken the CPU that
 * the page's first draw needed.
 */
import { pageStorage } from './app/pageStorage';
import { linkStored } from './core/storedLinks';
import { DEFERRED_WORKER_NAME } from './worker/protocol';

performance.mark('boot:worker');

/** Whether the early worker waits for the page before starting its runtime. */
export const earlyWorkerDeferred = new URLSearchParams(location.search).get('stored') !== '0' && linkStored(pageStorage(), location.hash);

export const earlyWorker = new Worker(new URL('./worker/generator.worker.ts', import.meta.url),
  { type: 'module', name: earlyWorkerDeferred ? DEFERRED_WORKER_NAME : 'multiact-generator' });
