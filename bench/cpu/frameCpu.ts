/**
 * CPU time per rendered frame of the pose pipeline, on the real body asset and a motion:
 * - fk:        core forwardKinematics of one 315-d frame (src/core/kinematics.ts)
 * - bones:     the viewer's bone update: SkinnedBody.applyFrame + updateMatrixWorld + skeleton.update
 *              (bone matrices for three.js' GPU skinning; src/viewer/SkinnedBody.ts)
 * - cpu_skin:  core CPU skinning of every vertex (src/core/skinning.ts skinVertices), which the viewer
 *              leaves to the GPU; listed for scale.
 * Built for Node by bench/run.mjs (vite build --ssr) and run there.
 */
import { parseBodyAsset } from '../../src/core/bodyAsset';
import { forwardKinematics } from '../../src/core/kinematics';
import { skinVertices } from '../../src/core/skinning';
import { SkinnedBody } from '../../src/viewer/SkinnedBody';

export interface FrameCpu { frames: number; passes: number; us_per_frame: Record<string, { median: number; min: number; max: number }> }

function stats(xs: number[]): { median: number; min: number; max: number } {
  const s = [...xs].sort((a, b) => a - b);
  return { median: s[s.length >> 1], min: s[0], max: s[s.length - 1] };
}

export function frameCpu(bodyBytes: Uint8Array, frames: Float32Array, passes = 7, now = () => performance.now()): FrameCpu {
  const body = parseBodyAsset(bodyBytes);
  const T = frames.length / 315;
  const skel = { parents: body.parents, restJoints: body.restJoints };
  const rot = new Float32Array(52 * 9), pos = new Float32Array(52 * 3);
  const verts = new Float32Array(body.positions.length);
  const sb = new SkinnedBody(body);
  const jobs: Record<string, (t: number) => void> = {
    fk: (t) => forwardKinematics(skel, frames, t * 315, rot, pos),
    bones: (t) => { sb.applyFrame(frames, t); sb.mesh.updateMatrixWorld(true); sb.mesh.skeleton.update(); },
    cpu_skin: (t) => { forwardKinematics(skel, frames, t * 315, rot, pos); skinVertices(body, rot, pos, verts); },
  };
  const out: FrameCpu['us_per_frame'] = {};
  for (const [name, job] of Object.entries(jobs)) {
    for (let t = 0; t < T; t++) job(t); // warm-up pass
    const per: number[] = [];
    for (let p = 0; p < passes; p++) {
      const t0 = now();
      for (let t = 0; t < T; t++) job(t);
      per.push(((now() - t0) * 1e3) / T);
    }
    out[name] = stats(per);
  }
  return { frames: T, passes, us_per_frame: out };
}
