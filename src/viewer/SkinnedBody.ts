import {
  Bone, BufferAttribute, BufferGeometry, Float32BufferAttribute, Material, Matrix4, MeshStandardMaterial,
  Quaternion, Skeleton, SkinnedMesh, Uint16BufferAttribute, Vector3,
} from 'three';
import { validateBody, type Body } from '../core/body';
import { FRAME_DIM, TRANS_OFFSET } from '../core/frame';
import { invertPoseMap, mapFrame } from '../core/restFrames';
import { NUM_JOINTS, PARENTS } from '../core/skeleton';
import { PoseCorrectives } from './PoseCorrectives';
import { quaternionFrom6d } from './quaternionFrom6d';

/**
 * A Body as a three.js SkinnedMesh with 52 bones. The bone hierarchy reproduces the contract FK:
 * bone 0 at J_0 + x with the global orientation R0, bone j at offset J_j - J_P[j] with local rotation
 * R_j; the rest pose (identity rotations) is the bind pose, so bone inverses are translations by -J_j.
 *
 * With SMPL-H posedirs, each pose set here also writes the pose-corrected rest vertices into the
 * position attribute (PoseCorrectives) before three.js skins them.
 *
 * Everything here is in the body/world frame of the contracts (Z up). Add `root` (the bone 0 holder)
 * and `mesh` to the viewer's Z-up scene-root group; the viewer alone converts to three.js Y-up.
 */
export class SkinnedBody {
  readonly mesh: SkinnedMesh;
  readonly bones: Bone[];
  readonly body: Body;
  /** Lowest rest vertex relative to the rest pelvis (body frame y), i.e. -(pelvis height). */
  readonly restMinY: number;
  /** Rest mesh height (body frame y extent), metres. */
  readonly restHeight: number;
  private readonly rest: Float32Array;
  /** SMPL-H pose correctives, when the body has posedirs. */
  readonly correctives: PoseCorrectives | null;
  private readonly qa = new Quaternion();
  private readonly qb = new Quaternion();
  /** body.poseMap's offsets C_j and their inverses as quaternions (null: frames apply as they are). */
  private readonly mapQ: Quaternion[] | null = null;
  private readonly mapQInv: Quaternion[] | null = null;

  constructor(body: Body, material?: Material) {
    checkBody(body);
    this.body = body;
    this.rest = body.restJoints;
    const geometry = new BufferGeometry();
    geometry.setAttribute('position', new Float32BufferAttribute(body.positions, 3));
    if (body.normals && body.normals.length === body.positions.length) {
      geometry.setAttribute('normal', new Float32BufferAttribute(body.normals, 3));
    }
    geometry.setIndex(new BufferAttribute(body.faces, 1));
    geometry.setAttribute('skinIndex', new Uint16BufferAttribute(body.skinIndices, 4));
    geometry.setAttribute('skinWeight', new Float32BufferAttribute(body.skinWeights, 4));
    if (!geometry.getAttribute('normal')) geometry.computeVertexNormals();
    geometry.computeBoundingBox();
    this.correctives = body.posedirs
      ? new PoseCorrectives(body, geometry.getAttribute('position') as BufferAttribute)
      : null;
    this.restMinY = geometry.boundingBox!.min.y - body.restJoints[1];
    this.restHeight = geometry.boundingBox!.max.y - geometry.boundingBox!.min.y;

    if (body.poseMap) {
      const m4 = new Matrix4(), c = body.poseMap.offsets;
      this.mapQ = [];
      this.mapQInv = [];
      for (let j = 0; j < NUM_JOINTS; j++) {
        const o = 9 * j;
        m4.set(c[o], c[o + 1], c[o + 2], 0, c[o + 3], c[o + 4], c[o + 5], 0, c[o + 6], c[o + 7], c[o + 8], 0, 0, 0, 0, 1);
        const q = new Quaternion().setFromRotationMatrix(m4);
        this.mapQ.push(q);
        this.mapQInv.push(q.clone().invert());
      }
    }
    const J = body.restJoints;
    const bones: Bone[] = [];
    const inverses: Matrix4[] = [];
    for (let j = 0; j < NUM_JOINTS; j++) {
      const bone = new Bone();
      bone.name = body.jointNames[j] ?? `joint_${j}`;
      const p = body.parents[j];
      if (p < 0) bone.position.set(J[0], J[1], J[2]);
      else {
        bone.position.set(J[3 * j] - J[3 * p], J[3 * j + 1] - J[3 * p + 1], J[3 * j + 2] - J[3 * p + 2]);
        bones[p].add(bone);
      }
      bones.push(bone);
      inverses.push(new Matrix4().makeTranslation(-J[3 * j], -J[3 * j + 1], -J[3 * j + 2]));
    }
    this.bones = bones;
    const look = body.appearance ?? { color: 0x8a97aa, roughness: 0.5, metalness: 0.0 };
    const mat = material ?? new MeshStandardMaterial({ color: look.color, roughness: look.roughness, metalness: look.metalness });
    const mesh = new SkinnedMesh(geometry, mat);
    mesh.name = `body:${body.name}`;
    mesh.add(bones[0]);
    mesh.bind(new Skeleton(bones, inverses), new Matrix4());
    mesh.castShadow = true;
    mesh.receiveShadow = true;
    // The skinned body moves far from its bind-pose bounds; culling by those bounds would hide it.
    mesh.frustumCulled = false;
    this.mesh = mesh;
  }

  /** Rest pose: identity rotations, root at J_0 + x. */
  setRestPose(x = 0, y = 0, z = 0): void {
    const J = this.rest;
    for (let j = 0; j < NUM_JOINTS; j++) this.bones[j].quaternion.identity();
    this.bones[0].position.set(J[0] + x, J[1] + y, J[2] + z);
    this.correctives?.update(this.bones);
  }

