/**
 * Share links: the timeline in a versioned compact URL fragment, `#v1.<base64url>`.
 *
 * Payload (v1), bytes; "varint" = unsigned LEB128 (at most 5 bytes):
 *   u8 1 (payload version)
 *   varint len + UTF-8   model id
 *   varint L, L x (varint len + UTF-8)   label table (labels used, by name, so links survive
 *                                         models that reorder or extend their label list)
 *   varint S, S x (varint len + UTF-8)   style table
 *   varint n   chips, then per chip:
 *     varint label index (< L), varint style (0 = default, k + 1 = table[k]),
 *     varint duration, varint transition (0 = label default, t + 1 = override t), varint seed
 *   optional fields after the chips, each: u8 tag, varint field version, then the field:
 *     tag 1 "clean-up" (motion finishing, core/finish/options.ts), version 1: varint bits
 *       (1 seams, 2 ground, 4 feet, 8 "as generated"); a link without it means all clean-up on
 *   u16 little-endian check: FNV-1a of all bytes before it, folded to 16 bits
 *
 * `decodeShareLink` is total: it never throws. Malformed, truncated, oversized or corrupted input,
 * unknown labels or models and out-of-range numbers give a list of plain-text problems (what was
 * dropped or changed), and the timeline keeps every chip it could read. A malformed clean-up field
 * (unknown version or bits, cut short) is reported and read as the default; the chips stay.
 */
import { show, type Manifest } from './manifest';
import { reconcile, type RawSegment, type Timeline, MAX_SEGMENTS } from './timeline';
import { DEFAULT_FINISH, FINISH_FIELD_VERSION, finishBits, settingsFromBits, type FinishSettings } from './finish/options';

export const LINK_PREFIX = '#v1.';
/** Longest fragment read; longer ones are cut (and said so). */
export const MAX_LINK_CHARS = 6000;
const MAX_STRING = 64;
const MAX_TABLE = 128;

const B64 = 'ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_';
const B64_INDEX = new Map<string, number>([...B64].map((c, i) => [c, i]));

export function base64urlEncode(bytes: Uint8Array): string {
  let s = '';
  for (let i = 0; i < bytes.length; i += 3) {
    const a = bytes[i], b = bytes[i + 1] ?? 0, c = bytes[i + 2] ?? 0;
    const n = (a << 16) | (b << 8) | c;
    s += B64[(n >> 18) & 63] + B64[(n >> 12) & 63];
    if (i + 1 < bytes.length) s += B64[(n >> 6) & 63];
    if (i + 2 < bytes.length) s += B64[n & 63];
  }
  return s;
}

/** Decodes base64url; stops at the first foreign character and reports it. */
export function base64urlDecode(text: string): { bytes: Uint8Array; problem?: string } {
  const out: number[] = [];
  let acc = 0;
  let bits = 0;
  let i = 0;
  for (const ch of text) {
    const v = B64_INDEX.get(ch);
    if (v === undefined) {
      return { bytes: Uint8Array.from(out), problem: `character ${show(ch)} at position ${i} is not base64url; read what came before it` };
    }
    acc = ((acc << 6) | v) & 0xffffff;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push((acc >> bits) & 0xff);
    }
    i++;
  }
  return { bytes: Uint8Array.from(out) };
}

function check16(bytes: Uint8Array, end: number): number {
  let h = 0x811c9dc5;
  for (let i = 0; i < end; i++) h = Math.imul(h ^ bytes[i], 0x01000193) >>> 0;
  return ((h >>> 16) ^ h) & 0xffff;
}

class Writer {
  bytes: number[] = [];
  varint(v: number): void {
    let x = v >>> 0;
    while (x >= 0x80) { this.bytes.push((x & 0x7f) | 0x80); x >>>= 7; }
    this.bytes.push(x);
  }
  str(s: string): void {
    const b = new TextEncoder().encode(s);
    this.varint(b.length);
    for (const x of b) this.bytes.push(x);
  }
}

class Truncated extends Error {}

class Reader {
  pos = 0;
  constructor(readonly bytes: Uint8Array, readonly end: number) {}
  u8(): number {
    if (this.pos >= this.end) throw new Truncated();
    return this.bytes[this.pos++];
  }
  varint(): number {
    let v = 0;
    for (let k = 0; k < 5; k++) {
      const b = this.u8();
      v += (b & 0x7f) * 2 ** (7 * k);
      if ((b & 0x80) === 0) return v;
    }
    return Number.POSITIVE_INFINITY; // over-long: an out-of-range number, reported by the caller
  }
  str(what: string, problems: string[]): string {
    const n = this.varint();
    if (n > MAX_STRING) {
      problems.push(`share link: ${what} is ${n > 1e9 ? 'too' : n} bytes long (at most ${MAX_STRING})`);
      if (!Number.isFinite(n) || this.pos + n > this.end) throw new Truncated();
    }
    if (this.pos + n > this.end) throw new Truncated();
    const s = new TextDecoder('utf-8', { fatal: false }).decode(this.bytes.subarray(this.pos, this.pos + n));
    this.pos += n;
    return s.slice(0, MAX_STRING);
  }
}

