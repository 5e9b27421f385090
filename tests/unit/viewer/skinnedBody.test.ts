import { describe, expect, it } from 'vitest';
import { Vector3 } from 'three';
import { axisAngleToFrame, FRAME_DIM } from '../../../src/core/frame';
import { forwardKinematics } from '../../../src/core/kinematics';
import { skinVertices } from '../../../src/core/skinning';
import { SkinnedBody } from '../../../src/viewer/SkinnedBody';
import { randomFrames } from './randomFrames';
import { showFrame, worstVertexError } from './skinnedParity';
import { stickBody } from './stickBody';

describe('SkinnedBody', () => {
  const body = stickBody();

  it('bone world positions equal the contract FK', () => {
    const sb = new SkinnedBody(body);
    const frames = randomFrames(5, 7);
    const rot = new Float64Array(52 * 9), pos = new Float64Array(52 * 3);
    const v = new Vector3();
    let worst = 0;
    for (let f = 0; f < 5; f++) {
      showFrame(sb, frames, f);
      forwardKinematics(body, frames, f * FRAME_DIM, rot, pos);
      for (let j = 0; j < 52; j++) {
        sb.jointPosition(j, v);
        worst = Math.max(worst, Math.abs(v.x - pos[3 * j]), Math.abs(v.y - pos[3 * j + 1]), Math.abs(v.z - pos[3 * j + 2]));
      }
    }
    expect(worst).toBeLessThan(1e-5);
  });

  it('three.js skinning of every vertex equals the core LBS reference', () => {
    const sb = new SkinnedBody(body);
    const frames = randomFrames(3, 11);
    const rot = new Float64Array(52 * 9), pos = new Float64Array(52 * 3);
    const N = body.positions.length / 3;
    const ref = new Float64Array(3 * N);
    let worst = 0;
    for (let f = 0; f < 3; f++) {
      showFrame(sb, frames, f);
      forwardKinematics(body, frames, f * FRAME_DIM, rot, pos);
      skinVertices(body, rot, pos, ref);
      worst = Math.max(worst, worstVertexError(sb, ref));
    }
    expect(worst).toBeLessThan(1e-5);
  });

  it('standing rest frame: feet on z = 0, upright (head up +Z), facing world -Y', () => {
    const sb = new SkinnedBody(body);
    const frame = sb.standingRestFrame(new Float32Array(FRAME_DIM));
    const rot = new Float64Array(52 * 9), pos = new Float64Array(52 * 3);
    forwardKinematics(body, frame, 0, rot, pos);
    const N = body.positions.length / 3;
    const verts = new Float64Array(3 * N);
    skinVertices(body, rot, pos, verts);
    let minZ = Infinity;
    for (let i = 0; i < N; i++) minZ = Math.min(minZ, verts[3 * i + 2]);
    expect(Math.abs(minZ)).toBeLessThan(1e-6);
    expect(pos[3 * 15 + 2]).toBeGreaterThan(pos[2] + 0.4); // head above pelvis
    // The feet point forward (+Z in the body frame): in the world they must point to -Y.
    expect(pos[3 * 10 + 1]).toBeLessThan(pos[3 * 7 + 1] - 0.05);
    // Facing -Y with Z up, the body's left is up x forward = +X: the left wrist must be at world +X.
    expect(pos[3 * 20]).toBeGreaterThan(0.5);
    expect(Math.hypot(pos[0], pos[1])).toBeLessThan(1e-6); // pelvis above the origin
  });

  it('blend at t=0.5 halves a rotation and averages translation', () => {
    const sb = new SkinnedBody(body);
    const frames = new Float32Array(2 * FRAME_DIM);
    const poses = new Float64Array(156), trans = new Float64Array(3);
    axisAngleToFrame(poses, 0, trans, 0, frames, 0);
    poses[3 * 18 + 2] = 1.0; trans[0] = 2; // left elbow 1 rad about z
    axisAngleToFrame(poses, 0, trans, 0, frames, FRAME_DIM);
    sb.applyBlend(frames, 0, 1, 0.5);
    const q = sb.bones[18].quaternion;
    expect(2 * Math.acos(Math.min(1, Math.abs(q.w)))).toBeCloseTo(0.5, 5);
    expect(q.z).toBeGreaterThan(0);
    expect(sb.bones[0].position.x - body.restJoints[0]).toBeCloseTo(1, 5);
  });

  it('rejects a malformed body with a message naming the field', () => {
    const bad = { ...body, skinIndices: body.skinIndices.slice(0, 8) };
    expect(() => new SkinnedBody(bad)).toThrow(/SkinnedBody: skinIndices length 8/);
    const badParents = { ...body, parents: Int32Array.from(body.parents, (p, j) => (j === 5 ? 30 : p)) };
    expect(() => new SkinnedBody(badParents)).toThrow(/SkinnedBody: parent of joint 5 is 30/);
  });
});
