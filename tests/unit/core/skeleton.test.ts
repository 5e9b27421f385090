import { describe, expect, it } from 'vitest';
import { JOINT_NAMES, MIRROR, NUM_JOINTS, PARENTS, assertSmplhParents, jointIndex } from '../../../src/core/skeleton';

describe('skeleton', () => {
  it('has the 52 SMPL-H joints in order with DESIGN §2 names', () => {
    expect(JOINT_NAMES.length).toBe(NUM_JOINTS);
    expect(new Set(JOINT_NAMES).size).toBe(52);
    expect(JOINT_NAMES.slice(0, 3)).toEqual(['pelvis', 'left_hip', 'right_hip']);
    expect(JOINT_NAMES[15]).toBe('head');
    expect(JOINT_NAMES[21]).toBe('right_wrist');
    expect(JOINT_NAMES.slice(22, 25)).toEqual(['left_index1', 'left_index2', 'left_index3']);
    expect(JOINT_NAMES[34]).toBe('left_thumb1');
    expect(JOINT_NAMES[37]).toBe('right_index1');
    expect(JOINT_NAMES[51]).toBe('right_thumb3');
  });

  it('parents form a tree whose parents precede children; fingers hang off the wrists', () => {
    expect(PARENTS[0]).toBe(-1);
    for (let j = 1; j < 52; j++) expect(PARENTS[j]).toBeLessThan(j);
    for (const f of ['index', 'middle', 'pinky', 'ring', 'thumb']) {
      expect(PARENTS[jointIndex(`left_${f}1`)]).toBe(jointIndex('left_wrist'));
      expect(PARENTS[jointIndex(`right_${f}1`)]).toBe(jointIndex('right_wrist'));
    }
  });

  it('mirror map swaps sides, is an involution and respects the tree', () => {
    expect(MIRROR[jointIndex('left_hip')]).toBe(jointIndex('right_hip'));
    expect(MIRROR[jointIndex('right_thumb3')]).toBe(jointIndex('left_thumb3'));
    expect(MIRROR[jointIndex('spine2')]).toBe(jointIndex('spine2'));
    for (let j = 0; j < 52; j++) {
      expect(MIRROR[MIRROR[j]]).toBe(j);
      if (j > 0) expect(MIRROR[PARENTS[j]]).toBe(PARENTS[MIRROR[j]]);
    }
  });

  it('rejects unknown names and foreign trees', () => {
    expect(() => jointIndex('left_hand')).toThrow(/skeleton\.jointIndex: unknown joint name "left_hand"/);
    expect(() => assertSmplhParents([...PARENTS].slice(0, 24), 'x')).toThrow(/x: expected 52 joints, got 24/);
    assertSmplhParents(PARENTS, 'ok');
  });
});
