import { FRAME_DIM as FRAME_SIZE } from '../core/frame';
import { validateFrames } from './validateFrames';

/**
 * The playback clock: a motion at a fixed rate (20 fps) played independently of the display rate.
 * Pure logic (no DOM, no three.js): the Viewer calls `advance(dtSeconds)` once per display frame and
 * reads `position` (a fractional frame) to pose the body.
 *
 * Frames live in one growable Float32Array (capacity doubles), so `append` while playing neither
 * restarts playback nor reallocates on every call.
 *
 * End of motion: with `loop` on, time wraps to frame 0. With `loop` off the player holds the last
 * frame and stays "playing" (`atEnd` is true, 'ended' fires once); frames appended later resume it, so
 * a motion that grows while it is watched plays on. `play()` at the end restarts from frame 0.
 *
 * A loop range (setRange, e.g. the selected chip's frames) keeps playback inside [start, end): at
 * `end` it wraps to `start` whatever `loop` says, and playing from outside it jumps to `start`. Frames
 * of the range not generated yet are left out (the range ends at the last frame there is); a range
 * that starts past the last frame is ignored until its frames arrive.
 */
export type PlayerEvent = 'frame' | 'play' | 'pause' | 'ended' | 'motion' | 'append';

/** Passed to listeners; the same object is reused for every event, so copy what you keep. */
export interface FrameEventDetail { frame: number; time: number; numFrames: number }

/** Tolerance for summed display intervals (1/120 s x 60 must reach frame 20, not 19.999...). */
const EPS = 1e-6;

type Listener = (detail: FrameEventDetail) => void;

export class MotionPlayer {
  readonly fps: number;
  private buffer = new Float32Array(0);
  private count = 0;
  private pos = 0; // fractional frame index
  private isPlaying = false;
  private endedSent = false;
  private lastFrame = -1;
  private rate = 1;
  /** Loop range [start, end) in frames; end <= start: none. */
  private rangeStart = 0;
  private rangeEnd = 0;
  loop: boolean;
  private readonly listeners = new Map<PlayerEvent, Set<Listener>>();
  private readonly detail: FrameEventDetail = { frame: 0, time: 0, numFrames: 0 };

  constructor(opts: { fps?: number; loop?: boolean; speed?: number } = {}) {
    this.fps = opts.fps ?? 20;
    if (!(this.fps > 0) || !Number.isFinite(this.fps)) throw new RangeError(`MotionPlayer: fps must be a positive number, got ${opts.fps}`);
    this.loop = opts.loop ?? true;
    this.speed = opts.speed ?? 1;
  }

  /** All frames, FRAME_SIZE floats each; valid range is [0, numFrames * FRAME_SIZE). */
  get frames(): Float32Array { return this.buffer; }
  get numFrames(): number { return this.count; }
  get playing(): boolean { return this.isPlaying; }
  /** Fractional frame position of the clock. */
  get position(): number { return this.pos; }
  /** Integer frame shown (floor of the position). */
  // (clamped: a position within EPS below the end, e.g. 42.9999999 of 43 frames, would round to a
  // frame past the last one, and reading it gave NaN rotations)
  get frame(): number { return Math.min(Math.floor(this.pos + EPS), Math.max(0, this.count - 1)); }
  get time(): number { return this.pos / this.fps; }
  get duration(): number { return this.count / this.fps; }
  get atEnd(): boolean { return this.count > 0 && !this.loop && !this.ranged && this.pos >= this.count - 1; }

  /** The loop range as [start, end), or null when there is none. */
  get range(): readonly [number, number] | null { return this.rangeEnd > this.rangeStart ? [this.rangeStart, this.rangeEnd] : null; }

  /** Whether a loop range holds playback now (set, and its first frame exists). */
  private get ranged(): boolean { return this.rangeEnd > this.rangeStart && this.rangeStart < this.count; }

  /**
   * Loop over frames [start, end) (integers, start < end), or none (null). A shown frame outside the
   * new range moves to its start. Setting the range it already has changes nothing.
   */
  setRange(start: number | null, end = 0): void {
    if (start === null) { this.rangeStart = this.rangeEnd = 0; return; }
    if (!Number.isInteger(start) || !Number.isInteger(end) || start < 0 || end <= start) {
      throw new RangeError(`MotionPlayer.setRange: need integers 0 <= start < end, got [${start}, ${end})`);
    }
    if (start === this.rangeStart && end === this.rangeEnd) return;
    this.rangeStart = start;
    this.rangeEnd = end;
    if (this.ranged && (this.frame < start || this.frame >= Math.min(end, this.count))) this.seek(start);
  }

  get speed(): number { return this.rate; }
  set speed(v: number) {
    if (!Number.isFinite(v) || v <= 0 || v > 16) throw new RangeError(`MotionPlayer: speed must be in (0, 16], got ${v}`);
    this.rate = v;
  }

  on(type: PlayerEvent, fn: Listener): () => void {
    let set = this.listeners.get(type);
    if (!set) { set = new Set(); this.listeners.set(type, set); }
    set.add(fn);
    return () => { set!.delete(fn); };
  }

  private emit(type: PlayerEvent): void {
    const set = this.listeners.get(type);
    if (!set || set.size === 0) return;
    // One reused detail object (no allocation in the render loop): read it inside the callback.
    const d = this.detail;
    d.frame = this.frame; d.time = this.time; d.numFrames = this.count;
    for (const fn of set) fn(d);
  }

