/**
 * The model bundle manifest (public/models/manifest.json, docs/contracts.md): parse and validate.
 *
 * `parseManifest` never trusts the file: every field is checked, and a bad file gives a
 * `ManifestError` that lists each problem with the path of the field at fault. Labels and styles
 * always come from here, never from code.
 */

export interface TensorSpec {
  name: string;
  dtype: string;
  shape: (number | string)[];
}

export interface ModelEntry {
  kind: 'actor' | 'macvae';
  file: string;
  sha256: string;
  bytes: number;
  latent: number;
  config: Record<string, unknown>;
  inputs: TensorSpec[];
  outputs: TensorSpec[];
}

export interface PairSeen {
  prev: string;
  next: string;
  count: number;
  /** Training windows with real motion at this boundary (manifests without the field: count). */
  real: number;
  /** Synthesized transitions (pose-matched splices) among them (manifests without the field: 0). */
  synthetic: number;
}

export interface Manifest {
  format: 'multiact-manifest';
  version: 1;
  id: string;
  fps: number;
  window: number;
  labels: string[];
  styles: string[];
  defaultLengths: Record<string, { transition: number; action: number }>;
  pairsSeen: PairSeen[];
  neutralPose: Float32Array;
  trainedOn: string;
  license: string;
  attribution: string;
  /** The body asset of the bundle; null where the user brings SMPL-H (a converted official folder). */
  body: { file: string; sha256: string; bytes: number; license: string } | null;
  models: ModelEntry[];
}

export class ManifestError extends Error {
  readonly problems: string[];
  constructor(problems: string[]) {
    super(`manifest: ${problems.length} problem(s): ${problems.slice(0, 8).join('; ')}${problems.length > 8 ? '; ...' : ''}`);
    this.name = 'ManifestError';
    this.problems = problems;
  }
}

const FRAME_DIM = 315;
const MACVAE_INPUTS = ['prev', 'prev_len', 'trans_len', 'curr_len', 'action', 'style', 'z_p', 'z_c'];
const ACTOR_INPUTS = ['action', 'style', 'length', 'z'];

type Obj = Record<string, unknown>;

function isObj(v: unknown): v is Obj {
  return typeof v === 'object' && v !== null && !Array.isArray(v);
}

/** Short printable form of a foreign value for a message (no markup characters). */
export function show(v: unknown, max = 40): string {
  let s: string;
  try {
    s = typeof v === 'string' ? JSON.stringify(v) : String(JSON.stringify(v) ?? String(v));
  } catch {
    s = Object.prototype.toString.call(v);
  }
  s = s.replace(/[<>&]/g, '?');
  return s.length > max ? `${s.slice(0, max)}...` : s;
}

class Checker {
  problems: string[] = [];
  fail(path: string, what: string, v: unknown): void {
    this.problems.push(`${path} ${what} (got ${show(v)})`);
  }
  str(o: Obj, key: string, path: string, allowEmpty = false): string {
    const v = o[key];
    if (typeof v !== 'string' || (!allowEmpty && v.length === 0)) {
      this.fail(`${path}.${key}`, 'must be a non-empty string', v);
      return '';
    }
    return v;
  }
  int(o: Obj, key: string, path: string, min: number, max: number): number {
    const v = o[key];
    if (typeof v !== 'number' || !Number.isInteger(v) || v < min || v > max) {
      this.fail(`${path}.${key}`, `must be an integer in [${min}, ${max}]`, v);
      return min;
    }
    return v;
  }
  strList(o: Obj, key: string, path: string, allowEmpty: boolean): string[] {
    const v = o[key];
    if (!Array.isArray(v) || (!allowEmpty && v.length === 0)) {
      this.fail(`${path}.${key}`, allowEmpty ? 'must be a list' : 'must be a non-empty list', v);
      return [];
    }
    const out: string[] = [];
    const seen = new Set<string>();
    v.forEach((x, i) => {
      if (typeof x !== 'string' || x.length === 0 || x.length > 64) {
        this.fail(`${path}.${key}[${i}]`, 'must be a string of 1..64 characters', x);
      } else if (seen.has(x)) {
        this.fail(`${path}.${key}[${i}]`, 'is a duplicate', x);
      } else {
        seen.add(x);
        out.push(x);
      }
    });
    return out;
  }
}

function tensorSpecs(c: Checker, v: unknown, path: string): TensorSpec[] {
  if (!Array.isArray(v)) {
    c.fail(path, 'must be a list of {name, dtype, shape}', v);
    return [];
  }
  const out: TensorSpec[] = [];
  v.forEach((t, i) => {
    const p = `${path}[${i}]`;
    if (!isObj(t)) { c.fail(p, 'must be an object', t); return; }
    const name = c.str(t, 'name', p);
    const dtype = c.str(t, 'dtype', p);
    const shape = t.shape;
    if (!Array.isArray(shape) || !shape.every((d) => (typeof d === 'number' && Number.isInteger(d)) || typeof d === 'string')) {
      c.fail(`${p}.shape`, 'must be a list of integers or dimension names', shape);
      return;
    }
    out.push({ name, dtype, shape: shape as (number | string)[] });
  });
  return out;
}

