/**
 * One model step's inputs and its timing loop, shared by the Node bench and the browser page
 * (no Node APIs). The step is the app's: MACVAE with the first label's default transition/action
 * lengths, prev_len = min(action length, W - t - c); ACTOR with that action length (as
 * export/onnx/step.py). Batch items are identical but for the noise.
 */

export function stepLengths(manifest) {
  const lab = manifest.labels[0];
  const d = manifest.default_lengths[lab];
  const W = manifest.window ?? 120;
  const t = d.transition, c = d.action;
  return { trans_len: t, curr_len: c, prev_len: Math.max(4, Math.min(c, W - t - c)), actor_len: c };
}

function entry(manifest, kind) {
  const e = manifest.models.find((m) => m.kind === kind);
  if (!e) throw new Error(`bench: the manifest has no ${kind} model`);
  return e;
}

/** Seeded standard normals (mulberry32 + Box-Muller): timing inputs, not a contract. */
function normals(n, seed) {
  let s = seed >>> 0;
  const u = () => { s = (s + 0x6d2b79f5) >>> 0; let t = s; t = Math.imul(t ^ (t >>> 15), t | 1); t ^= t + Math.imul(t ^ (t >>> 7), t | 61); return (((t ^ (t >>> 14)) >>> 0) + 0.5) / 4294967296; };
  const out = new Float32Array(n);
  for (let i = 0; i < n; i++) out[i] = Math.sqrt(-2 * Math.log(u())) * Math.cos(2 * Math.PI * u());
  return out;
}

/** "prev/trans/curr" of a step, e.g. "17/9/17" (the label bench rows carry). */
export function stepName(L) {
  return `${L.prev_len}/${L.trans_len}/${L.curr_len}`;
}

/**
 * Feeds {name: ort.Tensor} for one step of `kind` at `batch`; `lengths` ({prev_len, trans_len,
 * curr_len}) replaces the app's step (stepLengths) where given.
 */
export function stepFeeds(ort, manifest, kind, batch, seed = 1, lengths = null) {
  const e = entry(manifest, kind);
  const D = e.latent, W = manifest.window ?? 120, F = 315;
  const L = { ...stepLengths(manifest), ...(lengths ?? {}) };
  const i64 = (v) => new ort.Tensor('int64', BigInt64Array.from({ length: batch }, () => BigInt(v)), [batch]);
  if (kind === 'actor') {
    return { action: i64(0), style: i64(0), length: i64(L.actor_len), z: new ort.Tensor('float32', normals(batch * D, seed), [batch, D]) };
  }
  const prev = new Float32Array(batch * W * F);
  const noise = normals(L.prev_len * F, seed + 1);
  for (let b = 0; b < batch; b++) {
    for (let f = 0; f < L.prev_len; f++) {
      for (let k = 0; k < F; k++) prev[(b * W + f) * F + k] = manifest.neutral_pose[k] + 0.01 * noise[f * F + k];
    }
  }
  return {
    prev: new ort.Tensor('float32', prev, [batch, W, F]), prev_len: i64(L.prev_len), trans_len: i64(L.trans_len),
    curr_len: i64(L.curr_len), action: i64(0), style: i64(0),
    z_p: new ort.Tensor('float32', normals(batch * D, seed + 2), [batch, D]),
    z_c: new ort.Tensor('float32', normals(batch * D, seed + 3), [batch, D]),
  };
}

/** median/min/max (ms) of `reps` runs after `warmup` runs. */
export async function timeRuns(session, feeds, { warmup = 3, reps = 20, now = () => performance.now() } = {}) {
  for (let i = 0; i < warmup; i++) await session.run(feeds);
  const ts = [];
  for (let i = 0; i < reps; i++) {
    const t0 = now();
    await session.run(feeds);
    ts.push(now() - t0);
  }
  ts.sort((a, b) => a - b);
  const med = ts.length % 2 ? ts[ts.length >> 1] : (ts[ts.length / 2 - 1] + ts[ts.length / 2]) / 2;
  return { median_ms: med, min_ms: ts[0], max_ms: ts[ts.length - 1], reps };
}

/**
 * Interleaved timing of several sessions: warm-up each, then `reps` rounds that run every item once
 * (so a change in machine load hits all items alike). items: [{session, feeds}] -> stats per item.
 */
export async function timeInterleaved(items, { warmup = 3, reps = 20, now = () => performance.now() } = {}) {
  for (const it of items) for (let i = 0; i < warmup; i++) await it.session.run(it.feeds);
  const ts = items.map(() => []);
  for (let r = 0; r < reps; r++) {
    for (let k = 0; k < items.length; k++) {
      const t0 = now();
      await items[k].session.run(items[k].feeds);
      ts[k].push(now() - t0);
    }
  }
  return ts.map((t) => {
    t.sort((a, b) => a - b);
    const med = t.length % 2 ? t[t.length >> 1] : (t[t.length / 2 - 1] + t[t.length / 2]) / 2;
    return { median_ms: med, min_ms: t[0], max_ms: t[t.length - 1], reps };
  });
}