  /**
   * The rest pose standing in the Z-up world, written as a 315-d frame into `out`: identity joint
   * rotations, global orientation Rx(+90 deg) (upright, facing world -Y, per the contracts), pelvis
   * above the origin with the lowest rest vertex on the floor z = 0.
   */
  standingRestFrame(out: Float32Array): Float32Array {
    if (out.length < FRAME_DIM) throw new RangeError(`SkinnedBody.standingRestFrame: out length ${out.length} < ${FRAME_DIM}`);
    for (let k = 0; k < 52; k++) out.set(IDENTITY_6D, 6 * k);
    out.set(RX90_6D, 0);
    const J = this.rest;
    // Rx(90) maps body (x, y, z) to world (x, -z, y); pelvis world = J_0 + x.
    out[TRANS_OFFSET] = -J[0];
    out[TRANS_OFFSET + 1] = -J[1];
    out[TRANS_OFFSET + 2] = -this.restMinY - J[2];
    // (with a pose map, applyFrame maps frames onto this body: hand it the frame it maps to this one)
    if (this.body.poseMap) mapFrame(invertPoseMap(this.body.poseMap), out, 0, out, 0);
    return out;
  }

  /** body.poseMap applied to the bones as set from a frame (allocation-free). */
  private mapPose(): void {
    const m = this.body.poseMap, q = this.mapQ, qi = this.mapQInv;
    if (!m || !q || !qi) return;
    this.bones[0].quaternion.multiply(q[0]);
    for (let j = 1; j < NUM_JOINTS; j++) this.bones[j].quaternion.premultiply(qi[PARENTS[j]]).multiply(q[j]);
    const p = this.bones[0].position, J = this.rest, a = m.sourcePelvis, s = m.scale;
    // position is J'_0 + x; the mapped pelvis is s (J_0 + x), lifted by m.lift (world z)
    p.set(s * (a[0] + p.x - J[0]), s * (a[1] + p.y - J[1]), s * (a[2] + p.z - J[2]) + (m.lift ?? 0));
  }

  /** Pose from frame i of a flat frame array. */
  applyFrame(frames: Float32Array, i: number): void {
    const o = i * FRAME_DIM;
    for (let j = 0; j < NUM_JOINTS; j++) quaternionFrom6d(frames, o + 6 * j, this.bones[j].quaternion);
    const J = this.rest;
    this.bones[0].position.set(J[0] + frames[o + TRANS_OFFSET], J[1] + frames[o + TRANS_OFFSET + 1], J[2] + frames[o + TRANS_OFFSET + 2]);
    this.mapPose();
    this.correctives?.update(this.bones);
  }

  /** Pose blended between frames i0 and i1 (slerp rotations, lerp translation), weight t in [0,1]. */
  applyBlend(frames: Float32Array, i0: number, i1: number, t: number): void {
    if (t <= 0 || i0 === i1) { this.applyFrame(frames, i0); return; }
    if (t >= 1) { this.applyFrame(frames, i1); return; }
    const o0 = i0 * FRAME_DIM, o1 = i1 * FRAME_DIM;
    for (let j = 0; j < NUM_JOINTS; j++) {
      quaternionFrom6d(frames, o0 + 6 * j, this.qa);
      quaternionFrom6d(frames, o1 + 6 * j, this.qb);
      this.bones[j].quaternion.slerpQuaternions(this.qa, this.qb, t);
    }
    const J = this.rest, a = o0 + TRANS_OFFSET, b = o1 + TRANS_OFFSET;
    this.bones[0].position.set(
      J[0] + frames[a] + (frames[b] - frames[a]) * t,
      J[1] + frames[a + 1] + (frames[b + 1] - frames[a + 1]) * t,
      J[2] + frames[a + 2] + (frames[b + 2] - frames[a + 2]) * t,
    );
    this.mapPose();
    this.correctives?.update(this.bones);
  }

  /** World (Z-up, contracts frame) position of joint j under the current pose; call after updateMatrixWorld. */
  jointPosition(j: number, out: Vector3): Vector3 {
    // Bone world matrices include the mesh's (scene-root) transform; undo it.
    out.setFromMatrixPosition(this.bones[j].matrixWorld);
    return out.applyMatrix4(invScratch.copy(this.mesh.matrixWorld).invert());
  }

  dispose(): void {
    this.mesh.geometry.dispose();
    const m = this.mesh.material;
    if (Array.isArray(m)) m.forEach((x) => x.dispose()); else m.dispose();
    this.mesh.skeleton.dispose();
    this.mesh.removeFromParent();
  }
}

const invScratch = new Matrix4();
const IDENTITY_6D = [1, 0, 0, 0, 1, 0];
/** Rx(+90 deg) rows [1,0,0], [0,0,-1], [0,1,0]: first two rows. */
const RX90_6D = [1, 0, 0, 0, 0, -1];

/** Core checks plus what the bone hierarchy needs: the root first, every parent before its child. */
function checkBody(body: Body): void {
  if (!body || typeof body !== 'object') throw new TypeError(`SkinnedBody: body must be a Body object, got ${String(body)}`);
  validateBody(body, 'SkinnedBody');
  for (let j = 0; j < NUM_JOINTS; j++) {
    const p = body.parents[j];
    if (j === 0 ? p !== -1 : !(p >= 0 && p < j)) throw new Error(`SkinnedBody: parent of joint ${j} is ${p}; the root must be -1 and parents precede children`);
  }
}
