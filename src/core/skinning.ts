/**
 * Linear blend skinning, CPU reference (docs/contracts.md):
 *   A_j = [G_j | p_j - G_j J_j]; v = sum_k w_k A_{i_k} [v_rest; 1].
 * With SMPL-H pose correctives (body.posedirs, [N*3, 459]) the rest vertex is first offset by
 * posedirs . vec(R_j - I) over joints 1..51 (R_j local, row-major), as SMPL does.
 */
import { type Body, INFLUENCES, POSEDIRS_FEATURES } from './body';
import type { Vec } from './rotations';

/**
 * Skinning transforms, 3x4 row-major (12 per joint), from world rotations (n*9) and positions (n*3).
 */
export function skinningMatrices(restJoints: Float32Array, worldRot: Vec, worldPos: Vec, out: Vec): Vec {
  const n = restJoints.length / 3;
  if (worldRot.length < 9 * n || worldPos.length < 3 * n || out.length < 12 * n) {
    throw new Error(
      `skinning.skinningMatrices: arrays too small for ${n} joints (rot ${worldRot.length}, pos ${worldPos.length}, out ${out.length})`,
    );
  }
  for (let j = 0; j < n; j++) {
    const r = 9 * j, o = 12 * j;
    const jx = restJoints[3 * j], jy = restJoints[3 * j + 1], jz = restJoints[3 * j + 2];
    for (let row = 0; row < 3; row++) {
      const g0 = worldRot[r + 3 * row], g1 = worldRot[r + 3 * row + 1], g2 = worldRot[r + 3 * row + 2];
      out[o + 4 * row] = g0;
      out[o + 4 * row + 1] = g1;
      out[o + 4 * row + 2] = g2;
      out[o + 4 * row + 3] = worldPos[3 * j + row] - (g0 * jx + g1 * jy + g2 * jz);
    }
  }
  return out;
}

/**
 * The same transforms as 4x4 column-major matrices (16 per joint), the layout three.js
 * `Matrix4.fromArray` and bone texture uploads use.
 */
export function skinningMatrices4x4(restJoints: Float32Array, worldRot: Vec, worldPos: Vec, out: Vec): Vec {
  const n = restJoints.length / 3;
  if (out.length < 16 * n) throw new Error(`skinning.skinningMatrices4x4: out length ${out.length} < ${16 * n}`);
  skinningMatrices(restJoints, worldRot, worldPos, scratchA(n));
  const A = scratch;
  for (let j = 0; j < n; j++) {
    const a = 12 * j, o = 16 * j;
    for (let c = 0; c < 4; c++) {
      out[o + 4 * c] = A[a + c];
      out[o + 4 * c + 1] = A[a + 4 + c];
      out[o + 4 * c + 2] = A[a + 8 + c];
      out[o + 4 * c + 3] = c === 3 ? 1 : 0;
    }
  }
  return out;
}

/**
 * Pose-corrective features vec(R_j - I) for joints 1..n-1 (local R_j = G_parent^T G_j), 9 each.
 */
export function poseFeatures(parents: Int32Array, worldRot: Vec, out: Vec): Vec {
  const n = parents.length;
  if (out.length < 9 * (n - 1)) throw new Error(`skinning.poseFeatures: out length ${out.length} < ${9 * (n - 1)}`);
  for (let j = 1; j < n; j++) {
    const p = 9 * parents[j], g = 9 * j, o = 9 * (j - 1);
    for (let r = 0; r < 3; r++) {
      for (let c = 0; c < 3; c++) {
        const v = worldRot[p + r] * worldRot[g + c] + worldRot[p + 3 + r] * worldRot[g + 3 + c]
          + worldRot[p + 6 + r] * worldRot[g + 6 + c];
        out[o + 3 * r + c] = v - (r === c ? 1 : 0);
      }
    }
  }
  return out;
}

