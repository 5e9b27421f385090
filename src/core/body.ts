/**
 * The skinned body every part renders and scores with (docs/contracts.md). Both the shipped body
 * asset (bodyAsset.ts) and a user's SMPL-H npz (smplh.ts) parse into it.
 */
import type { PoseMap } from './restFrames';
import { NUM_JOINTS } from './skeleton';

export const INFLUENCES = 4;
/** Pose-corrective features: 51 joints x 9 entries of (R_j - I). */
export const POSEDIRS_FEATURES = (NUM_JOINTS - 1) * 9;

export interface BodyAppearance {
  /** sRGB colour as 0xRRGGBB. */
  color: number;
  roughness: number;
  metalness: number;
}

export interface Body {
  name: string;
  jointNames: string[];
  /** 52 parents, -1 for the root (SMPL-H tree). */
  parents: Int32Array;
  /** Rest joints, body frame, 52*3. */
  restJoints: Float32Array;
  /** Rest T-pose vertices, body frame, 3N. */
  positions: Float32Array;
  /** Rest vertex normals, 3N. */
  normals: Float32Array;
  /** Triangles, 3F, counter-clockwise seen from outside. */
  faces: Uint32Array;
  /** 4 joint indices per vertex, 4N. */
  skinIndices: Uint16Array;
  /** 4 weights per vertex summing to 1, 4N. */
  skinWeights: Float32Array;
  /** Optional SMPL-H pose correctives, row-major [N*3, 459]. */
  posedirs?: Float32Array;
  license: string;
  notice: string;
  /** How the body asks to be drawn (body.bin header "appearance"); absent: the viewer's default. */
  appearance?: BodyAppearance;
  /**
   * The body whose skeleton, faces and skin weights this one shares (body.bin header "variant_of"):
   * the mannequin names the detailed CC0 body by the sha256 its model bundle's manifest gives.
   */
  variantOf?: { file: string; sha256: string };
  /**
   * How the page's motion is carried onto this body (core/restFrames), when the motion was made for
   * other rest frames: a user's SMPL-H body under the bundled models' rig motion. Absent: as is.
   */
  poseMap?: PoseMap;
}

export function vertexCount(body: Body): number {
  return body.positions.length / 3;
}

/**
 * Checks every array of a Body against the others; throws an error prefixed with `where`
 * naming the field and value at fault. Weights must sum to 1 within `weightTol`.
 */
export function validateBody(body: Body, where: string, weightTol = 1e-3): void {
  const J = body.parents.length;
  if (J !== NUM_JOINTS) throw new Error(`${where}: ${J} parents, expected ${NUM_JOINTS} joints`);
  if (body.jointNames.length !== J) {
    throw new Error(`${where}: ${body.jointNames.length} joint names for ${J} joints`);
  }
  if (body.restJoints.length !== 3 * J) {
    throw new Error(`${where}: restJoints length ${body.restJoints.length}, expected ${3 * J}`);
  }
  if (body.positions.length % 3 !== 0 || body.positions.length === 0) {
    throw new Error(`${where}: positions length ${body.positions.length} is not a positive multiple of 3`);
  }
  const N = body.positions.length / 3;
  if (body.normals.length !== 3 * N) throw new Error(`${where}: normals length ${body.normals.length}, expected ${3 * N}`);
  if (body.faces.length % 3 !== 0) throw new Error(`${where}: faces length ${body.faces.length} not a multiple of 3`);
  for (let i = 0; i < body.faces.length; i++) {
    if (body.faces[i] >= N) throw new Error(`${where}: faces[${i}] = ${body.faces[i]} >= vertex count ${N}`);
  }
  if (body.skinIndices.length !== INFLUENCES * N) {
    throw new Error(`${where}: skinIndices length ${body.skinIndices.length}, expected ${INFLUENCES * N}`);
  }
  if (body.skinWeights.length !== INFLUENCES * N) {
    throw new Error(`${where}: skinWeights length ${body.skinWeights.length}, expected ${INFLUENCES * N}`);
  }
  for (let i = 0; i < body.skinIndices.length; i++) {
    if (body.skinIndices[i] >= J) {
      throw new Error(`${where}: skinIndices[${i}] = ${body.skinIndices[i]} >= joint count ${J}`);
    }
  }
  for (let v = 0; v < N; v++) {
    let s = 0;
    for (let k = 0; k < INFLUENCES; k++) {
      const w = body.skinWeights[INFLUENCES * v + k];
      if (!(w >= 0)) throw new Error(`${where}: skin weight ${w} of vertex ${v} is negative or NaN`);
      s += w;
    }
    if (Math.abs(s - 1) > weightTol) throw new Error(`${where}: skin weights of vertex ${v} sum to ${s}, expected 1`);
  }
  if (body.posedirs !== undefined && body.posedirs.length !== 3 * N * POSEDIRS_FEATURES) {
    throw new Error(
      `${where}: posedirs length ${body.posedirs.length}, expected ${3 * N} x ${POSEDIRS_FEATURES}`,
    );
  }
}

/** Body-frame y of the rest mesh's lowest vertex (its soles), metres. `where` names the caller in the error. */
export function lowestRestY(positions: ArrayLike<number>, where: string): number {
  let minY = Infinity;
  for (let i = 1; i < positions.length; i += 3) minY = Math.min(minY, positions[i]);
  if (!Number.isFinite(minY)) throw new Error(`${where}: the body has no vertices`);
  return minY;
}

/** A body's rest pelvis height above its lowest rest vertex (body frame, Y up), metres. */
export function pelvisOverSoles(body: { restJoints: ArrayLike<number>; positions: ArrayLike<number> }, where: string): number {
  const h = body.restJoints[1] - lowestRestY(body.positions, where);
  if (!(h > 0)) throw new Error(`${where}: the body's pelvis is not above its lowest vertex (height ${h})`);
  return h;
}
