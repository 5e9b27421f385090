/**
 * What an export holds, decided before any file format: the frame range (whole timeline or the
 * selected chips), root motion kept or in place, the frame rate (resampled with slerp), one clip
 * per chip, and a file name that says all of it. Pure: the page's dialog (app/ExportDialog) and the
 * writers (core/gltf, core/exportBvh, core/amass) meet here.
 */
import { FRAME_DIM, TRANS_OFFSET } from './frame';
import type { Motion } from './motion';
import { resampleMotion } from './resample';
import { type PoseMap, poseMap, type RestFrameKind } from './restFrames';
import { referenceSkeleton } from './smplhReference';

export type ExportFormat = 'glb' | 'bvh' | 'npz';
export type ExportFps = 20 | 30 | 60;
export interface ExportOptions {
  format: ExportFormat;
  fps: ExportFps;
  /** 'all': the whole timeline; 'selected': from the first to the last selected chip. */
  range: 'all' | 'selected';
  /** 'inPlace' removes the root's horizontal travel (world x, y), as game engines want. */
  root: 'keep' | 'inPlace';
  /** BVH only: centimetres (most BVH tools, MotionBuilder) or metres (Blender's default import). */
  bvhUnits: 'cm' | 'm';
}

export const DEFAULT_EXPORT_OPTIONS: Readonly<ExportOptions> = Object.freeze({
  format: 'glb', fps: 30, range: 'all', root: 'keep', bvhUnits: 'm',
});
export const EXPORT_FPS: readonly ExportFps[] = [20, 30, 60];

/** A chip of the timeline: its position (0-based), label and frames [start, end) at the source rate. */
export interface ChipSpan {
  index: number;
  label: string;
  start: number;
  end: number;
}

/** A named clip in the exported motion: frames [start, end) at the export rate. */
export interface ExportClip {
  name: string;
  start: number;
  end: number;
}

export interface PreparedExport {
  motion: Motion;
  /** One per chip inside the range, named `<index>_<label>` (index 1-based, as the timeline shows). */
  clips: ExportClip[];
  /** The chips the range covers. */
  chips: ChipSpan[];
}

const W = 'motionExport';

/** Checks options read from storage or a form; returns a complete, valid copy. */
export function normalizeOptions(o: Partial<ExportOptions> | null | undefined): ExportOptions {
  const d = DEFAULT_EXPORT_OPTIONS;
  const x = o ?? {};
  return {
    format: x.format === 'glb' || x.format === 'bvh' || x.format === 'npz' ? x.format : d.format,
    fps: EXPORT_FPS.includes(x.fps as ExportFps) ? (x.fps as ExportFps) : d.fps,
    range: x.range === 'selected' ? 'selected' : 'all',
    root: x.root === 'inPlace' ? 'inPlace' : 'keep',
    bvhUnits: x.bvhUnits === 'cm' ? 'cm' : x.bvhUnits === 'm' ? 'm' : d.bvhUnits,
  };
}

function clipName(c: ChipSpan): string {
  const label = c.label.replace(/[^A-Za-z0-9-]+/g, '-').replace(/^-+|-+$/g, '') || 'chip';
  return `${c.index + 1}_${label}`;
}

/**
 * Cuts, re-roots and resamples `frames` (N * 315 at `fps`) for export. `selected` holds chip indices
 * (used when opts.range is 'selected'; it must name at least one chip then).
 */
export function prepareExport(
  frames: Float32Array, fps: number, chips: readonly ChipSpan[], selected: readonly number[], opts: ExportOptions,
): PreparedExport {
  if (frames.length === 0 || frames.length % FRAME_DIM !== 0) {
    throw new Error(`${W}.prepareExport: frames length ${frames.length} is not a positive multiple of ${FRAME_DIM}`);
  }
  const N = frames.length / FRAME_DIM;
  let inRange = chips.filter((c) => c.start < N);
  let a = 0, b = N;
  if (opts.range === 'selected') {
    const pick = inRange.filter((c) => selected.includes(c.index));
    if (pick.length === 0) throw new Error(`${W}.prepareExport: range "selected" but no generated chip is selected (selected: [${selected.join(', ')}])`);
    a = Math.min(...pick.map((c) => c.start));
    b = Math.min(N, Math.max(...pick.map((c) => c.end)));
    inRange = inRange.filter((c) => c.start >= a && c.end <= b);
  }
  const cut = frames.slice(a * FRAME_DIM, b * FRAME_DIM);
  if (opts.root === 'inPlace') {
    for (let o = 0; o < cut.length; o += FRAME_DIM) { cut[o + TRANS_OFFSET] = 0; cut[o + TRANS_OFFSET + 1] = 0; }
  }
  const src: Motion = { fps, numFrames: b - a, frames: cut };
  const motion = opts.fps === fps ? src : resampleMotion(src, opts.fps);
  const r = opts.fps / fps;
  const clips: ExportClip[] = [];
  for (const c of inRange) {
    const start = Math.round((c.start - a) * r);
    const end = Math.min(motion.numFrames, Math.round((Math.min(c.end, b) - 1 - a) * r) + 1);
    if (end > start) clips.push({ name: clipName(c), start, end });
  }
  return { motion, clips, chips: inRange };
}

/** A file name that says what is inside, e.g. `multiact_walk-wave_41f-30fps_inplace_m.bvh`. */
export function exportFileName(p: PreparedExport, opts: ExportOptions, allChips: number): string {
  const labels = p.chips.map((c) => c.label.replace(/[^A-Za-z0-9]+/g, '-')).filter(Boolean);
  let what = labels.slice(0, 5).join('-') || 'motion';
  if (labels.length > 5) what += `-and-${labels.length - 5}-more`;
  const parts = ['multiact', what];
  if (opts.range === 'selected' && p.chips.length < allChips) parts.push(`chips${p.chips[0].index + 1}-${p.chips[p.chips.length - 1].index + 1}`);
  parts.push(`${p.motion.numFrames}f-${opts.fps}fps`);
  if (opts.root === 'inPlace') parts.push('inplace');
  if (opts.format === 'bvh') parts.push(opts.bvhUnits);
  if (opts.format === 'npz') parts.push('smplh');
  return `${parts.join('_')}.${opts.format}`;
}

/**
 * The rest-frame mapping from the page's motion to an SMPL-H skeleton (`smplhRest`: a user's SMPL-H
 * body, or the anthropometric reference). `motionKind` says whose rest frames the motion follows:
 * 'rig' for our bundled models (made on `pageRest`), 'smplh' for SMPL-H-native motion (the official
 * checkpoint, AMASS files), which needs no change of rest frames.
 */
export function smplhMap(pageRest: ArrayLike<number>, motionKind: RestFrameKind, smplhRest: ArrayLike<number> = referenceSkeleton()): PoseMap {
  return motionKind === 'rig' ? poseMap(pageRest, 'rig', smplhRest, 'smplh') : poseMap(smplhRest, 'smplh', smplhRest, 'smplh');
}
