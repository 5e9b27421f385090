import fs from 'node:fs';
import { describe, expect, it } from 'vitest';
import { Quaternion, Vector3 } from 'three';
import { parseBodyAsset } from '../../../src/core/bodyAsset';
import { FRAME_DIM } from '../../../src/core/frame';
import { motionJointPositions } from '../../../src/core/kinematics';
import { smplhMap } from '../../../src/core/motionExport';
import { mapFrames } from '../../../src/core/restFrames';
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
});
