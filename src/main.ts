/**
 * The page: the 3D viewer (body, playback, npz drop/open) with the timeline app mounted around it.
 * `?embed=1` is the iframe widget (minimal chrome, autoplay, loop); `?backend=wasm|webgpu` picks the
 * model backend (default: the fastest available). Loading (fetch) is kept apart from parsing (core).
 */
import './style.css';
import './app/app.css';
import { parseAmassNpz } from './core/amass';
import { parseBodyAsset } from './core/bodyAsset';
import type { Body } from './core/body';
import type { Motion } from './core/motion';
import { resampleMotion } from './core/resample';
import { App } from './app/App';
import type { BackendPreference } from './worker/protocol';
import { FileDrop } from './viewer/FileDrop';
import { PlayerControls } from './viewer/PlayerControls';
import { Viewer } from './viewer/Viewer';

const FPS = 20;
const BUNDLE = 'models/';
const BODY_URL = `${BUNDLE}body.bin`;
const params = new URLSearchParams(location.search);
const embed = params.get('embed') === '1';
const backendParam = params.get('backend');
const prefer: BackendPreference = backendParam === 'wasm' || backendParam === 'webgpu' ? backendParam : 'auto';
if (embed) document.body.classList.add('embed');

function byId<T extends HTMLElement>(id: string): T {
  const e = document.getElementById(id);
  if (!e) throw new Error(`main: the page has no #${id} element`);
  return e as T;
}

const stage = byId<HTMLDivElement>('stage');
const statusEl = byId<HTMLParagraphElement>('status');
const viewer = new Viewer(stage, { fps: FPS, loop: true, follow: true, autoplay: true });
const controls = new PlayerControls(byId('controls'), viewer);

/** Visible status line; textContent only (file names and messages are never parsed as HTML). */
function setStatus(text: string, kind: 'info' | 'error' = 'info'): void {
  statusEl.textContent = text;
  statusEl.classList.toggle('error', kind === 'error');
}

function describe(err: unknown): string {
  return err instanceof Error ? err.message : String(err);
}

async function fetchBytes(url: string): Promise<Uint8Array> {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`main: GET ${url} answered HTTP ${res.status}`);
  return new Uint8Array(await res.arrayBuffer());
}

/** Parse an AMASS npz and play it at 20 fps; throws (leaving the current motion alone) if it is bad. */
function playNpz(bytes: Uint8Array, name: string): Motion {
  const parsed = parseAmassNpz(bytes);
  if (parsed.numFrames < 1) throw new Error(`main: "${name}" holds no frames`);
  const motion = parsed.fps === FPS ? parsed : resampleMotion(parsed, FPS);
  app.showImported();
  viewer.setMotion(motion);
  const from = parsed.fps === FPS ? '' : ` (resampled from ${+parsed.fps.toFixed(3)} fps)`;
  setStatus(`Playing "${name}": ${motion.numFrames} frames, ${(motion.numFrames / FPS).toFixed(2)} s at ${FPS} fps${from}. Edit the timeline to return to it.`);
  return motion;
}

const drop = new FileDrop(stage, byId<HTMLInputElement>('motion-file'),
  (bytes, name) => { playNpz(bytes, name); },
  (err, name) => setStatus(`Could not play "${name}": ${describe(err)}. The previous motion is still playing.`, 'error'));
// Files dropped anywhere on the page are ours, never a navigation away from it.
for (const type of ['dragover', 'drop']) window.addEventListener(type, (e) => e.preventDefault());

let resolveBody: (b: { body: Body; bytes: Uint8Array } | null) => void = () => {};
const bodyLoaded = new Promise<{ body: Body; bytes: Uint8Array } | null>((r) => { resolveBody = r; });

async function start(): Promise<void> {
  let body;
  let bytes: Uint8Array;
  try {
    bytes = await fetchBytes(BODY_URL);
    body = parseBodyAsset(bytes);
  } catch (err) {
    resolveBody(null);
    setStatus(`Could not load the body (${BODY_URL}): ${describe(err)}`, 'error');
    throw err;
  }
  viewer.setBody(body);
  resolveBody({ body, bytes });
  setStatus(`Body "${body.name}" (${body.positions.length / 3} vertices) in its rest pose. Drop an AMASS .npz on the view, or open one, to play it.`);
  const motionUrl = params.get('motion');
  if (motionUrl) {
    try { playNpz(await fetchBytes(motionUrl), motionUrl); } catch (err) { setStatus(`Could not play ${motionUrl}: ${describe(err)}`, 'error'); }
  }
}

const app = new App({
  viewer, bundleUrl: BUNDLE, embed, prefer, body: bodyLoaded,
  els: {
    stage, palette: byId('palette'), timeline: byId('timeline'), inspector: byId('inspector'),
    toolbar: byId('toolbar'), status: byId('gen-status'), now: byId('now'),
  },
});
const ready = start();
const appReady = app.start();

/** Debug hook for the end-to-end tests (and curious users in the console). */
declare global {
  interface Window {
    __multiact: {
      ready: Promise<void>;
      appReady: Promise<void>;
      viewer: Viewer;
      app: App;
      frame(): number;
      numFrames(): number;
      playing(): boolean;
      status(): { text: string; error: boolean };
      genStatus(): { text: string; kind: string; notice: string };
      timeline(): unknown;
      states(): Record<string, string>;
      idle(): boolean;
      frames(): number[];
      shareUrl(): string;
      bodyScreenBox(): { x: number; y: number; width: number; height: number } | null;
      setBodyVisible(visible: boolean): void;
      view(dir: 'front' | 'side' | 'three-quarter'): void;
    };
  }
}
window.__multiact = {
  ready,
  appReady,
  viewer,
  app,
  frame: () => viewer.frame,
  numFrames: () => viewer.numFrames,
  playing: () => viewer.playing,
  status: () => ({ text: statusEl.textContent ?? '', error: statusEl.classList.contains('error') }),
  genStatus: () => ({ text: byId('gen-status').querySelector('.status-main')?.textContent ?? '', kind: app.status.kind, notice: app.status.noticeText }),
  timeline: () => JSON.parse(JSON.stringify(app.timeline)),
  states: () => Object.fromEntries(app.states),
  idle: () => app.loop?.isIdle() ?? false,
  frames: () => Array.from(viewer.frames),
  shareUrl: () => app.shareUrl(),
  bodyScreenBox: () => viewer.bodyScreenBox(),
  setBodyVisible: (v) => { viewer.bodyVisible = v; },
  view: (dir) => viewer.view(dir),
};

if (import.meta.hot) import.meta.hot.dispose(() => { drop.dispose(); controls.dispose(); viewer.dispose(); app.client?.dispose(); });
