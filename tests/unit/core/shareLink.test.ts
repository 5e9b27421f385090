import { describe, expect, it } from 'vitest';
import fc from 'fast-check';
import {
  LINK_PREFIX, base64urlDecode, base64urlEncode, decodeRaw, decodeShareLink, encodeShareLink, MAX_LINK_CHARS,
} from '../../../src/core/shareLink';
import { applyEdit, emptyTimeline, maxDuration, MIN_DURATION, MAX_TRANSITION, type Segment, type Timeline } from '../../../src/core/timeline';
import { validateManifest } from '../../../src/core/manifest';
import { rawManifest } from './testManifest';
import { DEFAULT_FINISH, type FinishSettings } from '../../../src/core/finish/options';

const m = validateManifest(rawManifest());

const segmentArb = fc.record({
  label: fc.constantFrom(...m.labels),
  style: fc.constantFrom(...m.styles),
  transition: fc.option(fc.integer({ min: 0, max: MAX_TRANSITION }), { nil: undefined }),
  seed: fc.integer({ min: 0, max: 0xffffffff }),
  d: fc.double({ min: 0, max: 1, noNaN: true }),
}).map(({ label, style, transition, seed, d }) => {
  const hi = maxDuration(transition ?? m.defaultLengths[label].transition);
  const seg: Omit<Segment, 'id'> & { transition?: number } = {
    label, style, seed, duration: MIN_DURATION + Math.floor(d * (hi - MIN_DURATION)),
  };
  if (transition !== undefined) seg.transition = transition;
  return seg;
});

const timelineArb = fc.array(segmentArb, { maxLength: 64 }).map((segs): Timeline => ({
  version: 1, modelId: m.id, segments: segs.map((s, i) => ({ id: `s${i + 1}`, ...s })),
}));

/** Checks the invariants of any decode result. */
function checkResult(r: ReturnType<typeof decodeShareLink>): void {
  for (const p of r.problems) {
    expect(typeof p).toBe('string');
    expect(p).not.toMatch(/[<>]/);
  }
  if (r.timeline) {
    // A valid timeline: replacing an empty one with it must not throw.
    applyEdit(emptyTimeline(m.id), { kind: 'replace', timeline: r.timeline });
    for (const s of r.timeline.segments) expect(m.labels).toContain(s.label);
  }
}

describe('shareLink', () => {
  it('base64url round-trips bytes', () => {
    fc.assert(fc.property(fc.uint8Array({ maxLength: 300 }), (b) => {
      const s = base64urlEncode(b);
      expect(s).toMatch(/^[A-Za-z0-9_-]*$/);
      expect(Array.from(base64urlDecode(s).bytes)).toEqual(Array.from(b));
    }), { numRuns: 2000 });
  });

  it('round-trips every valid timeline exactly, with no problems', () => {
    fc.assert(fc.property(timelineArb, (t) => {
      const link = encodeShareLink(t);
      expect(link.startsWith(LINK_PREFIX)).toBe(true);
      const r = decodeShareLink(`https://example.org/app/?x=1${link}`, m);
      expect(r.problems).toEqual([]);
      expect(r.timeline).toEqual(t);
    }), { numRuns: 2000 });
  });

  it('is compact: 10 chips fit in 160 characters', () => {
    const t: Timeline = { version: 1, modelId: m.id, segments: Array.from({ length: 10 }, (_, i) => ({
      id: `s${i + 1}`, label: m.labels[i % 4], style: 'normal', duration: 30, seed: 1000 + i,
    })) };
    expect(encodeShareLink(t).length).toBeLessThan(160);
  });

  it('never throws and never yields markup on arbitrary text (fuzz)', () => {
    fc.assert(fc.property(fc.string({ maxLength: 400, unit: 'grapheme' }), (s) => {
      checkResult(decodeShareLink(s, m));
      checkResult(decodeShareLink(LINK_PREFIX + s, m));
    }), { numRuns: 3000 });
  });

  it('never throws on random payload bytes (fuzz)', () => {
    fc.assert(fc.property(fc.uint8Array({ maxLength: 400 }), (b) => {
      checkResult(decodeShareLink(LINK_PREFIX + base64urlEncode(b), m));
    }), { numRuns: 3000 });
  });

  it('keeps what it can from truncated and corrupted links (fuzz)', () => {
    fc.assert(fc.property(timelineArb, fc.nat(), fc.nat(255), fc.boolean(), (t, at, byte, cut) => {
      const link = encodeShareLink(t);
      const body = link.slice(LINK_PREFIX.length);
      let mutated: string;
      if (cut) mutated = body.slice(0, at % (body.length + 1));
      else {
        const bytes = base64urlDecode(body).bytes;
        bytes[at % bytes.length] ^= byte || 1;
        mutated = base64urlEncode(bytes);
      }
      const r = decodeShareLink(LINK_PREFIX + mutated, m);
      checkResult(r);
      if (mutated !== body) {
        const same = JSON.stringify(r.timeline) === JSON.stringify(t);
        // A damaged link either says so, or (rarely: the damage hit nothing) still decodes exactly.
        expect(r.problems.length > 0 || same).toBe(true);
      }
    }), { numRuns: 3000 });
  });

  it('reports a truncated link and keeps the chips before the cut', () => {
    const t: Timeline = { version: 1, modelId: m.id, segments: [
      { id: 's1', label: 'walk', style: 'normal', duration: 30, seed: 1 },
      { id: 's2', label: 'kick', style: 'happy', duration: 20, seed: 2 },
      { id: 's3', label: 'wave', style: 'normal', duration: 25, seed: 300000 },
    ] };
    const link = encodeShareLink(t);
    const r = decodeShareLink(link.slice(0, link.length - 6), m);
    expect(r.timeline?.segments.map((s) => s.label)).toEqual(['walk', 'kick']);
    expect(r.problems.join('\n')).toMatch(/damaged or cut short/);
    expect(r.problems.join('\n')).toMatch(/cut short while reading the chip 3; kept 2 chip/);
  });

  it('explains unknown labels, models, versions, bad characters and oversize', () => {
    const other = validateManifest(rawManifest({ id: 'other', labels: ['walk', 'run'], default_lengths: {
      walk: { transition: 5, action: 20 }, run: { transition: 5, action: 20 } }, pairs_seen: [] }));
    const t: Timeline = { version: 1, modelId: 'other', segments: [
      { id: 's1', label: 'run', style: 'normal', duration: 20, seed: 1 },
      { id: 's2', label: 'walk', style: 'normal', duration: 20, seed: 2 },
    ] };
    expect(decodeShareLink(encodeShareLink(t), other).problems).toEqual([]);
    const r = decodeShareLink(encodeShareLink(t), m);
    expect(r.timeline?.segments.map((s) => s.label)).toEqual(['walk']);
    expect(r.problems.join('\n')).toMatch(/made for model "other", this page runs "test-model-1"/);
    expect(r.problems.join('\n')).toMatch(/dropped unknown label "run"/);
    expect(decodeShareLink('#v2.AAAA', m).problems[0]).toMatch(/version "2" is not supported/);
    // a v1 link with a broken prefix is not "version 1 is not supported (it reads v1)"
    expect(decodeShareLink('#v1e999.', m).problems).toEqual(['share link: "#v1e999." is not a v1 link (it should start #v1. and go on with the data)']);
    expect(decodeShareLink('#hello', m).problems[0]).toMatch(/not a share link/);
    expect(decodeShareLink('https://x.org/', m)).toEqual({ timeline: null, problems: [], finish: DEFAULT_FINISH });
    expect(decodeShareLink(`${encodeShareLink(t)}<b>`, m).problems.join('\n')).toMatch(/character "\?" at position/);
    const big = decodeShareLink(LINK_PREFIX + 'A'.repeat(MAX_LINK_CHARS * 2), m);
    expect(big.problems[0]).toMatch(/over the limit of 6000/);
    expect(decodeRaw(42).problems[0]).toMatch(/expected text, got 42/);
  });
});

