import { describe, expect, it } from 'vitest';
import { DEMO_LABELS, demoTimeline, modelNote } from '../../../src/app/demo';
import { validateManifest } from '../../../src/core/manifest';
import { timelineFromUnknown } from '../../../src/core/timeline';
import { rawManifest } from '../core/testManifest';

const labels = ['wave-right-hand', 'stand', 'bow', 'walk'];
const bundled = validateManifest(rawManifest({
  labels,
  default_lengths: Object.fromEntries(labels.map((l) => [l, { transition: 6, action: 30 }])),
  pairs_seen: [{ prev: 'wave-right-hand', next: 'stand', count: 36 }, { prev: 'stand', next: 'bow', count: 12 }, { prev: 'stand', next: 'bow', count: 1 }],
  trained_on: 'Bandai-Namco-Research-Motiondataset 1 and 2 (CC BY-NC 4.0), retargeted',
}));

describe('demo', () => {
  it('is the demo labels in order, with fixed seeds and the model\'s default lengths; a valid timeline', () => {
    const t = demoTimeline(bundled)!;
    expect(t.segments.map((s) => s.label)).toEqual([...DEMO_LABELS]);
    expect(new Set(t.segments.map((s) => s.id)).size).toBe(3);
    expect(t.segments.every((s) => s.duration === 30)).toBe(true);
    expect(demoTimeline(bundled)).toEqual(t); // the same on every first visit
    const back = timelineFromUnknown(JSON.parse(JSON.stringify(t)), bundled);
    expect(back.problems).toEqual([]);
    expect(back.timeline).toEqual(t);
  });

  it('falls back to the first label of a model without the demo labels', () => {
    const other = validateManifest(rawManifest());
    expect(demoTimeline(other)!.segments.map((s) => s.label)).toEqual(['walk']);
  });

  it('says what was learned and that unseen pairs are guesses (distinct pairs counted)', () => {
    expect(modelNote(bundled)).toBe('This model learned 4 actions from Bandai-Namco\u2019s gesture and walking clips, but saw only 2 of the 16 ordered pairs of them in training: the transitions between the others (marked ?) are guesses.');
    expect(modelNote(validateManifest(rawManifest()))).not.toMatch(/Bandai/);
    expect(modelNote(validateManifest(rawManifest({ pairs_seen: [] })))).toBe('');
  });
});
