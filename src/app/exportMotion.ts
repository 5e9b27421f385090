/**
 * Export of the shown motion as the export dialog asks (core/motionExport): GLB (core/gltf, the
 * shown body with one animation for the range and one per chip), BVH (core/exportBvh, in cm or m),
 * or NPZ in the AMASS SMPL-H layout (core/amass, poses on SMPL-H's rest frames via core/restFrames).
 * Loaded on demand.
 */
import { writeAmassNpz } from '../core/amass';
import type { Body } from '../core/body';
import { exportBvh } from '../core/exportBvh';
import { writeGlb } from '../core/gltf';
import {
  type ChipSpan, type ExportClip, type ExportOptions, exportFileName, prepareExport, smplhMap,
} from '../core/motionExport';
import { mapFrames, type RestFrameKind } from '../core/restFrames';
import { referenceSkeleton } from '../core/smplhReference';

const FPS = 20;

export interface ExportRequest {
  opts: ExportOptions;
  /** The page's motion (20 fps, in the page's rest frames). */
  frames: Float32Array;
  chips: readonly ChipSpan[];
  /** Indices of the selected chips (range 'selected'). */
  selected: readonly number[];
  /** The body shown (it may carry a pose map: a user's SMPL-H body). */
  body: Body | null;
  /** Rest joints the page's motion was made for (the bundle's body). */
  motionRest: Float32Array | null;
  motionKind: RestFrameKind;
}

export interface ExportResult {
  name: string;
  bytes: Uint8Array | string;
  type: string;
  frames: number;
  clips: ExportClip[];
}

/** Builds the file (no download): pure apart from the writers it calls. */
export function buildExport(req: ExportRequest): ExportResult {
  const { opts, body } = req;
  const prep = prepareExport(req.frames, FPS, req.chips, req.selected, opts);
  const name = exportFileName(prep, opts, req.chips.length);
  const m = prep.motion;
  if (opts.format === 'npz') {
    const rest = req.motionRest ?? body?.restJoints;
    if (!rest) throw new Error('exportMotion: NPZ needs the rest joints of the body the motion was made for, which did not load');
    // a user's SMPL-H body (it carries a pose map) is the target; else the anthropometric reference
    const target = body?.poseMap ? body.restJoints : referenceSkeleton();
    // (with the shown body's ground lift, so the file stands where the page shows it)
    const map = smplhMap(rest, req.motionKind, target);
    const frames = mapFrames(body?.poseMap ? { ...map, lift: body.poseMap.lift } : map, m.frames);
    const bytes = writeAmassNpz({ fps: m.fps, numFrames: m.numFrames, frames });
    return { name, bytes, type: 'application/octet-stream', frames: m.numFrames, clips: prep.clips };
  }
  if (!body) throw new Error(`exportMotion: ${opts.format.toUpperCase()} needs the body, which did not load`);
  const frames = body.poseMap ? mapFrames(body.poseMap, m.frames) : m.frames;
  if (opts.format === 'bvh') {
    const text = exportBvh({ jointNames: body.jointNames, parents: body.parents, restJoints: body.restJoints }, frames, m.fps, opts.bvhUnits);
    return { name, bytes: text, type: 'text/plain', frames: m.numFrames, clips: prep.clips };
  }
  const whole: ExportClip = { name: opts.range === 'selected' ? 'selection' : 'timeline', start: 0, end: m.numFrames };
  const labels = prep.chips.map((c) => c.label).join(', ');
  const bytes = writeGlb({ body, frames, fps: m.fps, clips: [whole, ...prep.clips], sceneName: `MultiAct: ${labels || 'motion'}` });
  return { name, bytes, type: 'model/gltf-binary', frames: m.numFrames, clips: [whole, ...prep.clips] };
}

function download(doc: Document, data: BlobPart, name: string, type: string): void {
  const url = URL.createObjectURL(new Blob([data], { type }));
  const a = doc.createElement('a');
  a.href = url;
  a.download = name;
  a.style.display = 'none';
  doc.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

/** Builds and downloads; returns what was written. */
export function exportMotion(doc: Document, req: ExportRequest): ExportResult {
  const r = buildExport(req);
  download(doc, typeof r.bytes === 'string' ? r.bytes : r.bytes.slice(), r.name, r.type);
  return r;
}
