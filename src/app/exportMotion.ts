/**
 * Export of the generated motion: GLB (skinned body + animation, via three's GLTFExporter), BVH of
 * the SMPL-H skeleton (core/exportBvh), AMASS-style npz (core/amass). Loaded on demand.
 */
import { AnimationClip, Group, Quaternion, QuaternionKeyframeTrack, VectorKeyframeTrack } from 'three';
import { GLTFExporter } from 'three/examples/jsm/exporters/GLTFExporter.js';
import { writeAmassNpz } from '../core/amass';
import type { Body } from '../core/body';
import { exportBvh } from '../core/exportBvh';
import { JOINT_NAMES, PARENTS } from '../core/skeleton';
import type { Timeline } from '../core/timeline';
import { SkinnedBody } from '../viewer/SkinnedBody';
import { quaternionFrom6d } from '../viewer/quaternionFrom6d';

const FPS = 20;

function fileBase(t: Timeline): string {
  const labels = t.segments.slice(0, 6).map((s) => s.label.replace(/[^A-Za-z0-9]+/g, '-')).join('_');
  return `multiact_${labels || 'motion'}`;
}

function download(data: BlobPart, name: string, type: string): void {
  const url = URL.createObjectURL(new Blob([data], { type }));
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  a.style.display = 'none';
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

/** The skinned body under a Z-up -> Y-up root, and one clip with every frame. */
export function buildAnimatedScene(body: Body, frames: Float32Array): { root: Group; clip: AnimationClip } {
  const sb = new SkinnedBody(body);
  const root = new Group();
  root.name = 'multiact';
  root.rotation.x = -Math.PI / 2; // the contracts' Z-up world in glTF's Y-up
  root.add(sb.mesh);
  const T = frames.length / 315;
  const times = new Float32Array(T);
  for (let t = 0; t < T; t++) times[t] = t / FPS;
  const q = new Quaternion();
  const prev = new Quaternion();
  const tracks = [];
  for (let j = 0; j < sb.bones.length; j++) {
    const values = new Float32Array(4 * T);
    for (let t = 0; t < T; t++) {
      quaternionFrom6d(frames, t * 315 + 6 * j, q);
      if (t > 0 && q.dot(prev.fromArray(values, 4 * (t - 1))) < 0) q.set(-q.x, -q.y, -q.z, -q.w); // no sign flips
      q.toArray(values, 4 * t);
    }
    tracks.push(new QuaternionKeyframeTrack(`${sb.bones[j].name}.quaternion`, times, values));
  }
  const J = body.restJoints;
  const pos = new Float32Array(3 * T);
  for (let t = 0; t < T; t++) for (let c = 0; c < 3; c++) pos[3 * t + c] = J[c] + frames[t * 315 + 312 + c];
  tracks.push(new VectorKeyframeTrack(`${sb.bones[0].name}.position`, times, pos));
  return { root, clip: new AnimationClip('multiact', (T - 1) / FPS, tracks) };
}

export async function glbBytes(body: Body, frames: Float32Array): Promise<ArrayBuffer> {
  const { root, clip } = buildAnimatedScene(body, frames);
  const out = await new GLTFExporter().parseAsync(root, { binary: true, animations: [clip] });
  if (!(out instanceof ArrayBuffer)) throw new Error('exportMotion: GLTFExporter did not return binary glTF');
  return out;
}

/** Exports and downloads; returns the file name. */
export async function exportMotion(kind: 'glb' | 'bvh' | 'npz', frames: Float32Array, body: Body | null, t: Timeline): Promise<string> {
  const base = fileBase(t);
  if (kind === 'glb') {
    if (!body) throw new Error('exportMotion: GLB needs the body, which did not load');
    download(await glbBytes(body, frames), `${base}.glb`, 'model/gltf-binary');
    return `${base}.glb`;
  }
  if (kind === 'bvh') {
    const skel = body
      ? { jointNames: JOINT_NAMES, parents: body.parents, restJoints: body.restJoints }
      : null;
    if (!skel) throw new Error('exportMotion: BVH needs the body rest joints, which did not load');
    download(exportBvh(skel, frames, FPS), `${base}.bvh`, 'text/plain');
    return `${base}.bvh`;
  }
  download(writeAmassNpz({ fps: FPS, numFrames: frames.length / 315, frames }).slice(), `${base}.npz`, 'application/octet-stream');
  return `${base}.npz`;
}