  /** Replace the motion. `frames` is copied. Position goes to `startFrame` (default 0). */
  setFrames(frames: Float32Array, startFrame = 0): void {
    const n = validateFrames(frames, 'MotionPlayer.setFrames');
    this.buffer = new Float32Array(Math.max(frames.length, FRAME_SIZE));
    this.buffer.set(frames);
    this.count = n;
    this.endedSent = false;
    this.lastFrame = -1;
    this.pos = 0;
    this.emit('motion');
    this.seek(startFrame);
  }

  /** Remove the motion (the viewer shows the rest pose). */
  clear(): void {
    this.buffer = new Float32Array(0);
    this.count = 0;
    this.pos = 0;
    this.lastFrame = -1;
    this.endedSent = false;
    if (this.isPlaying) { this.isPlaying = false; this.emit('pause'); }
    this.emit('motion');
  }

  /** Append frames (a multiple of FRAME_SIZE floats) at the end, keeping the clock where it is. */
  append(frames: Float32Array): void {
    const n = validateFrames(frames, 'MotionPlayer.append');
    if (n === 0) return;
    const need = (this.count + n) * FRAME_SIZE;
    if (need > this.buffer.length) {
      const grown = new Float32Array(Math.max(need, this.buffer.length * 2));
      grown.set(this.buffer.subarray(0, this.count * FRAME_SIZE));
      this.buffer = grown;
    }
    this.buffer.set(frames, this.count * FRAME_SIZE);
    const wasEmpty = this.count === 0;
    this.count += n;
    this.endedSent = false;
    this.emit('append');
    if (wasEmpty) this.seek(0);
  }

  play(): void {
    if (this.count === 0 || this.isPlaying) return;
    if (this.atEnd) this.seek(0);
    this.isPlaying = true;
    this.endedSent = false;
    this.emit('play');
  }

  pause(): void {
    if (!this.isPlaying) return;
    this.isPlaying = false;
    this.emit('pause');
  }

  /** Play/pause; at the end of a motion (loop off) it restarts from frame 0, as its ▶ button shows. */
  toggle(): void {
    if (this.atEnd) { this.seek(0); this.play(); this.endedSent = false; return; }
    if (this.isPlaying) this.pause(); else this.play();
  }

  /** Jump to a frame (clamped to the motion). Fractional values are allowed. */
  seek(frame: number): void {
    if (!Number.isFinite(frame)) throw new RangeError(`MotionPlayer.seek: frame must be a finite number, got ${frame}`);
    if (this.count === 0) { this.pos = 0; return; }
    this.pos = Math.min(Math.max(frame, 0), this.count - 1);
    if (!this.atEnd) this.endedSent = false;
    this.notifyFrame();
  }

  /** Step by whole frames from the shown frame, pausing playback (keyboard arrows). */
  step(delta: number): void {
    if (!Number.isInteger(delta)) throw new RangeError(`MotionPlayer.step: delta must be an integer, got ${delta}`);
    this.pause();
    if (this.count === 0) return;
    let f = this.frame + delta;
    if (this.ranged) {
      const a = this.rangeStart, len = Math.min(this.rangeEnd, this.count) - a;
      f = a + ((((f - a) % len) + len) % len);
    } else if (this.loop) f = ((f % this.count) + this.count) % this.count;
    this.seek(f);
  }

  /** Advance the clock by a wall-clock interval (seconds). Called once per display frame. */
  advance(dt: number): void {
    if (!(dt >= 0) || !Number.isFinite(dt)) throw new RangeError(`MotionPlayer.advance: dt must be a finite number >= 0, got ${dt}`);
    if (!this.isPlaying || this.count === 0) return;
    const last = this.count - 1;
    let p = this.pos + dt * this.fps * this.rate;
    if (this.ranged) {
      const a = this.rangeStart, end = Math.min(this.rangeEnd, this.count);
      // from outside the range (a seek away from it): to its start; at its end, wrap (frame end-1 is
      // shown for one frame period first, as at a loop's end)
      // (within EPS of the end counts as the end: the shown frame rounds up there)
      if (this.pos < a || this.pos >= end) p = a;
      else if (p >= end - EPS) { p = a + (p - end); if (p >= end - EPS || p < a) p = a; }
    } else if (this.loop) {
      // Frame `last` is shown for one frame period before wrapping to 0.
      if (p >= this.count - EPS) { p %= this.count; if (p >= this.count - EPS) p = 0; }
    } else if (p >= last) {
      p = last;
      if (!this.endedSent) { this.pos = p; this.notifyFrame(); this.endedSent = true; this.emit('ended'); return; }
    }
    this.pos = p;
    this.notifyFrame();
  }

  /**
   * The two frames to blend for the current position and the blend weight, written into `out`
   * as [i0, i1, t]. Between the last frame and frame 0 of a loop there is no blend (a cut).
   */
  blendFrames(out: Float64Array | number[]): void {
    const i0 = this.frame;
    let i1 = i0 + 1;
    let t = Math.max(0, this.pos - i0);
    if (i1 >= this.count || (this.ranged && i1 >= this.rangeEnd)) { i1 = i0; t = 0; }
    out[0] = i0; out[1] = i1; out[2] = t;
  }

  private notifyFrame(): void {
    const f = this.frame;
    if (f !== this.lastFrame) { this.lastFrame = f; this.emit('frame'); }
  }
}
