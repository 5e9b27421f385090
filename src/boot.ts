/**
 * The page's entry point: starts the generator worker (earlyWorker.ts), then loads the page's own
 * code (main.ts, 0.7 MB with three.js) as a separate chunk, so that the worker, which starts
 * onnxruntime's WebAssembly runtime, does not wait for that download and its parse. The page's
 * debug hook `window.__multiact` appears when main.ts has run (after the load event). A failure
 * to load main.ts is said on the page, not only in the console. In a build, the service worker that
 * makes the page work offline is registered (serviceWorker.ts; not in the dev server).
 */
import './earlyWorker';
import { browserEnv, registerServiceWorker } from './serviceWorker';

import('./main').catch((err: unknown) => {
  const status = document.getElementById('gen-status');
  if (status) {
    status.textContent = `The page's code did not load (${err instanceof Error ? err.message : String(err)}). Reload to try again.`;
    status.classList.add('error');
  }
  throw err;
});

if (!import.meta.env.DEV) void registerServiceWorker(browserEnv());
