import { describe, expect, it } from 'vitest';
import fc from 'fast-check';
import {
  applyEdit, canRedo, canUndo, commit, emptyHistory, emptyTimeline, newSegment, reconcile, redo,
  timelineFromUnknown, undo, type Edit, type Timeline, MIN_DURATION, maxDuration,
} from '../../../src/core/timeline';
import { validateManifest } from '../../../src/core/manifest';
import { rawManifest } from './testManifest';

const m = validateManifest(rawManifest());

function build(labels: string[]): Timeline {
  let t = emptyTimeline(m.id);
  labels.forEach((l, i) => {
    t = applyEdit(t, { kind: 'insert', index: t.segments.length, segment: newSegment(t, m, l, i) }).timeline;
  });
  return t;
}

/** Random valid edit for a timeline (fast-check arbitrary built from the current state). */
function editFor(t: Timeline, r: number[]): Edit | null {
  const n = t.segments.length;
  const pick = (k: number) => t.segments[r[k] % Math.max(1, n)];
  switch (r[0] % 5) {
    case 0: return { kind: 'insert', index: r[1] % (n + 1), segment: newSegment(t, m, m.labels[r[2] % m.labels.length], r[3]) };
    case 1: return n ? { kind: 'remove', id: pick(1).id } : null;
    case 2: return n ? { kind: 'move', id: pick(1).id, to: r[2] % n } : null;
    case 3: {
      if (!n) return null;
      const s = pick(1);
      const tr = r[2] % 3 === 0 ? null : r[2] % 20;
      const d = MIN_DURATION + (r[3] % (maxDuration(tr ?? 40) - MIN_DURATION + 1));
      return { kind: 'update', id: s.id, patch: { duration: d, transition: tr, style: m.styles[r[4] % 2], seed: r[4] } };
    }
    default: return { kind: 'replace', timeline: build(m.labels.slice(0, r[1] % 4)) };
  }
}

describe('timeline', () => {
  it('insert, move, update, remove', () => {
    let t = build(['walk', 'wave', 'kick']);
    expect(t.segments.map((s) => s.id)).toEqual(['s1', 's2', 's3']);
    t = applyEdit(t, { kind: 'move', id: 's3', to: 0 }).timeline;
    expect(t.segments.map((s) => s.label)).toEqual(['kick', 'walk', 'wave']);
    const before = t;
    const r = applyEdit(t, { kind: 'update', id: 's1', patch: { duration: 50, transition: 12 } });
    expect(r.timeline.segments[1]).toMatchObject({ duration: 50, transition: 12 });
    expect(before.segments[1].duration).toBe(40); // pure
    const back = applyEdit(r.timeline, r.inverse).timeline;
    expect(back).toEqual(before);
    expect('transition' in back.segments[1]).toBe(false);
  });

  it('throws on programmer error with the value at fault', () => {
    const t = build(['walk']);
    expect(() => applyEdit(t, { kind: 'remove', id: 'nope' })).toThrow(/no segment with id "nope"/);
    expect(() => applyEdit(t, { kind: 'update', id: 's1', patch: { duration: 3 } })).toThrow(/duration 3 of s1/);
    expect(() => applyEdit(t, { kind: 'update', id: 's1', patch: { duration: 110, transition: 10 } })).toThrow(/exceed 116/);
    expect(() => applyEdit(t, { kind: 'move', id: 's1', to: 5 })).toThrow(/move target 5/);
    expect(() => applyEdit(t, { kind: 'update', id: 's1', patch: { seed: -4 } })).toThrow(/seed -4/);
  });

  it('every edit is undone by its inverse, and undo/redo walk the history (property)', () => {
    fc.assert(fc.property(fc.array(fc.array(fc.nat(1000), { minLength: 5, maxLength: 5 }), { maxLength: 30 }), (steps) => {
      let t = build(['walk', 'wave']);
      let h = emptyHistory();
      const states: Timeline[] = [t];
      for (const r of steps) {
        const e = editFor(t, r);
        if (!e) continue;
        const { timeline, inverse } = applyEdit(t, e);
        expect(applyEdit(timeline, inverse).timeline).toEqual(t);
        ({ timeline: t, history: h } = commit(t, h, e));
        states.push(t);
        expect(JSON.parse(JSON.stringify(t))).toEqual(t); // plain data
      }
      for (let i = states.length - 2; i >= 0; i--) {
        ({ timeline: t, history: h } = undo(t, h));
        expect(t).toEqual(states[i]);
      }
      expect(canUndo(h)).toBe(false);
      for (let i = 1; i < states.length; i++) {
        ({ timeline: t, history: h } = redo(t, h));
        expect(t).toEqual(states[i]);
      }
      expect(canRedo(h)).toBe(false);
    }), { numRuns: 300 });
  });

  it('a new edit after undo clears redo', () => {
    let t = build([]);
    let h = emptyHistory();
    ({ timeline: t, history: h } = commit(t, h, { kind: 'insert', index: 0, segment: newSegment(t, m, 'walk', 1) }));
    ({ timeline: t, history: h } = undo(t, h));
    expect(canRedo(h)).toBe(true);
    ({ timeline: t, history: h } = commit(t, h, { kind: 'insert', index: 0, segment: newSegment(t, m, 'kick', 2) }));
    expect(canRedo(h)).toBe(false);
    expect(t.segments.map((s) => s.label)).toEqual(['kick']);
  });

  it('a timeline without a model id (absent or empty) is not "made for model undefined"', () => {
    const segs = [{ label: 'walk', duration: 30, seed: 5 }];
    for (const modelId of [undefined, '']) {
      const r = timelineFromUnknown({ version: 1, modelId, segments: segs }, m);
      expect(r.problems).toEqual([]);
      expect(r.timeline.segments.map((s) => s.label)).toEqual(['walk']);
    }
    expect(timelineFromUnknown({ version: 1, modelId: 7, segments: segs }, m).problems).toEqual(['timeline: modelId 7 is not text; ignored it']);
  });

  it('reconcile keeps what it can and lists the rest', () => {
    const { timeline, problems } = reconcile([
      { label: 'walk', style: 'happy', duration: 30, seed: 5 },
      { label: 'fly', duration: 30, seed: 1 },
      { label: 'kick', style: 'angry', duration: 1000, transition: -3, seed: 2 ** 40 },
    ], m, 'other-model');
    expect(timeline.segments).toEqual([
      { id: 's1', label: 'walk', style: 'happy', duration: 30, seed: 5 },
      { id: 's2', label: 'kick', style: 'normal', duration: 116, transition: 0, seed: 0 },
    ]);
    const text = problems.join('\n');
    expect(text).toMatch(/made for model "other-model"/);
    expect(text).toMatch(/chip 2: dropped unknown label "fly"/);
    expect(text).toMatch(/unknown style "angry"/);
    expect(text).toMatch(/duration 1000 set to 116/);
    expect(text).toMatch(/seed 1099511627776 is not a uint32/);
  });

  it('timelineFromUnknown survives junk', () => {
    for (const junk of [null, 5, 'x', { segments: 3 }, { version: 1, segments: [null, 4, { label: 'wave', duration: 20, seed: 1 }] }]) {
      const r = timelineFromUnknown(junk, m);
      expect(r.timeline.version).toBe(1);
      expect(Array.isArray(r.problems)).toBe(true);
    }
    const ok = timelineFromUnknown(build(['walk', 'kick']), m);
    expect(ok.problems).toEqual([]);
    expect(ok.timeline).toEqual(build(['walk', 'kick']));
  });
});
