import { describe, expect, it } from 'vitest';
import { FRAME_DIM } from '../../../src/core/frame';
import { DEFAULT_EXPORT_OPTIONS, exportFileName, normalizeOptions, prepareExport, type ExportOptions } from '../../../src/core/motionExport';
import { randomFrames } from '../viewer/randomFrames';

const chips = [
  { index: 0, label: 'stand', start: 0, end: 16 },
  { index: 1, label: 'walk', start: 16, end: 60 },
  { index: 2, label: 'wave right hand', start: 60, end: 81 },
];
const frames = randomFrames(81, 4);
const opts = (o: Partial<ExportOptions>): ExportOptions => ({ ...DEFAULT_EXPORT_OPTIONS, ...o });

describe('prepareExport', () => {
  it('keeps 20 fps as is and names a clip per chip `<index>_<label>`', () => {
    const p = prepareExport(frames, 20, chips, [], opts({ fps: 20 }));
    expect(p.motion.numFrames).toBe(81);
    expect(Array.from(p.motion.frames)).toEqual(Array.from(frames));
    expect(p.clips).toEqual([{ name: '1_stand', start: 0, end: 16 }, { name: '2_walk', start: 16, end: 60 }, { name: '3_wave-right-hand', start: 60, end: 81 }]);
    expect(exportFileName(p, opts({ fps: 20, format: 'glb' }), 3)).toBe('multiact_stand-walk-wave-right-hand_81f-20fps.glb');
  });

  it('resamples to 30 and 60 fps (same duration) and maps the clip bounds', () => {
    for (const fps of [30, 60] as const) {
      const p = prepareExport(frames, 20, chips, [], opts({ fps }));
      expect(p.motion.numFrames).toBe(80 * (fps / 20) + 1);
      expect(p.motion.fps).toBe(fps);
      const r = fps / 20;
      expect(p.clips.map((c) => [c.start, c.end])).toEqual([[0, Math.round(15 * r) + 1], [16 * r, Math.round(59 * r) + 1], [60 * r, 80 * r + 1]]);
      // every source frame is an output frame (t = k / 20 = k r / fps)
      for (let k = 0; k < 81; k += 10) for (let i = 0; i < FRAME_DIM; i += 37) expect(p.motion.frames[k * r * FRAME_DIM + i]).toBeCloseTo(frames[k * FRAME_DIM + i], 5);
    }
  });

  it('cuts the selected chips, and "in place" zeroes the horizontal translation only', () => {
    const p = prepareExport(frames, 20, chips, [1], opts({ fps: 20, range: 'selected', root: 'inPlace', format: 'bvh', bvhUnits: 'cm' }));
    expect(p.motion.numFrames).toBe(44);
    expect(p.clips).toEqual([{ name: '2_walk', start: 0, end: 44 }]);
    for (let t = 0; t < 44; t++) {
      const o = t * FRAME_DIM;
      expect(p.motion.frames[o + 312]).toBe(0);
      expect(p.motion.frames[o + 313]).toBe(0);
      expect(p.motion.frames[o + 314]).toBe(frames[(16 + t) * FRAME_DIM + 314]);
      expect(p.motion.frames[o + 7]).toBe(frames[(16 + t) * FRAME_DIM + 7]);
    }
    expect(exportFileName(p, opts({ fps: 20, range: 'selected', root: 'inPlace', format: 'bvh', bvhUnits: 'cm' }), 3)).toBe('multiact_walk_chips2-2_44f-20fps_inplace_cm.bvh');
    const two = prepareExport(frames, 20, chips, [2, 0], opts({ fps: 20, range: 'selected' }));
    expect(two.motion.numFrames).toBe(81);
    expect(() => prepareExport(frames, 20, chips, [], opts({ range: 'selected' }))).toThrow(/motionExport.prepareExport: range "selected" but no generated chip is selected/);
  });

  it('clips chips that are not generated yet, and rejects broken frames', () => {
    const p = prepareExport(frames.slice(0, 30 * FRAME_DIM), 20, chips, [], opts({ fps: 20 }));
    expect(p.clips).toEqual([{ name: '1_stand', start: 0, end: 16 }, { name: '2_walk', start: 16, end: 30 }]);
    expect(() => prepareExport(new Float32Array(316), 20, chips, [], opts({}))).toThrow(/frames length 316/);
  });

  it('normalizeOptions repairs what storage returns', () => {
    expect(normalizeOptions(null)).toEqual(DEFAULT_EXPORT_OPTIONS);
    expect(normalizeOptions({ format: 'fbx' as never, fps: 25 as never, range: 'selected', root: 'inPlace', bvhUnits: 'cm' }))
      .toEqual({ format: DEFAULT_EXPORT_OPTIONS.format, fps: DEFAULT_EXPORT_OPTIONS.fps, range: 'selected', root: 'inPlace', bvhUnits: 'cm' });
  });
});
