import type { BufferAttribute, Quaternion } from 'three';
import { POSEDIRS_FEATURES, type Body } from '../core/body';
import { poseFeatures } from '../core/skinning';

/**
 * SMPL-H pose correctives for the GPU-skinned viewer body. Before linear blend skinning, the
 * rest vertices are offset by posedirs . vec(R_j - I) over joints 1..51 (R_j local, row-major),
 * exactly as the CPU reference src/core/skinning.ts does: the same features (its `poseFeatures`),
 * the same posedirs layout (row-major [N*3, 459]) and the same cut of near-zero features. The
 * offset rest positions are written into the mesh's position attribute; three.js then skins them
 * on the GPU. Normals are left as they are (rest normals); nothing else is recomputed.
 *
 * No allocation per frame: every scratch array is made once here.
 */
export class PoseCorrectives {
  private readonly dirs: Float32Array;
  private readonly rest: Float32Array;
  private readonly parents: Int32Array;
  private readonly attr: BufferAttribute;
  private readonly out: Float32Array;
  /** World rotations (52*9, row-major) composed from the bones' local quaternions. */
  private readonly worldRot: Float64Array;
  private readonly features = new Float64Array(POSEDIRS_FEATURES);
  private readonly active = new Int32Array(POSEDIRS_FEATURES);
  private readonly local = new Float64Array(9);
  /** Number of pose features above the cut in the last update (0: the rest shape was written). */
  activeCount = 0;

  /** Whether the attribute currently holds offset (non-rest) positions. */
  private applied = false;

  constructor(body: Body, position: BufferAttribute) {
    if (!body.posedirs) throw new Error('PoseCorrectives: the body has no posedirs');
    const N = body.positions.length / 3;
    if (body.posedirs.length !== 3 * N * POSEDIRS_FEATURES) {
      throw new Error(`PoseCorrectives: posedirs length ${body.posedirs.length}, expected ${3 * N} x ${POSEDIRS_FEATURES}`);
    }
    if (!(position.array instanceof Float32Array) || position.array.length !== 3 * N || position.itemSize !== 3) {
      throw new Error(`PoseCorrectives: position attribute must be a Float32Array of ${N} x 3`);
    }
    if (9 * (body.parents.length - 1) !== POSEDIRS_FEATURES) {
      throw new Error(`PoseCorrectives: ${body.parents.length} joints give ${9 * (body.parents.length - 1)} features, posedirs has ${POSEDIRS_FEATURES}`);
    }
    this.dirs = body.posedirs;
    this.rest = body.positions;
    this.parents = body.parents;
    this.attr = position;
    this.out = position.array;
    this.worldRot = new Float64Array(9 * body.parents.length);
  }

  /**
   * Recomputes the corrective offsets for the local joint rotations `q` (one per joint, the bones'
   * quaternions) and writes rest + offsets into the position attribute. At rest (all features
   * zero) it writes the rest positions once and then does nothing.
   */
  update(q: ReadonlyArray<{ quaternion: Quaternion }>): void {
    const n = this.parents.length;
    if (q.length < n) throw new Error(`PoseCorrectives.update: ${q.length} bones for ${n} joints`);
    const G = this.worldRot, R = this.local, P = this.parents;
    for (let j = 0; j < n; j++) {
      quatToRowMajor(q[j].quaternion, R);
      const g = 9 * j, p = P[j];
      if (p < 0) { for (let k = 0; k < 9; k++) G[g + k] = R[k]; continue; }
      const a = 9 * p;
      for (let r = 0; r < 3; r++) {
        const p0 = G[a + 3 * r], p1 = G[a + 3 * r + 1], p2 = G[a + 3 * r + 2];
        for (let c = 0; c < 3; c++) G[g + 3 * r + c] = p0 * R[c] + p1 * R[3 + c] + p2 * R[6 + c];
      }
    }
    const f = this.features, act = this.active;
    poseFeatures(P, G, f);
    let m = 0;
    for (let k = 0; k < POSEDIRS_FEATURES; k++) if (Math.abs(f[k]) > 1e-7) act[m++] = k; // as skinning.ts
    this.activeCount = m;
    const out = this.out, rest = this.rest;
    if (m === 0) {
      if (this.applied) {
        out.set(rest);
        this.attr.needsUpdate = true;
        this.applied = false;
      }
      return;
    }
    const D = this.dirs, F = POSEDIRS_FEATURES, rows = out.length;
    if (m === F) {
      // Every feature active (any general pose): a contiguous dot product per row, no gather.
      for (let r = 0; r < rows; r++) {
        const b = r * F;
        let d0 = 0, d1 = 0, d2 = 0;
        for (let k = 0; k < F; k += 3) { // F = 459 = 3 * 153
          d0 += D[b + k] * f[k]; d1 += D[b + k + 1] * f[k + 1]; d2 += D[b + k + 2] * f[k + 2];
        }
        out[r] = rest[r] + (d0 + d1 + d2);
      }
    } else {
      for (let r = 0; r < rows; r++) {
        const b = r * F;
        let d = 0;
        for (let i = 0; i < m; i++) { const k = act[i]; d += D[b + k] * f[k]; }
        out[r] = rest[r] + d;
      }
    }
    this.attr.needsUpdate = true;
    this.applied = true;
  }
}

/** Unit quaternion -> rotation matrix, row-major, v' = R v (three.js convention). */
function quatToRowMajor(q: Quaternion, out: Float64Array): void {
  const x = q.x, y = q.y, z = q.z, w = q.w;
  const n2 = x * x + y * y + z * z + w * w;
  const s = n2 > 0 ? 2 / n2 : 0;
  const xx = x * x * s, yy = y * y * s, zz = z * z * s;
  const xy = x * y * s, xz = x * z * s, yz = y * z * s, wx = w * x * s, wy = w * y * s, wz = w * z * s;
  out[0] = 1 - yy - zz; out[1] = xy - wz; out[2] = xz + wy;
  out[3] = xy + wz; out[4] = 1 - xx - zz; out[5] = yz - wx;
  out[6] = xz - wy; out[7] = yz + wx; out[8] = 1 - xx - yy;
}