/** Tag of the clean-up field after the chips. */
const FIELD_FINISH = 1;

/**
 * Encodes a timeline as a URL fragment `#v1.<base64url>`, with the clean-up settings when given
 * (without them the link reads as all clean-up on).
 */
export function encodeShareLink(t: Timeline, finish?: FinishSettings): string {
  const labels: string[] = [];
  const styles: string[] = [];
  const idx = (list: string[], s: string) => {
    let i = list.indexOf(s);
    if (i < 0) { i = list.length; list.push(s); }
    return i;
  };
  const segs = t.segments.map((s) => ({ s, l: idx(labels, s.label), st: s.style === '' ? -1 : idx(styles, s.style) }));
  const w = new Writer();
  w.bytes.push(1);
  w.str(t.modelId);
  w.varint(labels.length);
  labels.forEach((l) => w.str(l));
  w.varint(styles.length);
  styles.forEach((s) => w.str(s));
  w.varint(segs.length);
  for (const { s, l, st } of segs) {
    w.varint(l);
    w.varint(st + 1);
    w.varint(s.duration);
    w.varint(s.transition === undefined ? 0 : s.transition + 1);
    w.varint(s.seed);
  }
  if (finish) {
    w.bytes.push(FIELD_FINISH);
    w.varint(FINISH_FIELD_VERSION);
    w.varint(finishBits(finish));
  }
  const bytes = Uint8Array.from([...w.bytes, 0, 0]);
  const c = check16(bytes, bytes.length - 2);
  bytes[bytes.length - 2] = c & 0xff;
  bytes[bytes.length - 1] = c >> 8;
  return LINK_PREFIX + base64urlEncode(bytes);
}

export interface RawLink {
  modelId?: string;
  segments: RawSegment[];
  problems: string[];
  /** The clean-up settings the link holds (absent: the link has none). */
  finish?: FinishSettings;
}

/** The fragment part of a URL or fragment string ('' when none). */
export function fragmentOf(urlOrHash: string): string {
  const i = urlOrHash.indexOf('#');
  if (i >= 0) return urlOrHash.slice(i);
  if (urlOrHash.startsWith('v')) return `#${urlOrHash}`; // a pasted fragment without its '#'
  return /^[a-z][a-z0-9+.-]*:|^[/?.]/i.test(urlOrHash) ? '' : urlOrHash;
}