function modelEntry(c: Checker, m: unknown, path: string, window: number): ModelEntry | null {
  if (!isObj(m)) { c.fail(path, 'must be an object', m); return null; }
  const kind = m.kind;
  if (kind !== 'actor' && kind !== 'macvae') {
    c.fail(`${path}.kind`, 'must be "actor" or "macvae"', kind);
    return null;
  }
  const file = c.str(m, 'file', path);
  if (file && (/^[a-z]+:/i.test(file) || file.includes('..') || file.startsWith('/'))) {
    c.fail(`${path}.file`, 'must be a relative path inside the bundle', file);
  }
  const sha256 = c.str(m, 'sha256', path);
  if (sha256 && !/^[0-9a-f]{64}$/.test(sha256)) c.fail(`${path}.sha256`, 'must be 64 lowercase hex digits', sha256);
  const bytes = c.int(m, 'bytes', path, 1, 2 ** 31);
  const latent = c.int(m, 'latent', path, 1, 4096);
  const config = isObj(m.config) ? m.config : {};
  const inputs = tensorSpecs(c, m.inputs, `${path}.inputs`);
  const outputs = tensorSpecs(c, m.outputs, `${path}.outputs`);
  const names = new Set(inputs.map((t) => t.name));
  for (const need of kind === 'macvae' ? MACVAE_INPUTS : ACTOR_INPUTS) {
    if (!names.has(need)) c.fail(`${path}.inputs`, `lacks the input "${need}"`, [...names]);
  }
  if (outputs.length === 0) c.fail(`${path}.outputs`, 'must name at least one output', m.outputs);
  const out = outputs[0];
  if (out && out.shape.length === 3 && out.shape[1] !== window && typeof out.shape[1] === 'number') {
    c.fail(`${path}.outputs[0].shape[1]`, `must be the window ${window}`, out.shape[1]);
  }
  return { kind, file, sha256, bytes, latent, config, inputs, outputs };
}

/** Validates a parsed manifest.json object. Throws `ManifestError` listing every problem. */
export function validateManifest(raw: unknown): Manifest {
  const c = new Checker();
  if (!isObj(raw)) throw new ManifestError([`the file is not a JSON object (got ${show(raw)})`]);
  if (raw.format !== 'multiact-manifest') c.fail('format', 'must be "multiact-manifest"', raw.format);
  if (raw.version !== 1) c.fail('version', 'must be 1 (this page reads version 1)', raw.version);
  const id = c.str(raw, 'id', 'manifest');
  if (id && !/^[A-Za-z0-9._-]{1,64}$/.test(id)) c.fail('manifest.id', 'must be 1..64 of [A-Za-z0-9._-]', id);
  const fps = c.int(raw, 'fps', 'manifest', 20, 20);
  const window = c.int(raw, 'window', 'manifest', 120, 120);
  const labels = c.strList(raw, 'labels', 'manifest', false);
  const styles = raw.styles === undefined ? [] : c.strList(raw, 'styles', 'manifest', true);
  const labelSet = new Set(labels);

  const defaultLengths: Manifest['defaultLengths'] = {};
  const dl = raw.default_lengths;
  if (!isObj(dl)) c.fail('manifest.default_lengths', 'must be an object {label: {transition, action}}', dl);
  for (const label of labels) {
    const e = isObj(dl) ? dl[label] : undefined;
    if (!isObj(e)) {
      c.fail(`manifest.default_lengths[${show(label)}]`, 'is missing', e);
      continue;
    }
    const transition = c.int(e, 'transition', `manifest.default_lengths[${show(label)}]`, 0, window - 8);
    const action = c.int(e, 'action', `manifest.default_lengths[${show(label)}]`, 1, window);
    defaultLengths[label] = { transition, action };
  }

  const pairsSeen: PairSeen[] = [];
  const ps = raw.pairs_seen ?? [];
  if (!Array.isArray(ps)) c.fail('manifest.pairs_seen', 'must be a list', ps);
  else ps.forEach((p, i) => {
    const path = `manifest.pairs_seen[${i}]`;
    if (!isObj(p)) { c.fail(path, 'must be {prev, next, count}', p); return; }
    const prev = c.str(p, 'prev', path);
    const next = c.str(p, 'next', path);
    const count = c.int(p, 'count', path, 0, 2 ** 31);
    const real = p.real === undefined ? count : c.int(p, 'real', path, 0, 2 ** 31);
    const synthetic = p.synthetic === undefined ? 0 : c.int(p, 'synthetic', path, 0, 2 ** 31);
    if (prev && !labelSet.has(prev)) c.fail(`${path}.prev`, 'is not in labels', prev);
    if (next && !labelSet.has(next)) c.fail(`${path}.next`, 'is not in labels', next);
    if (p.real !== undefined && p.synthetic !== undefined && real + synthetic !== count) {
      c.fail(`${path}.count`, `must be real + synthetic (${real} + ${synthetic})`, count);
    }
    pairsSeen.push({ prev, next, count, real, synthetic });
  });

  const np = raw.neutral_pose;
  let neutralPose = new Float32Array(FRAME_DIM);
  if (!Array.isArray(np) || np.length !== FRAME_DIM || !np.every((x) => typeof x === 'number' && Number.isFinite(x))) {
    c.fail('manifest.neutral_pose', `must be ${FRAME_DIM} finite numbers`, Array.isArray(np) ? `list of ${np.length}` : np);
  } else {
    neutralPose = Float32Array.from(np as number[]);
  }

  const trainedOn = typeof raw.trained_on === 'string' ? raw.trained_on : show(raw.trained_on ?? '', 200);
  const license = c.str(raw, 'license', 'manifest');
  const attribution = typeof raw.attribution === 'string' ? raw.attribution : '';

  let body: Manifest['body'] = null;
  if (raw.body === null) body = null; // the user brings the body (docs/official.md)
  else if (!isObj(raw.body)) c.fail('manifest.body', 'must be {file, sha256, bytes, license} or null', raw.body);
  else {
    const b = raw.body;
    body = {
      file: c.str(b, 'file', 'manifest.body'),
      sha256: c.str(b, 'sha256', 'manifest.body'),
      bytes: c.int(b, 'bytes', 'manifest.body', 1, 2 ** 31),
      license: c.str(b, 'license', 'manifest.body'),
    };
  }

  const models: ModelEntry[] = [];
  if (!Array.isArray(raw.models)) c.fail('manifest.models', 'must be a list', raw.models);
  else raw.models.forEach((m, i) => {
    const e = modelEntry(c, m, `manifest.models[${i}]`, window);
    if (e) models.push(e);
  });
  if (!models.some((m) => m.kind === 'macvae')) c.problems.push('manifest.models has no "macvae" model (the page needs one)');
  if (models.filter((m) => m.kind === 'macvae').length > 1 || models.filter((m) => m.kind === 'actor').length > 1) {
    c.problems.push('manifest.models lists more than one model of a kind');
  }

  if (c.problems.length > 0) throw new ManifestError(c.problems);
  return {
    format: 'multiact-manifest', version: 1, id, fps, window, labels, styles, defaultLengths,
    pairsSeen, neutralPose, trainedOn, license, attribution, body, models,
  };
}

