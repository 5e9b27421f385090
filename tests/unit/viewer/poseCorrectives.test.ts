import { describe, expect, it } from 'vitest';
import { type BufferAttribute, Vector3 } from 'three';
import { type Body, POSEDIRS_FEATURES } from '../../../src/core/body';
import { FRAME_DIM } from '../../../src/core/frame';
import { forwardKinematics } from '../../../src/core/kinematics';
import { skinVertices } from '../../../src/core/skinning';
import { SkinnedBody } from '../../../src/viewer/SkinnedBody';
import { lcg, randomFrames } from './randomFrames';
import { showFrame, worstVertexError } from './skinnedParity';
import { stickBody } from './stickBody';

/** The stick body with random posedirs (entries within +-5 mm per unit feature). */
function bodyWithDirs(seed: number): Body {
  const body = stickBody();
  const rnd = lcg(seed);
  const D = new Float32Array(body.positions.length * POSEDIRS_FEATURES);
  for (let i = 0; i < D.length; i++) D[i] = rnd() * 0.01;
  return { ...body, posedirs: D };
}

describe('PoseCorrectives (SMPL-H posedirs in the viewer)', () => {
  it('three.js skinning with posedirs equals the core reference and differs from plain LBS', () => {
    const body = bodyWithDirs(3);
    const { posedirs: _, ...plain } = body;
    const sb = new SkinnedBody(body);
    expect(sb.correctives).not.toBeNull();
    const frames = randomFrames(4, 21);
    const rot = new Float64Array(52 * 9), pos = new Float64Array(52 * 3);
    const N = body.positions.length / 3;
    const ref = new Float64Array(3 * N), lbs = new Float64Array(3 * N);
    let worst = 0, apart = Infinity;
    for (let f = 0; f < 4; f++) {
      showFrame(sb, frames, f);
      forwardKinematics(body, frames, f * FRAME_DIM, rot, pos);
      skinVertices(body, rot, pos, ref);
      skinVertices(plain as Body, rot, pos, lbs);
      worst = Math.max(worst, worstVertexError(sb, ref));
      apart = Math.min(apart, worstVertexError(sb, lbs));
    }
    console.log(`posedirs parity: worst ${worst.toExponential(2)} m vs core; nearest frame differs from plain LBS by ${apart.toExponential(2)} m`);
    expect(sb.correctives!.activeCount).toBe(POSEDIRS_FEATURES);
    expect(worst).toBeLessThan(1e-5);
    expect(apart).toBeGreaterThan(1e-3);
  });

  it('an interpolated pose matches the core reference of the same bone rotations', () => {
    const body = bodyWithDirs(5);
    const sb = new SkinnedBody(body);
    const frames = randomFrames(2, 8);
    sb.applyBlend(frames, 0, 1, 0.37);
    sb.mesh.updateMatrixWorld(true);
    sb.mesh.skeleton.update();
    // The reference: FK of the blended bones written back as a frame (rotation matrices' first two rows).
    const frame = new Float32Array(FRAME_DIM);
    const e = sb.mesh.matrixWorld.clone().invert();
    const m = new Vector3();
    for (let j = 0; j < 52; j++) {
      const q = sb.bones[j].quaternion;
      const r0 = new Vector3(1, 0, 0).applyQuaternion(q), r1 = new Vector3(0, 1, 0).applyQuaternion(q), r2 = new Vector3(0, 0, 1).applyQuaternion(q);
      // Row-major R: row 0 = (r0.x, r1.x, r2.x), row 1 = (r0.y, r1.y, r2.y).
      frame.set([r0.x, r1.x, r2.x, r0.y, r1.y, r2.y], 6 * j);
    }
    m.copy(sb.bones[0].position).applyMatrix4(e);
    frame.set([m.x - body.restJoints[0], m.y - body.restJoints[1], m.z - body.restJoints[2]], 312);
    const rot = new Float64Array(52 * 9), pos = new Float64Array(52 * 3);
    const ref = new Float64Array(body.positions.length);
    forwardKinematics(body, frame, 0, rot, pos);
    skinVertices(body, rot, pos, ref);
    expect(worstVertexError(sb, ref)).toBeLessThan(1e-5);
  });

  it('back at rest the position attribute is the rest mesh again, and is then left alone', () => {
    const body = bodyWithDirs(9);
    const sb = new SkinnedBody(body);
    const attr = sb.mesh.geometry.getAttribute('position') as BufferAttribute;
    const frames = randomFrames(1, 4);
    const v0 = attr.version;
    sb.applyFrame(frames, 0);
    expect(attr.version).toBeGreaterThan(v0);
    let moved = 0;
    for (let i = 0; i < body.positions.length; i++) moved = Math.max(moved, Math.abs(attr.array[i] - body.positions[i]));
    expect(moved).toBeGreaterThan(1e-3);
    sb.setRestPose();
    expect(sb.correctives!.activeCount).toBe(0);
    expect(Array.from(attr.array)).toEqual(Array.from(body.positions));
    const v1 = attr.version;
    sb.setRestPose(0.1, 0, 0);
    sb.applyFrame(sb.standingRestFrame(new Float32Array(FRAME_DIM)), 0);
    expect(attr.version).toBe(v1); // features all zero: no write, no upload
  });

  it('a body without posedirs gets no corrective pass', () => {
    const sb = new SkinnedBody(stickBody());
    expect(sb.correctives).toBeNull();
  });
});