/** Decodes the bytes of a link without a manifest. Never throws. */
export function decodeRaw(urlOrHash: unknown): RawLink {
  const problems: string[] = [];
  const segments: RawSegment[] = [];
  try {
    if (typeof urlOrHash !== 'string') return { segments, problems: [`share link: expected text, got ${show(urlOrHash)}`] };
    let frag = fragmentOf(urlOrHash);
    if (frag === '' || frag === '#') return { segments, problems };
    if (!frag.startsWith('#v')) return { segments, problems: [`share link: ${show(frag)} is not a share link (expected ${LINK_PREFIX}...)`] };
    if (!frag.startsWith(LINK_PREFIX)) {
      const ver = /^#v(\d+)/.exec(frag)?.[1];
      if (ver !== undefined && Number(ver) === 1) {
        return { segments, problems: [`share link: ${show(frag.slice(0, 12))} is not a v1 link (it should start ${LINK_PREFIX} and go on with the data)`] };
      }
      return { segments, problems: [`share link: version ${show(ver ?? frag.slice(0, 8))} is not supported by this page (it reads v1)`] };
    }
    if (frag.length > MAX_LINK_CHARS) {
      problems.push(`share link: ${frag.length} characters is over the limit of ${MAX_LINK_CHARS}; read the first ${MAX_LINK_CHARS}`);
      frag = frag.slice(0, MAX_LINK_CHARS);
    }
    const dec = base64urlDecode(frag.slice(LINK_PREFIX.length));
    if (dec.problem) problems.push(`share link: ${dec.problem}`);
    const bytes = dec.bytes;
    if (bytes.length < 3) return { segments, problems: [...problems, 'share link: too short to hold a timeline'] };
    const stored = bytes[bytes.length - 2] | (bytes[bytes.length - 1] << 8);
    const checkOk = stored === check16(bytes, bytes.length - 2);
    // With a good check, the payload ends before it; without, read everything we have.
    const r = new Reader(bytes, checkOk ? bytes.length - 2 : bytes.length);
    if (!checkOk) problems.push('share link: the link is damaged or cut short (its check does not match); kept what could be read');
    let stage = 'header';
    let modelId: string | undefined;
    let finish: FinishSettings | undefined;
    try {
      const ver = r.u8();
      if (ver !== 1) return { segments, problems: [...problems, `share link: payload version ${ver} is not 1`] };
      modelId = r.str('model id', problems);
      stage = 'label table';
      const nl = r.varint();
      if (nl > MAX_TABLE) { problems.push(`share link: ${nl > 1e9 ? 'too many' : nl} labels (at most ${MAX_TABLE})`); throw new Truncated(); }
      const labels: string[] = [];
      for (let i = 0; i < nl; i++) labels.push(r.str(`label ${i + 1}`, problems));
      stage = 'style table';
      const ns = r.varint();
      if (ns > MAX_TABLE) { problems.push(`share link: ${ns > 1e9 ? 'too many' : ns} styles (at most ${MAX_TABLE})`); throw new Truncated(); }
      const styles: string[] = [];
      for (let i = 0; i < ns; i++) styles.push(r.str(`style ${i + 1}`, problems));
      stage = 'chip count';
      const n = r.varint();
      const count = Math.min(n, MAX_SEGMENTS);
      if (n > MAX_SEGMENTS) problems.push(`share link: ${n > 1e9 ? 'too many' : n} chips, read at most ${MAX_SEGMENTS}`);
      for (let i = 0; i < count; i++) {
        stage = `chip ${i + 1}`;
        const li = r.varint();
        const si = r.varint();
        const duration = r.varint();
        const tr = r.varint();
        const seed = r.varint();
        const label: unknown = li < labels.length ? labels[li] : `#${li > 1e9 ? '?' : li} (not in the label table)`;
        const style: unknown = si === 0 ? undefined : si - 1 < styles.length ? styles[si - 1] : `#${si > 1e9 ? '?' : si} (not in the style table)`;
        segments.push({ label, style, duration, transition: tr === 0 ? undefined : tr - 1, seed });
      }
      stage = 'fields after the chips';
      finish = readFields(r, checkOk, problems);
    } catch (e) {
      if (!(e instanceof Truncated)) throw e;
      problems.push(`share link: cut short while reading the ${stage}; kept ${segments.length} chip(s)`);
    }
    return finish ? { modelId, segments, problems, finish } : { modelId, segments, problems };
  } catch (e) {
    return { segments, problems: [...problems, `share link: could not be read (${show((e as Error)?.message ?? e, 80)})`] };
  }
}

/** Reads the optional fields after the chips (Truncated propagates). Returns the clean-up settings found. */
function readFields(r: Reader, checkOk: boolean, problems: string[]): FinishSettings | undefined {
  let finish: FinishSettings | undefined;
  while (r.pos < r.end) {
    const at = r.pos;
    const tag = r.u8();
    if (tag !== FIELD_FINISH || !checkOk) {
      if (checkOk) problems.push(`share link: ${r.end - at} unexpected bytes after the chips were ignored (field tag ${tag} is unknown to this page)`);
      else problems.push(`share link: ${r.end - at} unexpected bytes after the chips were ignored`);
      r.pos = r.end;
      break;
    }
    const version = r.varint();
    const bits = r.varint();
    if (version !== FINISH_FIELD_VERSION) {
      problems.push(`share link: clean-up field version ${version > 1e9 ? 'too large' : version} is not ${FINISH_FIELD_VERSION}; used the default clean-up (all on)`);
      finish = { ...DEFAULT_FINISH };
      continue;
    }
    const res = settingsFromBits(bits);
    if (res.problem) problems.push(`share link: ${res.problem}`);
    finish = res.settings;
  }
  return finish;
}

/**
 * Decodes a share link for a manifest. Never throws. `timeline` is null when the fragment holds
 * no link at all (then `problems` says why, or is empty for a URL without a fragment).
 */
export function decodeShareLink(urlOrHash: unknown, m: Manifest): { timeline: Timeline | null; problems: string[]; finish: FinishSettings } {
  const raw = decodeRaw(urlOrHash);
  const finish = raw.finish ?? { ...DEFAULT_FINISH };
  if (raw.modelId === undefined && raw.segments.length === 0) return { timeline: null, problems: raw.problems, finish };
  try {
    const r = reconcile(raw.segments, m, raw.modelId);
    return { timeline: r.timeline, problems: [...raw.problems, ...r.problems.map((p) => `share link: ${p}`)], finish };
  } catch (e) {
    return { timeline: null, problems: [...raw.problems, `share link: could not be read (${show((e as Error)?.message ?? e, 80)})`], finish };
  }
}
