import {
  ACESFilmicToneMapping, Color, Fog, Group, PCFShadowMap, PMREMGenerator, Scene, SRGBColorSpace, Texture,
  Timer, Vector3, WebGLRenderer,
} from 'three';
import { RoomEnvironment } from 'three/examples/jsm/environments/RoomEnvironment.js';
import type { Body } from '../core/body';
import type { Motion } from '../core/motion';
import { CameraRig } from './CameraRig';
import { Ground } from './Ground';
import { Lighting } from './Lighting';
import { MotionPlayer, type FrameEventDetail, type PlayerEvent } from './MotionPlayer';
import { SkinnedBody } from './SkinnedBody';

export interface ViewerOptions {
  /** Playback rate of motions, frames per second (the project's 20). */
  fps?: number;
  loop?: boolean;
  speed?: number;
  /** Camera follows the body's root. */
  follow?: boolean;
  /** Start playing when a motion is set. */
  autoplay?: boolean;
  /** Blend between 20 fps frames on faster displays (slerp). */
  interpolate?: boolean;
  shadows?: boolean;
  /** Keep the drawing buffer (needed only to read the canvas back with toDataURL). */
  preserveDrawingBuffer?: boolean;
  pixelRatio?: number;
  /**
   * Draw the first frames at half the pixel ratio and without the environment map and shadows, and
   * add them (enhance()) once a motion has been on screen for 8 display frames, or when the page
   * calls enhance(), or after `enhanceAfterMs`. With software WebGL (SwiftShader) the environment's
   * PMREM passes and the shadow programs cost seconds of GPU-process time that would otherwise come
   * before the first frame, and a frame at half the pixel ratio costs 33 ms against 56 ms (840x445
   * canvas). On a GPU the first quality step passes within ~130 ms. Default true.
   */
  progressive?: boolean;
  enhanceAfterMs?: number;
  /**
   * With software WebGL (rendererInfo.software), whether the viewer enhances by itself as above.
   * Default false: there, the full-quality programs took the GPU process 17 to 25 s to build (the
   * page froze for as long, measured by bench/emptyFirstFrame.mjs), so the view stays cheap until
   * enhance() is called (the page's "Full quality" button, RenderStats).
   */
  autoEnhanceSoftware?: boolean;
}

/** The pixel ratio of the progressive first frames, as a fraction of full quality's. */
const PROGRESSIVE_PIXEL_SCALE = 0.5;

export type ViewerEvent = PlayerEvent;
/** The named camera views (CameraRig.view). */
export type CameraView = 'front' | 'side' | 'top' | 'three-quarter';

/** What draws the view: the WebGL renderer's name and whether it is a software rasterizer. */
export interface RendererInfo { renderer: string; software: boolean }

/** Renderer names of software WebGL (Chromium's SwiftShader, Mesa's llvmpipe/softpipe, Windows' WARP). */
const SOFTWARE_RENDERER = /swiftshader|llvmpipe|softpipe|software|basic render driver|warp/i;

/** The renderer's name (unmasked where the browser allows it) and whether it is software. */
export function rendererInfoOf(gl: WebGLRenderingContext | WebGL2RenderingContext): RendererInfo {
  let name = '';
  try {
    const ext = gl.getExtension('WEBGL_debug_renderer_info');
    name = String(gl.getParameter(ext ? ext.UNMASKED_RENDERER_WEBGL : gl.RENDERER) ?? '');
  } catch { /* a lost context: unknown */ }
  return { renderer: name, software: SOFTWARE_RENDERER.test(name) };
}

export type { FrameEventDetail };

/**
 * The 3D view: scene, one skinned body, floor, lights, camera, and the 20 fps playback clock.
 * The Z-up world of the contracts lives under `world`, a group rotated -90 deg about X: the only
 * place where Z-up becomes three.js Y-up. Frames are 315-d (docs/contracts.md).
 */