let scratch = new Float64Array(52 * 12);
function scratchA(n: number): Float64Array {
  if (scratch.length < 12 * n) scratch = new Float64Array(12 * n);
  return scratch;
}
const features = new Float64Array(POSEDIRS_FEATURES);
/** Indices of the non-zero pose features (joints at rest contribute nothing). */
const active = new Int32Array(POSEDIRS_FEATURES);
let activeCount = 0;

function skinOne(body: Body, A: Float64Array, useDirs: boolean, v: number, out: Vec, o: number): void {
  const P = body.positions;
  let x = P[3 * v], y = P[3 * v + 1], z = P[3 * v + 2];
  if (useDirs) {
    const D = body.posedirs!;
    const F = POSEDIRS_FEATURES;
    let dx = 0, dy = 0, dz = 0;
    const bx = 3 * v * F, by = bx + F, bz = by + F;
    for (let i = 0; i < activeCount; i++) {
      const k = active[i], f = features[k];
      dx += D[bx + k] * f; dy += D[by + k] * f; dz += D[bz + k] * f;
    }
    x += dx; y += dy; z += dz;
  }
  let ox = 0, oy = 0, oz = 0;
  for (let k = 0; k < INFLUENCES; k++) {
    const w = body.skinWeights[INFLUENCES * v + k];
    if (w === 0) continue;
    const a = 12 * body.skinIndices[INFLUENCES * v + k];
    ox += w * (A[a] * x + A[a + 1] * y + A[a + 2] * z + A[a + 3]);
    oy += w * (A[a + 4] * x + A[a + 5] * y + A[a + 6] * z + A[a + 7]);
    oz += w * (A[a + 8] * x + A[a + 9] * y + A[a + 10] * z + A[a + 11]);
  }
  out[o] = ox; out[o + 1] = oy; out[o + 2] = oz;
}

function prepare(body: Body, worldRot: Vec, worldPos: Vec): boolean {
  const A = scratchA(body.parents.length);
  skinningMatrices(body.restJoints, worldRot, worldPos, A);
  const useDirs = body.posedirs !== undefined;
  if (useDirs) {
    poseFeatures(body.parents, worldRot, features);
    activeCount = 0;
    for (let k = 0; k < POSEDIRS_FEATURES; k++) if (Math.abs(features[k]) > 1e-7) active[activeCount++] = k; // float32 FK noise at rest
  }
  return useDirs;
}

/** Skins every vertex: out (3N) = world positions for the pose given by FK's worldRot/worldPos. */
export function skinVertices(body: Body, worldRot: Vec, worldPos: Vec, out: Vec): Vec {
  const N = body.positions.length / 3;
  if (out.length < 3 * N) throw new Error(`skinning.skinVertices: out length ${out.length} < 3 * ${N} vertices`);
  const useDirs = prepare(body, worldRot, worldPos);
  for (let v = 0; v < N; v++) skinOne(body, scratch, useDirs, v, out, 3 * v);
  return out;
}

/** Skins only the vertices `ids`: out (3M) = world positions of ids[0..M). */
export function skinVertexSubset(body: Body, worldRot: Vec, worldPos: Vec, ids: ArrayLike<number>, out: Vec): Vec {
  const N = body.positions.length / 3;
  if (out.length < 3 * ids.length) {
    throw new Error(`skinning.skinVertexSubset: out length ${out.length} < 3 * ${ids.length} ids`);
  }
  for (let i = 0; i < ids.length; i++) {
    const v = ids[i];
    if (!(Number.isInteger(v) && v >= 0 && v < N)) {
      throw new Error(`skinning.skinVertexSubset: ids[${i}] = ${v} is not a vertex index in [0, ${N})`);
    }
  }
  const useDirs = prepare(body, worldRot, worldPos);
  for (let i = 0; i < ids.length; i++) skinOne(body, scratch, useDirs, ids[i], out, 3 * i);
  return out;
}
