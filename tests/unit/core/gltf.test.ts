import fs from 'node:fs';
import { describe, expect, it } from 'vitest';
import { AnimationMixer, type Bone, type SkinnedMesh, Vector3 } from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
// @ts-expect-error the validator ships no types
import validator from 'gltf-validator';
import { parseBodyAsset } from '../../../src/core/bodyAsset';
import { FRAME_DIM } from '../../../src/core/frame';
import { writeGlb } from '../../../src/core/gltf';
import { motionJointPositions } from '../../../src/core/kinematics';
import { prepareExport, DEFAULT_EXPORT_OPTIONS } from '../../../src/core/motionExport';
import { JOINT_NAMES } from '../../../src/core/skeleton';
import { randomFrames } from '../viewer/randomFrames';

const PATH = 'public/models/body.bin';

function parseGltf(bytes: Uint8Array): Promise<{ scene: import('three').Group; animations: import('three').AnimationClip[]; scenes: import('three').Group[] }> {
  const ab = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  return new Promise((res, rej) => new GLTFLoader().parse(ab as ArrayBuffer, '', res as never, rej));
}

describe.skipIf(!fs.existsSync(PATH))('writeGlb with the shipped body', () => {
  const body = parseBodyAsset(new Uint8Array(fs.readFileSync(PATH)));
  const frames = randomFrames(30, 7);
  for (let t = 0; t < 30; t++) frames[t * FRAME_DIM + 314] += 0.9;
  const chips = [
    { index: 0, label: 'walk', start: 0, end: 12 },
    { index: 1, label: 'wave right hand', start: 12, end: 30 },
  ];
  const prep = prepareExport(frames, 20, chips, [], { ...DEFAULT_EXPORT_OPTIONS, fps: 20 });
  const glb = writeGlb({ body, frames: prep.motion.frames, fps: 20, clips: [{ name: 'all', start: 0, end: 30 }, ...prep.clips], sceneName: 'MultiAct walk-wave' });

  it('passes the Khronos glTF validator with 0 errors and 0 warnings', async () => {
    const report = await validator.validateBytes(glb);
    const msgs = report.issues.messages.filter((m: { severity: number }) => m.severity <= 1);
    expect(msgs).toEqual([]);
    expect(report.issues.numErrors).toBe(0);
    expect(report.issues.numWarnings).toBe(0);
    expect(report.info.animationCount).toBe(3);
  }, 60_000);

  it('has a named scene, the skinned mesh at the root, exact inverse bind matrices, named clips', async () => {
    const len = new DataView(glb.buffer, glb.byteOffset).getUint32(12, true);
    const json = JSON.parse(new TextDecoder().decode(glb.subarray(20, 20 + len)));
    expect(json.scenes[0].name).toBe('MultiAct walk-wave');
    const meshNode = json.nodes.findIndex((n: { mesh?: number }) => n.mesh === 0);
    expect(json.scenes[0].nodes).toContain(meshNode);
    for (const n of json.nodes) expect(n.children ?? []).not.toContain(meshNode);
    expect(json.animations.map((a: { name: string }) => a.name)).toEqual(['all', '1_walk', '2_wave-right-hand']);
    // the IBMs read back from the binary chunk are exactly translations by -J_j (float32)
    const acc = json.accessors[json.skins[0].inverseBindMatrices];
    const view = json.bufferViews[acc.bufferView];
    const binStart = 20 + len + 8;
    const ibm = new Float32Array(glb.slice(binStart + view.byteOffset, binStart + view.byteOffset + view.byteLength).buffer);
    for (let j = 0; j < 52; j++) {
      const want = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -body.restJoints[3 * j], -body.restJoints[3 * j + 1], -body.restJoints[3 * j + 2], 1];
      expect(Array.from(ibm.subarray(16 * j, 16 * j + 16))).toEqual(want.map((x) => Math.fround(x) || 0));
    }
  });

  it('re-imported with three.js GLTFLoader: joints match the page FK (Z-up -> Y-up) within 1e-4 m', async () => {
    const gltf = await parseGltf(glb);
    expect(gltf.animations.map((a) => a.name)).toEqual(['all', '1_walk', '2_wave-right-hand']);
    let mesh: SkinnedMesh | null = null;
    gltf.scene.traverse((o) => { if ((o as SkinnedMesh).isSkinnedMesh) mesh = o as SkinnedMesh; });
    expect(mesh).not.toBeNull();
    expect((mesh as unknown as SkinnedMesh).parent).toBe(gltf.scene);
    const bones = new Map<string, Bone>();
    gltf.scene.traverse((o) => { if ((o as Bone).isBone) bones.set(o.name, o as Bone); });
    const fk = motionJointPositions(body, frames);
    const mixer = new AnimationMixer(gltf.scene);
    const v = new Vector3();
    let worst = 0;
    for (const [clip, offset] of [[gltf.animations[0], 0], [gltf.animations[2], 12]] as const) {
      mixer.stopAllAction();
      const action = mixer.clipAction(clip);
      action.play();
      for (let t = 0; t < clip.duration * 20 + 0.5; t++) {
        mixer.setTime(t / 20);
        gltf.scene.updateMatrixWorld(true);
        for (let j = 0; j < 52; j++) {
          bones.get(JOINT_NAMES[j])!.getWorldPosition(v);
          const o = ((offset + t) * 52 + j) * 3;
          // Y-up (x, y, z) = (X, Z, -Y) of the Z-up world
          worst = Math.max(worst, Math.abs(v.x - fk[o]), Math.abs(v.y - fk[o + 2]), Math.abs(v.z + fk[o + 1]));
        }
      }
    }
    expect(worst).toBeLessThan(1e-4);
  });
});
