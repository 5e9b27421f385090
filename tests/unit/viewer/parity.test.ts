import { createHash } from 'node:crypto';
import fs from 'node:fs';
import { describe, expect, it } from 'vitest';
import { Quaternion, Vector3 } from 'three';
import { parseBodyAsset } from '../../../src/core/bodyAsset';
import { SkinnedBody } from '../../../src/viewer/SkinnedBody';
import { quaternionFrom6d } from '../../../src/viewer/quaternionFrom6d';

/** The viewer's three.js path against the Python-written shared test vectors (docs/contracts.md). */
describe('viewer parity with tests/fixtures', () => {
  it('quaternionFrom6d matches rotations.json (rot6d and raw 6D inputs)', () => {
    const f = JSON.parse(fs.readFileSync('tests/fixtures/rotations.json', 'utf8'));
    const q = new Quaternion();
    let worst = 0;
    for (let i = 0; i < f.n; i++) {
      quaternionFrom6d(Float32Array.from(f.rot6d[i]), 0, q);
      const [w, x, y, z] = f.quat[i];
      const s = Math.sign(q.w * w + q.x * x + q.y * y + q.z * z) || 1; // q and -q are one rotation
      worst = Math.max(worst, Math.abs(s * q.w - w), Math.abs(s * q.x - x), Math.abs(s * q.y - y), Math.abs(s * q.z - z));
      // Un-normalised 6D: compare the rotated basis with rot6d_raw_matrix (row-major, v' = R v).
      quaternionFrom6d(Float64Array.from(f.rot6d_raw[i]), 0, q);
      const m = f.rot6d_raw_matrix[i];
      for (let c = 0; c < 3; c++) {
        const e = new Vector3(c === 0 ? 1 : 0, c === 1 ? 1 : 0, c === 2 ? 1 : 0).applyQuaternion(q);
        worst = Math.max(worst, Math.abs(e.x - m[c]), Math.abs(e.y - m[3 + c]), Math.abs(e.z - m[6 + c]));
      }
    }
    expect(worst).toBeLessThan(1e-5);
  });

  const bodyPath = 'public/models/body.bin';
  const fk = JSON.parse(fs.readFileSync('tests/fixtures/fk_skin.json', 'utf8'));
  const bytes = fs.existsSync(bodyPath) ? fs.readFileSync(bodyPath) : null;
  const sameBody = bytes !== null && createHash('sha256').update(bytes).digest('hex') === fk.body_sha256;

  it.skipIf(!sameBody)('three.js skinning of body.bin matches fk_skin.json joints and vertices', () => {
    const body = parseBodyAsset(new Uint8Array(bytes!));
    const sb = new SkinnedBody(body);
    const v = new Vector3();
    let worstJ = 0, worstV = 0;
    fk.frames.forEach((frame: number[], k: number) => {
      sb.applyFrame(Float32Array.from(frame), 0);
      sb.mesh.updateMatrixWorld(true);
      sb.mesh.skeleton.update();
      for (let j = 0; j < 52; j++) {
        sb.jointPosition(j, v);
        const r = fk.joints[k][j];
        worstJ = Math.max(worstJ, Math.abs(v.x - r[0]), Math.abs(v.y - r[1]), Math.abs(v.z - r[2]));
      }
      fk.vertex_ids.forEach((id: number, m: number) => {
        sb.mesh.getVertexPosition(id, v);
        const r = fk.vertices[k][m];
        worstV = Math.max(worstV, Math.abs(v.x - r[0]), Math.abs(v.y - r[1]), Math.abs(v.z - r[2]));
      });
    });
    console.log(`fk_skin parity: joints ${worstJ.toExponential(2)} m, vertices ${worstV.toExponential(2)} m`);
    expect(worstJ).toBeLessThan(1e-5);
    expect(worstV).toBeLessThan(1e-5);
  });
});
