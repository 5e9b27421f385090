/** SMPL-H skeleton: 52 joints, names, parents and the left/right mirror map (DESIGN §2). */

export const NUM_JOINTS = 52;

const HAND_FINGERS = ['index', 'middle', 'pinky', 'ring', 'thumb'] as const;

function handNames(side: 'left' | 'right'): string[] {
  const names: string[] = [];
  for (const f of HAND_FINGERS) for (let k = 1; k <= 3; k++) names.push(`${side}_${f}${k}`);
  return names;
}

/** Joint names in SMPL-H order (snake_case). */
export const JOINT_NAMES: readonly string[] = Object.freeze([
  'pelvis', 'left_hip', 'right_hip', 'spine1', 'left_knee', 'right_knee', 'spine2',
  'left_ankle', 'right_ankle', 'spine3', 'left_foot', 'right_foot', 'neck',
  'left_collar', 'right_collar', 'head', 'left_shoulder', 'right_shoulder',
  'left_elbow', 'right_elbow', 'left_wrist', 'right_wrist',
  ...handNames('left'), ...handNames('right'),
]);

/** Parent index of each joint; -1 for the root. */
export const PARENTS: Readonly<Int32Array> = Int32Array.from([
  -1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19,
  20, 22, 23, 20, 25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35,
  21, 37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50,
]);

function buildMirror(): Int32Array {
  const index = new Map<string, number>();
  JOINT_NAMES.forEach((n, i) => index.set(n, i));
  const out = new Int32Array(NUM_JOINTS);
  JOINT_NAMES.forEach((n, i) => {
    let m = n;
    if (n.startsWith('left_')) m = 'right_' + n.slice(5);
    else if (n.startsWith('right_')) m = 'left_' + n.slice(6);
    const j = index.get(m);
    if (j === undefined) throw new Error(`skeleton: no mirror joint for "${n}"`);
    out[i] = j;
  });
  return out;
}

/** MIRROR[j] = the joint on the other side (left_hip <-> right_hip); centre joints map to themselves. */
export const MIRROR: Readonly<Int32Array> = buildMirror();

/** Index of a joint by name; throws on an unknown name. */
export function jointIndex(name: string): number {
  const i = JOINT_NAMES.indexOf(name);
  if (i < 0) throw new Error(`skeleton.jointIndex: unknown joint name "${name}"`);
  return i;
}

/**
 * Checks that `parents` is the SMPL-H tree (length 52, identical entries).
 * Throws an error prefixed with `where` naming the first differing joint.
 */
export function assertSmplhParents(parents: ArrayLike<number>, where: string): void {
  if (parents.length !== NUM_JOINTS) {
    throw new Error(`${where}: expected ${NUM_JOINTS} joints, got ${parents.length}`);
  }
  for (let j = 0; j < NUM_JOINTS; j++) {
    if (parents[j] !== PARENTS[j]) {
      throw new Error(
        `${where}: parent of joint ${j} (${JOINT_NAMES[j]}) is ${parents[j]}, SMPL-H has ${PARENTS[j]}`,
      );
    }
  }
}
