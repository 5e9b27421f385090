import {
  Color, DataTexture, Mesh, MeshStandardMaterial, NearestFilter, LinearMipmapLinearFilter,
  PlaneGeometry, RepeatWrapping, RGBAFormat, SRGBColorSpace, Texture,
} from 'three';

/**
 * The floor: a checkered plane at z = 0 of the Z-up world (a PlaneGeometry lies in XY with normal +Z,
 * so it needs no rotation inside the viewer's Z-up scene root). It receives shadows.
 * `follow(x, y)` moves it under the body in whole checker periods, so the pattern looks fixed in the
 * world while the plane never runs out under a long walk.
 */
export class Ground {
  readonly mesh: Mesh<PlaneGeometry, MeshStandardMaterial>;
  /** Side of one checker square, metres. */
  readonly cell: number;
  private readonly texture: Texture;

  constructor(opts: { size?: number; cell?: number; light?: number; dark?: number } = {}) {
    const size = opts.size ?? 80;
    this.cell = opts.cell ?? 0.5;
    if (!(size > 0) || !(this.cell > 0)) throw new RangeError(`Ground: size and cell must be > 0, got ${size}, ${this.cell}`);
    this.texture = checkerTexture(new Color(opts.light ?? 0xd9dce1), new Color(opts.dark ?? 0xc5c9d0));
    const repeat = size / (2 * this.cell); // one texture tile = 2x2 cells
    this.texture.repeat.set(repeat, repeat);
    const material = new MeshStandardMaterial({ map: this.texture, roughness: 0.95, metalness: 0 });
    this.mesh = new Mesh(new PlaneGeometry(size, size), material);
    this.mesh.name = 'ground';
    this.mesh.receiveShadow = true;
  }

  follow(x: number, y: number): void {
    const period = 2 * this.cell;
    this.mesh.position.set(Math.round(x / period) * period, Math.round(y / period) * period, 0);
  }

  dispose(): void {
    this.mesh.geometry.dispose();
    this.mesh.material.dispose();
    this.texture.dispose();
    this.mesh.removeFromParent();
  }
}

function checkerTexture(light: Color, dark: Color): Texture {
  // 2x2 cells of 32 px each: mipmapped, so the far floor fades to the mean tone instead of aliasing.
  const n = 64, half = 32;
  const data = new Uint8Array(n * n * 4);
  const a = light.clone().convertLinearToSRGB(), b = dark.clone().convertLinearToSRGB();
  for (let y = 0; y < n; y++) {
    for (let x = 0; x < n; x++) {
      const c = ((x < half) !== (y < half)) ? b : a;
      const k = 4 * (y * n + x);
      data[k] = Math.round(c.r * 255); data[k + 1] = Math.round(c.g * 255); data[k + 2] = Math.round(c.b * 255); data[k + 3] = 255;
    }
  }
  const tex = new DataTexture(data, n, n, RGBAFormat);
  tex.colorSpace = SRGBColorSpace;
  tex.wrapS = tex.wrapT = RepeatWrapping;
  tex.magFilter = NearestFilter;
  tex.minFilter = LinearMipmapLinearFilter;
  tex.generateMipmaps = true;
  tex.anisotropy = 8;
  tex.needsUpdate = true;
  return tex;
}
