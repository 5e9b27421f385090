import { Color, DirectionalLight, HemisphereLight, Object3D, Scene, Vector3 } from 'three';

/**
 * Soft studio lighting in three.js Y-up coordinates: a sky/ground hemisphere, a warm key light that
 * casts the shadow, and a cool fill from the other side. The key light and its shadow camera follow
 * the body (`follow`), so the tight shadow frustum always covers it; the light moves in whole shadow
 * texels to keep shadow edges from shimmering as the body walks.
 */
export class Lighting {
  readonly hemi: HemisphereLight;
  readonly key: DirectionalLight;
  readonly fill: DirectionalLight;
  private readonly offset = new Vector3(2.2, 5.5, 3.2);
  private readonly focus = new Object3D();
  private readonly texel: number;

  constructor(scene: Scene, opts: { shadows?: boolean; shadowSize?: number; extent?: number } = {}) {
    this.hemi = new HemisphereLight(new Color(0xf3f6ff), new Color(0x8b8682), 0.7);
    scene.add(this.hemi);
    this.key = new DirectionalLight(new Color(0xfff3e6), 3.0);
    this.key.position.copy(this.offset);
    this.key.target = this.focus;
    scene.add(this.key, this.focus);
    const extent = opts.extent ?? 2.2;
    const size = opts.shadowSize ?? 2048;
    this.texel = (2 * extent) / size;
    this.key.castShadow = opts.shadows ?? true;
    const cam = this.key.shadow.camera;
    cam.left = -extent; cam.right = extent; cam.top = extent; cam.bottom = -extent;
    cam.near = 0.5; cam.far = 16;
    cam.updateProjectionMatrix();
    this.key.shadow.mapSize.set(size, size);
    this.key.shadow.bias = -0.0004;
    this.key.shadow.normalBias = 0.025;
    this.key.shadow.radius = 3;
    this.fill = new DirectionalLight(new Color(0xdfe8ff), 0.7);
    this.fill.position.set(-3, 2.5, -2);
    scene.add(this.fill);
  }

  /** Centre the key light's shadow on `p` (three.js coordinates, usually the body root). */
  follow(p: Vector3): void {
    const x = Math.round(p.x / this.texel) * this.texel;
    const z = Math.round(p.z / this.texel) * this.texel;
    this.focus.position.set(x, 0.8, z);
    this.key.position.set(x + this.offset.x, 0.8 + this.offset.y, z + this.offset.z);
    this.focus.updateMatrixWorld();
  }

  dispose(): void {
    this.key.shadow.dispose();
    this.key.dispose(); this.fill.dispose(); this.hemi.dispose();
    this.key.removeFromParent(); this.fill.removeFromParent(); this.hemi.removeFromParent(); this.focus.removeFromParent();
  }
}
