/**
 * WASM SIMD128 f32x4 multiply-add peak: a module built byte by byte here (no toolchain), one
 * exported function run(iterations) that updates K independent f32x4 accumulators per iteration
 * (acc = acc * a + b: one f32x4.mul + one f32x4.add = 8 FLOPs each), so the dependency chains hide
 * the instruction latency and the loop measures the SIMD throughput of one thread.
 * `fma: true` uses relaxed-simd f32x4.relaxed_madd instead (one instruction, where supported).
 * Works in Node and in browsers (no Node APIs).
 */

const ACC = 12;       // independent accumulators
const UNROLL = 4;     // iterations per loop trip

function leb(n) {
  const out = [];
  do {
    let b = n & 0x7f;
    n >>>= 7;
    if (n) b |= 0x80;
    out.push(b);
  } while (n);
  return out;
}

function f32x4Const(x) {
  const b = new Uint8Array(16);
  const v = new DataView(b.buffer);
  for (let i = 0; i < 4; i++) v.setFloat32(4 * i, x, true);
  return [0xfd, ...leb(12), ...b];
}

function section(id, bytes) {
  return [id, ...leb(bytes.length), ...bytes];
}

/** The module bytes. */
export function peakModule({ fma = false } = {}) {
  const SIMD = 0xfd;
  const F32X4_ADD = [SIMD, ...leb(228)], F32X4_MUL = [SIMD, ...leb(230)];
  const RELAXED_MADD = [SIMD, ...leb(261)];
  const a = ACC + 1, b = ACC + 2; // locals: 0 = iterations (param), 1..ACC accumulators, a, b
  const body = [];
  body.push(...f32x4Const(0.9999999), 0x21, a, ...f32x4Const(1e-7), 0x21, b);
  for (let j = 1; j <= ACC; j++) body.push(...f32x4Const(1 + j * 1e-3), 0x21, j);
  body.push(0x02, 0x40, 0x03, 0x40); // block, loop
  body.push(0x20, 0, 0x45, 0x0d, 1); // if (iterations == 0) break
  for (let u = 0; u < UNROLL; u++) {
    for (let j = 1; j <= ACC; j++) {
      if (fma) body.push(0x20, j, 0x20, a, 0x20, b, ...RELAXED_MADD, 0x21, j);
      else body.push(0x20, j, 0x20, a, ...F32X4_MUL, 0x20, b, ...F32X4_ADD, 0x21, j);
    }
  }
  body.push(0x20, 0, 0x41, 1, 0x6b, 0x21, 0, 0x0c, 0); // iterations -= 1; continue
  body.push(0x0b, 0x0b); // end loop, end block
  body.push(0x20, 1);
  for (let j = 2; j <= ACC; j++) body.push(0x20, j, ...F32X4_ADD);
  body.push(SIMD, ...leb(31), 0); // f32x4.extract_lane 0
  body.push(0x0b);
  const locals = [1, ...leb(ACC + 2), 0x7b];
  const func = [...locals, ...body];
  const code = [1, ...leb(func.length), ...func];
  const name = [...new TextEncoder().encode('run')];
  return new Uint8Array([
    0x00, 0x61, 0x73, 0x6d, 0x01, 0x00, 0x00, 0x00,
    ...section(1, [1, 0x60, 1, 0x7f, 1, 0x7d]),
    ...section(3, [1, 0]),
    ...section(7, [1, name.length, ...name, 0x00, 0]),
    ...section(10, code),
  ]);
}

/** FLOPs per loop trip of run(). */
export const FLOPS_PER_TRIP = ACC * UNROLL * 8;

/**
 * Measures GFLOP/s: `reps` timed calls of ~`targetMs` each after a warm-up.
 * Returns { best_gflops, median_gflops, reps, fma } or { error } where the engine refuses the module.
 */
export async function measurePeak({ fma = false, reps = 7, targetMs = 60, now = () => performance.now() } = {}) {
  let inst;
  try {
    inst = (await WebAssembly.instantiate(peakModule({ fma }))).instance;
  } catch (e) {
    return { fma, error: String(e?.message ?? e) };
  }
  const run = inst.exports.run;
  let trips = 1 << 14;
  for (;;) { // calibrate
    const t0 = now();
    run(trips);
    const dt = now() - t0;
    if (dt > targetMs / 4 || trips > 1 << 30) { trips = Math.max(1, Math.round(trips * targetMs / Math.max(dt, 1e-3))); break; }
    trips *= 4;
  }
  const rates = [];
  let sink = 0;
  for (let i = 0; i < reps; i++) {
    const t0 = now();
    sink += run(trips);
    const dt = (now() - t0) / 1e3;
    rates.push((trips * FLOPS_PER_TRIP) / dt / 1e9);
  }
  rates.sort((x, y) => x - y);
  return { fma, best_gflops: rates[rates.length - 1], median_gflops: rates[rates.length >> 1], reps, finite: Number.isFinite(sink) };
}
