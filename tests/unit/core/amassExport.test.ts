/**
 * The NPZ export end to end in core: our rig's motion -> SMPL-H rest frames (core/restFrames) ->
 * AMASS layout (core/amass), read back by an independent numpy reader (amass_fk.py) whose forward
 * kinematics on the SMPL-H-layout test body must match the page's own FK of the mapped motion.
 */
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { describe, expect, it } from 'vitest';
import { parseAmassNpz, writeAmassNpz } from '../../../src/core/amass';
import { parseNpz } from '../../../src/core/npy';
import { parseBodyAsset } from '../../../src/core/bodyAsset';
import { FRAME_DIM } from '../../../src/core/frame';
import { motionJointPositions } from '../../../src/core/kinematics';
import { smplhMap } from '../../../src/core/motionExport';
import { invertPoseMap, mapFrames } from '../../../src/core/restFrames';
import { PARENTS } from '../../../src/core/skeleton';
import { referenceSkeleton } from '../../../src/core/smplhReference';
import { randomFrames } from '../viewer/randomFrames';

const BODY = 'public/models/body.bin';
const hasPython = (() => { try { execFileSync('python3', ['-c', 'import numpy'], { stdio: 'ignore' }); return true; } catch { return false; } })();

describe.skipIf(!hasPython)('NPZ export read back by numpy', () => {
  const ours = fs.existsSync(BODY) ? parseBodyAsset(new Uint8Array(fs.readFileSync(BODY))).restJoints : referenceSkeleton(1.6);
  const ref = referenceSkeleton();
  const T = 12;
  const frames = randomFrames(T, 21);
  for (let t = 0; t < T; t++) frames[t * FRAME_DIM + 314] += 0.9;

  it('has the AMASS SMPL-H keys and shapes, and numpy FK on the test body matches the page FK within 1e-4 m', () => {
    const m = smplhMap(ours, 'rig', ref);
    const mapped = mapFrames(m, frames);
    const bytes = writeAmassNpz({ fps: 30, numFrames: T, frames: mapped });
    const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'amass-'));
    fs.writeFileSync(path.join(dir, 'm.npz'), bytes);
    const rest = Array.from({ length: 52 }, (_, j) => [ref[3 * j], ref[3 * j + 1], ref[3 * j + 2]]);
    fs.writeFileSync(path.join(dir, 'rest.json'), JSON.stringify({ rest, parents: Array.from(PARENTS) }));
    execFileSync('python3', [path.join(__dirname, 'amass_fk.py'), path.join(dir, 'm.npz'), path.join(dir, 'rest.json'), path.join(dir, 'out.json')]);
    const r = JSON.parse(fs.readFileSync(path.join(dir, 'out.json'), 'utf8'));
    fs.rmSync(dir, { recursive: true });
    expect(r.keys).toEqual(['betas', 'dmpls', 'gender', 'mocap_framerate', 'poses', 'trans']);
    expect(r.shapes).toEqual({ poses: [T, 156], trans: [T, 3], betas: [16], gender: [], mocap_framerate: [], dmpls: [T, 8] });
    expect(r.dtypes.poses).toBe('float64');
    expect(r.gender).toBe('neutral');
    expect(r.mocap_framerate).toBe(30);
    expect(r.betas).toEqual(new Array(16).fill(0));
    expect(r.dmpls_max_abs).toBe(0);
    // the page: FK of the mapped frames on the SMPL-H skeleton; and our rig's own FK scaled
    const page = motionJointPositions({ parents: PARENTS as Int32Array, restJoints: ref }, mapped);
    const rig = motionJointPositions({ parents: PARENTS as Int32Array, restJoints: ours }, frames);
    let worst = 0, pelvis = 0;
    for (let t = 0; t < T; t++) {
      for (let j = 0; j < 52; j++) for (let c = 0; c < 3; c++) worst = Math.max(worst, Math.abs(r.joints[t][j][c] - page[(t * 52 + j) * 3 + c]));
      // AMASS convention: pelvis = J_0 + trans lands on our pelvis, scaled by the leg length ratio
      for (let c = 0; c < 3; c++) pelvis = Math.max(pelvis, Math.abs(r.joints[t][0][c] - m.scale * rig[t * 156 + c]));
    }
    expect(worst).toBeLessThan(1e-4);
    expect(pelvis).toBeLessThan(1e-4);
  });

  it('NPZ -> page -> NPZ is identical to 1e-6', () => {
    const m = smplhMap(ours, 'rig', ref);
    const first = writeAmassNpz({ fps: 20, numFrames: T, frames: mapFrames(m, frames) });
    // the page's import: parse, back onto our rig's rest frames (Float32 frames, as the page holds them)
    const imported = mapFrames(invertPoseMap(m), parseAmassNpz(first).frames);
    const again = writeAmassNpz({ fps: 20, numFrames: T, frames: mapFrames(m, imported) });
    // the files' own arrays (axis-angle poses, trans) agree value by value
    const a = parseNpz(first), b = parseNpz(again);
    let worst = 0;
    for (const k of ['poses', 'trans', 'betas', 'dmpls']) {
      const x = a.get(k)!.data as Float64Array, y = b.get(k)!.data as Float64Array;
      expect(y.length).toBe(x.length);
      for (let i = 0; i < x.length; i++) worst = Math.max(worst, Math.abs(x[i] - y[i]));
    }
    expect(b.get('gender')!.strings).toEqual(['neutral']);
    console.log(`NPZ -> page -> NPZ: max |difference| ${worst.toExponential(2)}`);
    expect(worst).toBeLessThan(1e-6);
  });
});