export class Viewer {
  readonly renderer: WebGLRenderer;
  readonly scene = new Scene();
  /** Z-up world (contracts frame); a child of the scene rotated -90 deg about X. */
  readonly world = new Group();
  readonly player: MotionPlayer;
  readonly rig: CameraRig;
  readonly ground: Ground;
  readonly lighting: Lighting;
  interpolate: boolean;
  autoplay: boolean;
  private readonly container: HTMLElement;
  private skinned: SkinnedBody | null = null;
  private envMap: Texture | null = null;
  private readonly timer = new Timer();
  private readonly resizeObserver: ResizeObserver;
  private readonly blend = new Float64Array(3);
  private readonly root = new Vector3();
  private readonly restFrame = new Float32Array(315);
  private disposed = false;
  private needsPose = true;
  /** Render on demand: the loop draws only when something changed (saves laptops' batteries). */
  private dirty = true;
  private bodyHeight = 1.7;
  private readonly shadows: boolean;
  /** The pixel ratio of full quality (the progressive first frames draw at a fraction of it). */
  private readonly pixelRatio: number;
  private enhanced = false;
  /** Ticks since a frame with a motion was drawn (-1: none yet). */
  private motionTicks = -1;
  private readonly presentedWaiters: (() => void)[] = [];
  private readonly enhanceAt: number;
  /** Whether the viewer enhances by itself (false with software WebGL, unless asked). */
  private readonly autoEnhance: boolean;
  private renders = 0;
  private hold: object | null = null;
  private minDrawMs = 0;
  private lastDrawAt = -Infinity;
  /** enhance() was asked for before a first frame was on screen: it runs once one has been. */
  private enhancePending = false;
  private enhancedDrawn = false;
  /** Display frames since the first draw (-1: nothing drawn yet). */
  private ticksSinceDraw = -1;
  /** The WebGL renderer (read once: a sync GPU query). */
  readonly rendererInfo: RendererInfo;