/** Parses manifest.json text. Throws `ManifestError` on invalid JSON or content. */
export function parseManifest(text: string): Manifest {
  let raw: unknown;
  try {
    raw = JSON.parse(text);
  } catch (e) {
    throw new ManifestError([`the file is not valid JSON: ${(e as Error).message}`]);
  }
  return validateManifest(raw);
}

/** The model of a kind, or undefined. */
export function modelOf(m: Manifest, kind: 'actor' | 'macvae'): ModelEntry | undefined {
  return m.models.find((e) => e.kind === kind);
}

/** Index of a label (throws on programmer error: labels must be validated before). */
export function labelIndex(m: Manifest, label: string): number {
  const i = m.labels.indexOf(label);
  if (i < 0) throw new Error(`manifest: unknown label ${show(label)} for model ${m.id}`);
  return i;
}

/** Index of a style; 0 when the model has no styles or the style is empty. */
export function styleIndex(m: Manifest, style: string): number {
  if (m.styles.length === 0 || style === '') return 0;
  const i = m.styles.indexOf(style);
  if (i < 0) throw new Error(`manifest: unknown style ${show(style)} for model ${m.id}`);
  return i;
}

export type PairSource = 'real' | 'synthetic' | 'never' | 'unknown';

/** Where the model learned (prev -> next) from: real transitions, only synthesized ones, never; or
 *  'unknown' when the bundle lists no pairs. */
export function pairSource(m: Manifest, prev: string, next: string): PairSource {
  if (m.pairsSeen.length === 0) return 'unknown';
  const p = m.pairsSeen.find((x) => x.prev === prev && x.next === next);
  if (!p || p.count === 0) return 'never';
  return p.real > 0 ? 'real' : 'synthetic';
}

/** The page's words for a pair source. */
export const PAIR_SOURCE_TEXT: Record<PairSource, string> = {
  real: 'learned from real transitions',
  synthetic: 'learned from synthesized transitions',
  never: 'never seen',
  unknown: 'not listed by this bundle',
};

/** How often (prev -> next) was seen in training; 0 when never. */
export function pairCount(m: Manifest, prev: string, next: string): number {
  for (const p of m.pairsSeen) if (p.prev === prev && p.next === next) return p.count;
  return 0;
}
