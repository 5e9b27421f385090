import fs from 'node:fs';
import { describe, expect, it } from 'vitest';
import { Quaternion, Vector3 } from 'three';
import { parseBodyAsset } from '../../../src/core/bodyAsset';
import { FRAME_DIM } from '../../../src/core/frame';
import { motionJointPositions } from '../../../src/core/kinematics';
import { smplhMap } from '../../../src/core/motionExport';
import { pelvisOverSoles } from '../../../src/core/body';
import { mapFrames, withGroundLift } from '../../../src/core/restFrames';
import { PARENTS } from '../../../src/core/skeleton';
import { referenceSkeleton } from '../../../src/core/smplhReference';
import { SkinnedBody } from '../../../src/viewer/SkinnedBody';
import { tinyBody } from '../core/tinyBody';
import { randomFrames } from './randomFrames';

const BODY = 'public/models/body.bin';

describe('SkinnedBody with a pose map (a user SMPL-H body under the rig motion)', () => {
  const rig = fs.existsSync(BODY) ? parseBodyAsset(new Uint8Array(fs.readFileSync(BODY))).restJoints : referenceSkeleton(1.6);
  const smplh = { ...tinyBody(3), restJoints: referenceSkeleton() };
  smplh.poseMap = smplhMap(rig, 'rig', smplh.restJoints);

  it('poses its bones exactly as the mapped frames (the NPZ export) say, frame and blend', () => {
    const sb = new SkinnedBody(smplh);
    const frames = randomFrames(3, 9);
    const want = motionJointPositions({ parents: PARENTS as Int32Array, restJoints: smplh.restJoints }, mapFrames(smplh.poseMap!, frames));
    const v = new Vector3();
    let worst = 0;
    for (let t = 0; t < 3; t++) {
      if (t === 1) sb.applyBlend(frames, 0, 1, 1); else sb.applyFrame(frames, t);
      sb.mesh.updateMatrixWorld(true);
      for (let j = 0; j < 52; j++) {
        sb.jointPosition(j, v);
        const o = (t * 52 + j) * 3;
        worst = Math.max(worst, Math.abs(v.x - want[o]), Math.abs(v.y - want[o + 1]), Math.abs(v.z - want[o + 2]));
      }
    }
    expect(worst).toBeLessThan(1e-5);
  });

  it('still stands in its own rest pose (identity rotations) when no motion plays', () => {
    const sb = new SkinnedBody(smplh);
    const f = sb.standingRestFrame(new Float32Array(FRAME_DIM));
    sb.applyFrame(f, 0);
    for (let j = 1; j < 52; j++) expect(Math.abs(sb.bones[j].quaternion.w)).toBeGreaterThan(1 - 1e-6);
    expect(Math.abs(sb.bones[0].quaternion.angleTo(new Quaternion().setFromAxisAngle(new Vector3(1, 0, 0), Math.PI / 2)))).toBeLessThan(1e-5);
  });

  it('with its ground lift, stands its soles on the floor where the rig stands its own (viewer and NPZ)', () => {
    if (!fs.existsSync(BODY)) return; // (needs the rig's mesh: its soles)
    const rigBody = parseBodyAsset(new Uint8Array(fs.readFileSync(BODY)));
    // a 1.82 m SMPL-H-layout body whose mesh is a vertex at every joint and a sole 8 cm below each ankle
    const J = referenceSkeleton(1.82);
    const tall = { ...tinyBody(5, 54), restJoints: J };
    const pos = new Float32Array(54 * 3), idx = new Uint16Array(54 * 4), w = new Float32Array(54 * 4);
    for (let v = 0; v < 54; v++) {
      const j = v < 52 ? v : 7 + (v - 52); // 52, 53: the soles under the left and right ankles
      pos.set([J[3 * j], J[3 * j + 1] - (v < 52 ? 0 : 0.08), J[3 * j + 2]], 3 * v);
      idx[4 * v] = j; w[4 * v] = 1;
    }
    Object.assign(tall, { positions: pos, skinIndices: idx, skinWeights: w });
    const plain = smplhMap(rigBody.restJoints, 'rig', J);
    const lifted = withGroundLift(plain, rigBody, tall);
    // the rig standing with its lowest vertex on the floor (what finishing's ground stage aims at)
    const stand = new SkinnedBody(rigBody).standingRestFrame(new Float32Array(FRAME_DIM));
    const soleZ = (m: typeof plain) => motionJointPositions({ parents: PARENTS as Int32Array, restJoints: J }, mapFrames(m, stand))[2] - pelvisOverSoles(tall, 'test');
    const without = soleZ(plain), withLift = soleZ(lifted);
    console.log(`1.82 m body's soles under the rig's standing frame: ${(100 * without).toFixed(2)} cm mapped by leg length alone, ${(100 * withLift).toFixed(3)} cm with the ground lift (${(100 * lifted.lift!).toFixed(2)} cm)`);
    expect(Math.abs(without)).toBeGreaterThan(0.01); // the mismatch the lift is for (the check can fail)
    expect(Math.abs(withLift)).toBeLessThan(1e-4);
    // the viewer poses the same: its pelvis stands at the mapped height, and its own standing rest frame
    // (mapped back through the inverse, lift included) puts the pelvis there too
    const sb = new SkinnedBody({ ...tall, poseMap: lifted });
    const v = new Vector3();
    sb.applyFrame(stand, 0); sb.mesh.updateMatrixWorld(true); sb.jointPosition(0, v);
    expect(Math.abs(v.z - pelvisOverSoles(tall, 'test'))).toBeLessThan(1e-4);
    sb.applyFrame(sb.standingRestFrame(new Float32Array(FRAME_DIM)), 0); sb.mesh.updateMatrixWorld(true); sb.jointPosition(0, v);
    expect(Math.abs(v.z - pelvisOverSoles(tall, 'test'))).toBeLessThan(1e-4);
  });
});
