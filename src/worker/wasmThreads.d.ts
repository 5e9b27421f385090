/** The app's WASM thread count (wasmThreads.js): 1 unless isolated, then half the cores, at most 4, 1 on <= 2 cores. */
export function wasmThreads(isolated: boolean, cores: number | undefined): number;
