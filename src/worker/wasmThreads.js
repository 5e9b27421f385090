/**
 * The app's WASM thread count for onnxruntime-web: one unless the page is cross-origin isolated and the
 * machine has cores to spare. On a 2-core machine a second thread made one MACVAE step 4-17x slower
 * (reports/bench.md: 14.7 ms on one thread vs 249.5 ms on two, Chromium, under load), so half the
 * cores, at most 4, and 1 on <= 2 cores.
 *
 * Plain JavaScript (typed by wasmThreads.d.ts) so that the bench page (bench/page/bench.mjs, served
 * as it is) times the app's default with this very rule.
 *
 * @param {boolean} isolated self.crossOriginIsolated
 * @param {number | undefined} cores navigator.hardwareConcurrency (unknown: 2)
 * @returns {number}
 */
export function wasmThreads(isolated, cores) {
  if (!isolated) return 1;
  const n = cores || 2;
  return n <= 2 ? 1 : Math.min(4, Math.floor(n / 2));
}
