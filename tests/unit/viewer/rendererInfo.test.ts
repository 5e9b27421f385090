import { describe, expect, it } from 'vitest';
import { rendererInfoOf } from '../../../src/viewer/Viewer';

/** A WebGL context that answers only what rendererInfoOf asks (the renderer's name). */
function gl(unmasked: string | null, masked = 'WebKit WebGL') {
  const ext = { UNMASKED_RENDERER_WEBGL: 0x9246 };
  return {
    RENDERER: 0x1f01,
    getExtension: (name: string) => (name === 'WEBGL_debug_renderer_info' && unmasked !== null ? ext : null),
    getParameter: (p: number) => (p === 0x9246 ? unmasked : p === 0x1f01 ? masked : null),
  } as unknown as WebGL2RenderingContext;
}

describe('rendererInfoOf', () => {
  it('names software WebGL (SwiftShader, llvmpipe, WARP) and not a GPU', () => {
    expect(rendererInfoOf(gl('ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero) (0x0000C0DE)), SwiftShader driver)')))
      .toEqual({ renderer: 'ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero) (0x0000C0DE)), SwiftShader driver)', software: true });
    expect(rendererInfoOf(gl('llvmpipe (LLVM 15.0.6, 256 bits)')).software).toBe(true);
    expect(rendererInfoOf(gl('ANGLE (Microsoft, Microsoft Basic Render Driver Direct3D11 vs_5_0 ps_5_0)')).software).toBe(true);
    expect(rendererInfoOf(gl('ANGLE (NVIDIA, NVIDIA GeForce RTX 3060 Direct3D11 vs_5_0 ps_5_0, D3D11)')).software).toBe(false);
    expect(rendererInfoOf(gl('Apple M2')).software).toBe(false);
  });

  it('falls back to the plain RENDERER string without the debug extension', () => {
    expect(rendererInfoOf(gl(null, 'Mesa llvmpipe'))).toEqual({ renderer: 'Mesa llvmpipe', software: true });
    expect(rendererInfoOf(gl(null, 'WebKit WebGL'))).toEqual({ renderer: 'WebKit WebGL', software: false });
  });
});
