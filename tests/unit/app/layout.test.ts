import { describe, expect, it } from 'vitest';
import { nowLabel, spanAt, spans, totalFrames } from '../../../src/app/layout';
import { validateManifest } from '../../../src/core/manifest';
import { applyEdit, emptyTimeline, newSegment, type Timeline } from '../../../src/core/timeline';
import { rawManifest } from '../core/testManifest';

const m = validateManifest(rawManifest());

describe('layout', () => {
  it('lays chips end to end; the ACTOR first step has no transition', () => {
    let t: Timeline = emptyTimeline(m.id);
    for (const l of ['walk', 'wave', 'kick']) t = applyEdit(t, { kind: 'insert', index: t.segments.length, segment: newSegment(t, m, l, 1) }).timeline;
    const sp = spans(t, m);
    expect(sp.map((s) => [s.start, s.actionStart, s.end])).toEqual([[0, 0, 40], [40, 48, 78], [78, 88, 113]]);
    expect(totalFrames(sp)).toBe(113);
    expect(spanAt(sp, 45)).toMatchObject({ span: { label: 'wave' }, inTransition: true });
    expect(nowLabel(sp, 45)).toBe('walk \u2192 wave (transition)');
    expect(nowLabel(sp, 48)).toBe('wave');
    expect(nowLabel(sp, 0)).toBe('walk');
    expect(nowLabel(sp, 113)).toBe('');
  });
});
