import { describe, expect, it } from 'vitest';
import { DEFAULT_FINISH, activeOptions, finishBits, settingsFromBits, settingsFromUnknown } from '../../../src/core/finish/options';
import { describeReport } from '../../../src/core/finish/describe';

describe('finish options', () => {
  it('default all on; "as generated" or every box off means no finishing pass', () => {
    expect(DEFAULT_FINISH).toEqual({ seams: true, ground: true, feet: true, asGenerated: false });
    expect(activeOptions(DEFAULT_FINISH)).toEqual({ seams: true, ground: true, feet: true });
    expect(activeOptions({ ...DEFAULT_FINISH, asGenerated: true })).toBeNull();
    expect(activeOptions({ seams: false, ground: false, feet: false, asGenerated: false })).toBeNull();
    expect(activeOptions({ seams: false, ground: true, feet: false, asGenerated: false })).toEqual({ seams: false, ground: true, feet: false });
  });

  it('bits round-trip; out-of-range values are a problem and the default', () => {
    for (let b = 0; b < 16; b++) expect(finishBits(settingsFromBits(b).settings)).toBe(b);
    expect(settingsFromBits(7).problem).toBeUndefined();
    const bad = settingsFromBits(99);
    expect(bad.settings).toEqual(DEFAULT_FINISH);
    expect(bad.problem).toMatch(/clean-up value 99/);
  });

  it('untrusted objects: missing fields default, wrong types are named', () => {
    expect(settingsFromUnknown(undefined)).toEqual({ settings: DEFAULT_FINISH, problems: [] });
    expect(settingsFromUnknown({ feet: false }).settings).toEqual({ ...DEFAULT_FINISH, feet: false });
    const r = settingsFromUnknown({ seams: 'no', asGenerated: true });
    expect(r.settings).toEqual({ ...DEFAULT_FINISH, asGenerated: true });
    expect(r.problems).toEqual(['clean-up: seams must be true or false, got string; used true']);
    expect(settingsFromUnknown(3).problems[0]).toMatch(/expected an object/);
  });

  it('describes what changed above the thresholds', () => {
    const r = { step: 3, seamCm: 3.24, groundLiftCm: 0.2, plantedFrames: 20, footLockCm: 2.31, lockedFrames: 30, footSteps: 0 };
    expect(describeReport(r)).toEqual(['seam smoothed: 3.2 cm', 'feet held: up to 2.3 cm']);
    expect(describeReport({ ...r, seamCm: 0.5, footLockCm: 0.1 })).toEqual([]);
    expect(describeReport({ ...r, groundLiftCm: -1.26 })).toContain('lowered onto the floor: 1.3 cm');
    expect(describeReport(r, true)).toEqual(['seam smoothed: 3.2 cm', 'lifted onto the floor: 0.2 cm', 'feet held: up to 2.3 cm']);
  });
});
