/**
 * The generator worker, created when this module is first evaluated: by boot.ts, before the page's
 * own code downloads. main.ts imports the same instance.
 */
performance.mark('boot:worker');
export const earlyWorker = new Worker(new URL('./worker/generator.worker.ts', import.meta.url), { type: 'module' });
