import { describe, expect, it } from 'vitest';
import fc from 'fast-check';
import {
  LINK_PREFIX, base64urlDecode, base64urlEncode, decodeRaw, decodeShareLink, encodeShareLink, MAX_LINK_CHARS,
} from '../../../src/core/shareLink';
import { applyEdit, emptyTimeline, maxDuration, MIN_DURATION, MAX_TRANSITION, type Segment, type Timeline } from '../../../src/core/timeline';
import { validateManifest } from '../../../src/core/manifest';
import { rawManifest } from './testManifest';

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
    expect(decodeShareLink('#hello', m).problems[0]).toMatch(/not a share link/);
    expect(decodeShareLink('https://x.org/', m)).toEqual({ timeline: null, problems: [] });
    expect(decodeShareLink(`${encodeShareLink(t)}<b>`, m).problems.join('\n')).toMatch(/character "\?" at position/);
    const big = decodeShareLink(LINK_PREFIX + 'A'.repeat(MAX_LINK_CHARS * 2), m);
    expect(big.problems[0]).toMatch(/over the limit of 6000/);
    expect(decodeRaw(42).problems[0]).toMatch(/expected text, got 42/);
  });
});
