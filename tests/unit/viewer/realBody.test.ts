import fs from 'node:fs';
import { describe, expect, it } from 'vitest';
import { Vector3 } from 'three';
import { parseBodyAsset } from '../../../src/core/bodyAsset';
import { FRAME_DIM } from '../../../src/core/frame';
import { SkinnedBody } from '../../../src/viewer/SkinnedBody';

const PATH = 'public/models/body.bin';

/** The shipped body asset in the viewer's standing rest pose: upright, on the floor, facing -Y. */
describe.skipIf(!fs.existsSync(PATH))('SkinnedBody with public/models/body.bin', () => {
  it('stands on the floor, upright, facing world -Y, about 1.5-1.9 m tall', () => {
    const body = parseBodyAsset(new Uint8Array(fs.readFileSync(PATH)));
    const sb = new SkinnedBody(body);
    sb.applyFrame(sb.standingRestFrame(new Float32Array(FRAME_DIM)), 0);
    sb.mesh.updateMatrixWorld(true);
    sb.mesh.skeleton.update();
    const v = new Vector3();
    const N = body.positions.length / 3;
    let minZ = Infinity, maxZ = -Infinity, sumY = 0;
    for (let i = 0; i < N; i++) {
      sb.mesh.getVertexPosition(i, v);
      minZ = Math.min(minZ, v.z); maxZ = Math.max(maxZ, v.z); sumY += v.y;
    }
    expect(Math.abs(minZ)).toBeLessThan(1e-4);
    expect(maxZ).toBeGreaterThan(1.5);
    expect(maxZ).toBeLessThan(1.9);
    const toe = sb.jointPosition(10, new Vector3()), ankle = sb.jointPosition(7, new Vector3());
    expect(toe.y).toBeLessThan(ankle.y - 0.05); // feet point to -Y
    const lw = sb.jointPosition(20, new Vector3());
    expect(lw.x).toBeGreaterThan(0.4); // T-pose: left wrist far out at +X
    console.log(`body ${body.name}: ${N} vertices, height ${maxZ.toFixed(3)} m, pelvis height ${(-sb.restMinY).toFixed(3)} m, mean y ${(sumY / N).toFixed(3)}`);
  });
});