  constructor(container: HTMLElement, opts: ViewerOptions = {}) {
    if (!(container instanceof HTMLElement)) throw new TypeError(`Viewer: container must be an HTMLElement, got ${String(container)}`);
    this.container = container;
    this.player = new MotionPlayer({ fps: opts.fps ?? 20, loop: opts.loop ?? true, speed: opts.speed ?? 1 });
    this.interpolate = opts.interpolate ?? true;
    this.autoplay = opts.autoplay ?? true;

    let renderer: WebGLRenderer;
    try {
      renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: opts.preserveDrawingBuffer ?? false });
    } catch (err) {
      throw new Error(`Viewer: WebGL is not available in this browser (${err instanceof Error ? err.message : String(err)})`);
    }
    this.pixelRatio = opts.pixelRatio ?? Math.min(window.devicePixelRatio || 1, 2);
    const progressive = opts.progressive ?? true;
    renderer.setPixelRatio(progressive ? this.pixelRatio * PROGRESSIVE_PIXEL_SCALE : this.pixelRatio);
    renderer.outputColorSpace = SRGBColorSpace;
    renderer.toneMapping = ACESFilmicToneMapping;
    renderer.toneMappingExposure = 1.0;
    this.shadows = opts.shadows ?? true;
    this.enhanceAt = progressive ? performance.now() + (opts.enhanceAfterMs ?? 10000) : -Infinity;
    renderer.shadowMap.enabled = this.shadows && !progressive;
    renderer.shadowMap.type = PCFShadowMap;
    renderer.domElement.classList.add('viewer-canvas');
    renderer.domElement.setAttribute('aria-label', '3D view of the animated body');
    renderer.domElement.tabIndex = 0;
    container.appendChild(renderer.domElement);
    this.renderer = renderer;
    this.rendererInfo = rendererInfoOf(renderer.getContext());
    this.autoEnhance = !this.rendererInfo.software || (opts.autoEnhanceSoftware ?? false);
    performance.mark('viewer:renderer');

    const bg = new Color(0xe8ebf0);
    this.scene.background = bg;
    this.scene.fog = new Fog(bg, 14, 40);
    this.scene.environmentIntensity = 0.35;

    this.world.name = 'world (Z up)';
    this.world.rotation.x = -Math.PI / 2;
    this.scene.add(this.world);
    this.world.updateMatrixWorld();
    this.ground = new Ground();
    this.world.add(this.ground.mesh);
    this.lighting = new Lighting(this.scene, { shadows: this.shadows && !progressive });
    this.rig = new CameraRig(renderer.domElement, { follow: opts.follow ?? true });

    const changed = () => { this.needsPose = true; this.dirty = true; };
    for (const t of ['motion', 'frame', 'append', 'play', 'pause'] as const) this.player.on(t, changed);
    this.rig.controls.addEventListener('change', () => { this.dirty = true; });
    // three.js rebuilds its GPU state after a lost context comes back; draw again then.
    renderer.domElement.addEventListener('webglcontextrestored', () => { this.dirty = true; this.needsPose = true; });

    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
    this.timer.connect(document);
    if (!progressive) this.enhance();
    renderer.setAnimationLoop((t) => this.tick(t));
  }

  /**
   * Full quality: the full pixel ratio, the room environment map (PMREM) and, where enabled,
   * shadows. Idempotent; the next render recompiles the materials that use them. Asked for before
   * the first frame has been on screen, it waits until one has (two display frames after the first
   * draw): the first frame is always the cheap one, since with software WebGL the full-quality
   * programs cost many seconds to compile (an empty timeline once showed nothing for 12 to 22 s).
   */
  enhance(): void {
    if (this.enhanced || this.disposed) return;
    if (this.ticksSinceDraw < 2) { this.enhancePending = true; return; }
    this.enhanced = true;
    this.enhancePending = false;
    performance.mark('viewer:enhance');
    const pmrem = new PMREMGenerator(this.renderer);
    this.envMap = pmrem.fromScene(new RoomEnvironment(), 0.04).texture;
    pmrem.dispose();
    performance.mark('viewer:pmrem');
    this.scene.environment = this.envMap;
    if (this.renderer.getPixelRatio() !== this.pixelRatio) {
      this.renderer.setPixelRatio(this.pixelRatio);
      this.resize();
    }
    if (this.shadows) {
      this.renderer.shadowMap.enabled = true;
      this.lighting.key.castShadow = true;
    }
    // Programs are chosen per material version: make three rebuild them with env map and shadows.
    this.scene.traverse((o) => {
      const m = (o as { material?: { needsUpdate: boolean } | { needsUpdate: boolean }[] }).material;
      if (Array.isArray(m)) for (const x of m) x.needsUpdate = true; else if (m) m.needsUpdate = true;
    });
    this.dirty = true;
  }

  /**
   * The shortest time between two draws (ms; 0, the default: every display frame that has a change).
   * A skipped change is drawn on the first display frame after the interval; the first draw of a
   * motion is never put off. With software WebGL a
   * draw holds the main thread until the rasterizer has finished it (the compositor reads the canvas
   * back), so the page spaces draws while the generator works (App, SOFTWARE_BUSY_DRAW_MS).
   */
  set drawEveryMs(ms: number) {
    if (!Number.isFinite(ms) || ms < 0) throw new RangeError(`Viewer.drawEveryMs: expected a finite number >= 0, got ${ms}`);
    this.minDrawMs = ms;
  }
  get drawEveryMs(): number { return this.minDrawMs; }

  /**
   * Draw nothing until `until` settles (at most `maxMs`): lets the page start its work (e.g. the
   * generator's model load) before the first draw's shader compile can block the main thread.
   */
  holdDrawing(until: Promise<unknown>, maxMs = 1000): void {
    const token = {};
    this.hold = token;
    const release = () => { if (this.hold === token) { this.hold = null; this.dirty = true; } };
    void until.then(release, release);
    setTimeout(release, maxMs);
  }

  /**
   * Resolves once a motion has been on screen for two display frames, or after `maxMs` (a hidden
   * tab draws nothing); at once after that.
   */
  motionPresented(maxMs: number): Promise<void> {
    if (this.motionTicks >= 2) return Promise.resolve();
    return new Promise((resolve) => {
      this.presentedWaiters.push(resolve);
      setTimeout(resolve, maxMs);
    });
  }

  /** Whether enhance() has run (environment map and shadows in use). */
  get isEnhanced(): boolean { return this.enhanced; }

  /**
   * The page's "nothing more to wait for" (e.g. an empty timeline): full quality now, as enhance(),
   * except with software WebGL, where the view stays cheap (autoEnhanceSoftware).
   */
  requestEnhance(): void { if (this.autoEnhance) this.enhance(); }

  /** Whether the viewer adds full quality by itself (false with software WebGL by default). */
  get enhancesItself(): boolean { return this.autoEnhance; }

  /** Frames drawn since the viewer started (the page's FPS readout counts them per second). */
  get drawCount(): number { return this.renders; }

  // ---- content ---------------------------------------------------------------------------------

  /** Show `body` (replaces any previous one) in its standing rest pose, or the current motion. */
  setBody(body: Body): void {
    this.assertAlive('setBody');
    const next = new SkinnedBody(body);
    if (this.skinned) this.skinned.dispose();
    this.skinned = next;
    this.world.add(next.mesh);
    next.standingRestFrame(this.restFrame);
    this.bodyHeight = Math.max(0.3, next.restHeight);
    this.needsPose = true;
    this.poseBody();
    this.rootThree(this.root);
    this.rig.frame(this.root.x, this.root.z, this.bodyHeight);
    this.dirty = true;
  }

  get body(): Body | null { return this.skinned ? this.skinned.body : null; }
  get skinnedBody(): SkinnedBody | null { return this.skinned; }

  /**
   * Play `motion` (fps must match the viewer's, 20): replaces the current one. The camera jumps to the
   * body unless `keepCamera` (e.g. when an edited sequence replaces the one being watched).
   */
  setMotion(motion: Motion, opts: { autoplay?: boolean; startFrame?: number; keepCamera?: boolean } = {}): void {
    this.assertAlive('setMotion');
    if (!motion || !(motion.frames instanceof Float32Array)) throw new TypeError('Viewer.setMotion: motion.frames must be a Float32Array');
    if (motion.fps !== this.player.fps) {
      throw new RangeError(`Viewer.setMotion: motion.fps is ${motion.fps}, the viewer plays ${this.player.fps} fps (resample it first)`);
    }
    if (motion.numFrames * 315 !== motion.frames.length) {
      throw new RangeError(`Viewer.setMotion: numFrames ${motion.numFrames} does not match frames length ${motion.frames.length}`);
    }
    // setFrames validates before it replaces anything: a bad motion leaves the current one playing.
    this.player.setFrames(motion.frames, opts.startFrame ?? 0);
    if (opts.autoplay ?? this.autoplay) this.player.play(); else this.player.pause();
    this.poseBody();
    if (this.skinned && !opts.keepCamera) { this.rootThree(this.root); this.rig.snap(this.root); }
  }

  /** Append frames (multiple of 315 floats) to the playing motion without restarting playback. */
  appendFrames(frames: Float32Array): void {
    this.assertAlive('appendFrames');
    const wasEmpty = this.player.numFrames === 0;
    this.player.append(frames);
    if (wasEmpty && this.autoplay) this.player.play();
  }

  /** Remove the motion; the body returns to its standing rest pose. */
  clearMotion(): void { this.player.clear(); this.poseBody(); this.dirty = true; }

  // ---- playback --------------------------------------------------------------------------------

  play(): void { this.player.play(); }
  pause(): void { this.player.pause(); }
  toggle(): void { this.player.toggle(); }
  seek(frame: number): void { this.player.seek(frame); }
  step(delta: number): void { this.player.step(delta); }
  get frame(): number { return this.player.frame; }
  get numFrames(): number { return this.player.numFrames; }
  get time(): number { return this.player.time; }
  get duration(): number { return this.player.duration; }
  get playing(): boolean { return this.player.playing; }
  get loop(): boolean { return this.player.loop; }
  set loop(v: boolean) { this.player.loop = v; }
  get speed(): number { return this.player.speed; }
  set speed(v: number) { this.player.speed = v; }
  get follow(): boolean { return this.rig.follow; }
  set follow(v: boolean) { this.rig.follow = v; }
  /** The motion frames (valid range [0, numFrames*315)); read-only by convention. */
  get frames(): Float32Array { return this.player.frames.subarray(0, this.player.numFrames * 315); }

  /** Subscribe to 'frame' | 'play' | 'pause' | 'ended' | 'motion' | 'append'; returns unsubscribe. */
  on(type: ViewerEvent, fn: (d: FrameEventDetail) => void): () => void { return this.player.on(type, fn); }

  // ---- camera ----------------------------------------------------------------------------------

  /** Reframe the camera on the body (three-quarter front view). */
  resetCamera(): void { this.rootThree(this.root); this.rig.frame(this.root.x, this.root.z, this.bodyHeight); this.dirty = true; }
  /** Named views (CameraControls; screenshots, teaching): 'front', 'side', 'top', 'three-quarter'. */
  view(dir: CameraView): void {
    this.rootThree(this.root); this.rig.snap(this.root); this.rig.view(dir, this.bodyHeight); this.dirty = true;
  }

  /** Screen rectangle (CSS px, canvas-relative) around the body's joints, padded; null without body. */
  bodyScreenBox(pad = 0.12): { x: number; y: number; width: number; height: number } | null {
    if (!this.skinned) return null;
    this.scene.updateMatrixWorld();
    const cam = this.rig.camera;
    const rect = this.renderer.domElement.getBoundingClientRect();
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    const v = new Vector3();
    for (const bone of this.skinned.bones) {
      v.setFromMatrixPosition(bone.matrixWorld).project(cam);
      const sx = (v.x * 0.5 + 0.5) * rect.width, sy = (-v.y * 0.5 + 0.5) * rect.height;
      x0 = Math.min(x0, sx); y0 = Math.min(y0, sy); x1 = Math.max(x1, sx); y1 = Math.max(y1, sy);
    }
    const px = (x1 - x0) * pad + 8, py = (y1 - y0) * pad + 8;
    return { x: x0 - px, y: y0 - py, width: x1 - x0 + 2 * px, height: y1 - y0 + 2 * py };
  }

  /** Render one frame now. */
  render(): void { this.poseBody(); this.renderer.render(this.scene, this.rig.camera); this.dirty = false; }

  /** Ask for a redraw on the next display frame (after changing the scene from outside). */
  requestRender(): void { this.dirty = true; }

  /** Show or hide the body (tests compare the two; teachers may want the floor alone). */
  get bodyVisible(): boolean { return this.skinned?.mesh.visible ?? false; }
  set bodyVisible(v: boolean) { if (this.skinned) { this.skinned.mesh.visible = v; this.dirty = true; } }

  dispose(): void {
    if (this.disposed) return;
    this.disposed = true;
    this.renderer.setAnimationLoop(null);
    this.resizeObserver.disconnect();
    this.timer.dispose();
    this.rig.dispose();
    this.skinned?.dispose();
    this.ground.dispose();
    this.lighting.dispose();
    this.envMap?.dispose();
    this.renderer.dispose();
    this.renderer.domElement.remove();
  }

  // ---- internals -------------------------------------------------------------------------------

  private tick(t: number): void {
    this.timer.update(t);
    // The first rAF timestamp may precede the timer start (negative). The Timer resets itself when the
    // tab is hidden; the 0.5 s cap only guards against a stalled tab. Slow displays keep real time.
    const dt = Math.max(0, Math.min(this.timer.getDelta(), 0.5));
    this.player.advance(dt);
    const moving = this.player.playing && !this.player.atEnd;
    if (this.interpolate && moving) this.needsPose = true;
    if (moving) this.dirty = true;
    this.poseBody();
    if (this.skinned) {
      this.rootThree(this.root);
      this.ground.follow(this.skinned.bones[0].position.x, this.skinned.bones[0].position.y);
      this.lighting.follow(this.root);
      if (this.rig.update(this.root, dt)) this.dirty = true;
    } else if (this.rig.update(null, dt)) this.dirty = true;
    if (this.motionTicks >= 0 && this.motionTicks < 8) {
      this.motionTicks++;
      if (this.motionTicks === 2) for (const w of this.presentedWaiters.splice(0)) w();
    }
    if (this.ticksSinceDraw >= 0 && this.ticksSinceDraw < 2) this.ticksSinceDraw++;
    // A motion has been on screen for a few display frames: now add the heavy parts.
    if (!this.enhanced && (this.enhancePending || (this.autoEnhance && (this.motionTicks >= 8 || t >= this.enhanceAt)))) this.enhance();
    if (!this.dirty || this.hold) return;
    // (the first draw of a motion is never put off: it is the page's first generated frame)
    if (this.minDrawMs > 0 && t - this.lastDrawAt < this.minDrawMs && !(this.motionTicks < 0 && this.player.numFrames > 0)) return;
    this.lastDrawAt = t;
    this.dirty = false;
    if (this.renders++ < 3) performance.mark(`viewer:render${this.renders}`);
    if (this.ticksSinceDraw < 0) this.ticksSinceDraw = 0;
    this.renderer.render(this.scene, this.rig.camera);
    if (this.enhanced && !this.enhancedDrawn) { this.enhancedDrawn = true; performance.mark('viewer:enhanced-render'); }
    if (this.motionTicks < 0 && this.player.numFrames > 0) { this.motionTicks = 0; performance.mark('viewer:motion-render'); }
  }

  private poseBody(): void {
    const sb = this.skinned;
    if (!sb || !this.needsPose) return;
    this.needsPose = false;
    const p = this.player;
    if (p.numFrames === 0) { sb.applyFrame(this.restFrame, 0); return; }
    if (this.interpolate) {
      p.blendFrames(this.blend);
      sb.applyBlend(p.frames, this.blend[0], this.blend[1], this.blend[2]);
    } else sb.applyFrame(p.frames, p.frame);
  }

  /** Body root (pelvis) in three.js coordinates. */
  private rootThree(out: Vector3): Vector3 {
    if (!this.skinned) return out.set(0, 0, 0);
    // Through the world group's matrix: the Z-up -> Y-up turn stays written in one place.
    return out.copy(this.skinned.bones[0].position).applyMatrix4(this.world.matrixWorld);
  }

  private resize(): void {
    const w = Math.max(1, this.container.clientWidth), h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, true);
    this.rig.setAspect(w / h);
    this.dirty = true;
  }

  private assertAlive(what: string): void {
    if (this.disposed) throw new Error(`Viewer.${what}: the viewer has been disposed`);
  }
}