describe('shareLink clean-up field', () => {
  const t: Timeline = { version: 1, modelId: m.id, segments: [{ id: 's1', label: m.labels[0], style: m.styles[0], duration: 30, seed: 7 }] };
  const bytesOf = (link: string) => base64urlDecode(link.slice(LINK_PREFIX.length)).bytes;
  /** A link from payload bytes (check appended). */
  const linkOf = (payload: number[]) => {
    let h = 0x811c9dc5;
    for (const b of payload) h = Math.imul(h ^ b, 0x01000193) >>> 0;
    const c = ((h >>> 16) ^ h) & 0xffff;
    return LINK_PREFIX + base64urlEncode(Uint8Array.from([...payload, c & 0xff, c >> 8]));
  };
  const chips = () => Array.from(bytesOf(encodeShareLink(t)).subarray(0, -2));

  it('round-trips every combination of the settings', () => {
    for (let bits = 0; bits < 16; bits++) {
      const f: FinishSettings = { seams: (bits & 1) > 0, ground: (bits & 2) > 0, feet: (bits & 4) > 0, asGenerated: (bits & 8) > 0 };
      const r = decodeShareLink(encodeShareLink(t, f), m);
      expect(r.problems).toEqual([]);
      expect(r.finish).toEqual(f);
      expect(r.timeline).toEqual(t);
    }
  });

  it('old links (without the field) read as all clean-up on', () => {
    const r = decodeShareLink(encodeShareLink(t), m);
    expect(r.problems).toEqual([]);
    expect(r.finish).toEqual(DEFAULT_FINISH);
    expect(decodeRaw(encodeShareLink(t)).finish).toBeUndefined();
  });

  it('malformed values give a clear problem, the default, and the timeline survives', () => {
    const cases: [number[], RegExp][] = [
      [[1, 2, 5], /clean-up field version 2 is not 1; used the default clean-up \(all on\)/],
      [[1, 1, 16], /clean-up value 16 is not a combination of seams\/ground\/feet\/as generated \(0\.\.15\); used the default/],
      [[1, 1], /cut short while reading the fields after the chips; kept 1 chip/],
      [[9, 1, 1], /3 unexpected bytes after the chips were ignored \(field tag 9 is unknown to this page\)/],
    ];
    for (const [extra, re] of cases) {
      const r = decodeShareLink(linkOf([...chips(), ...extra]), m);
      expect(r.timeline).toEqual(t);
      expect(r.problems.join(' | ')).toMatch(re);
      expect(r.finish).toEqual(DEFAULT_FINISH);
    }
  });
});
