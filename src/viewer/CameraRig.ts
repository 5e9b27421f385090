import { PerspectiveCamera, Vector3 } from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

/**
 * The perspective camera with OrbitControls (three.js Y-up coordinates). With `follow` on, the orbit
 * target glides toward the body's root (horizontal only, exponential smoothing independent of the
 * display rate) and the camera moves by the same amount, so the user's chosen orbit angle and distance
 * are kept while the body walks away.
 */
export class CameraRig {
  readonly camera: PerspectiveCamera;
  readonly controls: OrbitControls;
  follow: boolean;
  /** Smoothing rate (1/s): the target closes 1 - exp(-rate * dt) of the gap per update. */
  rate = 3.5;
  private readonly goal = new Vector3();
  private readonly delta = new Vector3();
  private targetHeight = 0.9;

  constructor(dom: HTMLElement, opts: { follow?: boolean; fov?: number } = {}) {
    this.camera = new PerspectiveCamera(opts.fov ?? 32, 1, 0.05, 200);
    this.controls = new OrbitControls(this.camera, dom);
    this.controls.enableDamping = true;
    this.controls.dampingFactor = 0.12;
    this.controls.minDistance = 0.6;
    this.controls.maxDistance = 30;
    // Keep the camera above the floor.
    this.controls.maxPolarAngle = Math.PI * 0.495;
    this.follow = opts.follow ?? true;
    this.frame(0, 0, 1.7);
  }

  /**
   * Frame a standing body of height `height` (m) whose root is at three.js (x, *, z): a three-quarter
   * front view (the body faces +Z in three.js when it faces -Y in the Z-up world).
   */
  frame(x: number, z: number, height: number): void {
    this.targetHeight = height * 0.52;
    const dist = Math.max(height, 0.5) * 2.5;
    this.controls.target.set(x, this.targetHeight, z);
    this.camera.position.set(x + dist * 0.34, this.targetHeight + height * 0.18, z + dist * 0.94);
    this.camera.lookAt(this.controls.target);
    this.controls.update();
  }

  /**
   * View from a named direction: 'front' looks at the face (+Z side), 'side' from +X (the body's
   * left), 'top' straight down (as far as the orbit allows: its pole is kept just off the vertical,
   * the face toward the screen's bottom), 'three-quarter' the framing of frame().
   */
  view(dir: 'front' | 'side' | 'top' | 'three-quarter', height: number): void {
    const t = this.controls.target;
    const dist = Math.max(height, 0.5) * 2.5;
    const h = this.targetHeight + height * 0.05;
    if (dir === 'front') this.camera.position.set(t.x, h, t.z + dist);
    else if (dir === 'side') this.camera.position.set(t.x + dist, h, t.z);
    else if (dir === 'top') this.camera.position.set(t.x, t.y + dist * 1.2, t.z + dist * 1e-3);
    else this.camera.position.set(t.x + dist * 0.34, this.targetHeight + height * 0.18, t.z + dist * 0.94);
    this.camera.lookAt(t);
    this.controls.update();
  }

  setAspect(aspect: number): void {
    this.camera.aspect = aspect;
    this.camera.updateProjectionMatrix();
  }

  /**
   * Per display frame: `root` is the body root in three.js coordinates, `dt` in seconds.
   * Returns true when the camera moved (follow glide or orbit damping), i.e. a redraw is due.
   */
  update(root: Vector3 | null, dt: number): boolean {
    let moved = false;
    if (this.follow && root) {
      // Horizontal only: the height the user orbits around is theirs to keep.
      this.goal.set(root.x, this.controls.target.y, root.z);
      this.delta.subVectors(this.goal, this.controls.target);
      if (this.delta.lengthSq() > 1e-8) {
        this.delta.multiplyScalar(1 - Math.exp(-this.rate * dt));
        this.controls.target.add(this.delta);
        this.camera.position.add(this.delta);
        moved = true;
      }
    }
    // OrbitControls.update returns true while the view changes (damping included).
    return this.controls.update(dt) || moved;
  }

  /** Jump the target onto the root at once (after a new motion), keeping the orbit offset. */
  snap(root: Vector3): void {
    this.delta.set(root.x, this.targetHeight, root.z).sub(this.controls.target);
    this.controls.target.add(this.delta);
    this.camera.position.add(this.delta);
    this.controls.update();
  }

  dispose(): void { this.controls.dispose(); }
}
