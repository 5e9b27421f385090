/**
 * The page: the 3D viewer (body, playback, npz drop/open) with the timeline app mounted around it.
 * `?embed=1` is the iframe widget (minimal chrome, autoplay, loop); `?backend=wasm|webgpu` picks the
 * model backend (default: the fastest available); `?demo=0` opens a first visit empty, without the
 * demo timeline. Loading (fetch) is kept apart from parsing (core).
 */
import './style.css';
import './app/app.css';
import './app/phone.css';
import { parseAmassNpz } from './core/amass';
import { smplhMap } from './core/motionExport';
import { invertPoseMap, mapFrames, withGroundLift, type RestFrameKind } from './core/restFrames';
import { referenceSkeleton } from './core/smplhReference';
import { parseBodyAsset } from './core/bodyAsset';
import type { Body } from './core/body';
import type { Motion } from './core/motion';
import { resampleMotion } from './core/resample';
import { App } from './app/App';
import { StatusLine } from './app/StatusLine';
import { chooseStartModel, ModelPicker, type LocalPick } from './app/ModelPicker';
import { SmplhLoader } from './app/SmplhLoader';
import { encodeShareLink } from './core/shareLink';
import type { FinishSettings } from './core/finish/options';
import type { StepFinishReport } from './core/finish/finishMotion';
import { assemble } from './core/multiact';
import type { BackendPreference } from './worker/protocol';
import { FileDrop } from './viewer/FileDrop';
import { PlayerControls } from './viewer/PlayerControls';
import { CameraControls } from './viewer/CameraControls';
import { RenderStats } from './viewer/RenderStats';
import { Viewer, type CameraView } from './viewer/Viewer';
import { earlyWorker, earlyWorkerDeferred } from './earlyWorker';
import { pageStorage } from './app/pageStorage';
import { MenuToggle } from './app/MenuToggle';
import { wireSkipLinks } from './app/skipLinks';
import { BodySelect, chooseBodyKind, loadBodyChoice, MANNEQUIN_FILE, readBodyPref, saveBodyPref, type BodyKind } from './app/BodyChoice';

const FPS = 20;
const BUNDLE = 'models/';
const BODY_URL = `${BUNDLE}body.bin`;
/** The page's default body: the CC0 mannequin on body.bin's skeleton (app/BodyChoice). */
const MANNEQUIN_URL = `${BUNDLE}${MANNEQUIN_FILE}`;
const params = new URLSearchParams(location.search);
const embed = params.get('embed') === '1';
/** A first visit opens a demo timeline (app/demo), unless `?demo=0`. */
const demo = params.get('demo') !== '0';
const storedSteps = params.get('stored') !== '0'; // ?stored=0: generate every step now (App.storedSteps)
const backendParam = params.get('backend');
const prefer: BackendPreference = backendParam === 'wasm' || backendParam === 'webgpu' ? backendParam : 'auto';
/** `?body=mannequin|detailed`, else the full page's saved choice, else the mannequin (also in embeds). */
const bodyPick = chooseBodyKind(params.get('body'), embed ? null : readBodyPref(pageStorage()), embed);
if (embed) document.body.classList.add('embed');
else new MenuToggle(byId<HTMLButtonElement>('menu-toggle'), document.body);
wireSkipLinks(document);
byId('open-npz').addEventListener('click', () => byId<HTMLInputElement>('motion-file').click());

function byId<T extends HTMLElement>(id: string): T {
  const e = document.getElementById(id);
  if (!e) throw new Error(`main: the page has no #${id} element`);
  return e as T;
}

performance.mark('main:eval');
const stage = byId<HTMLDivElement>('stage');
/** The page's one status area: the viewer's messages (body, played file) and the app's. */
const status = new StatusLine(byId('gen-status'));
const viewer = new Viewer(stage, { fps: FPS, loop: true, follow: true, autoplay: true });
performance.mark('main:viewer');
const controls = new PlayerControls(byId('controls'), viewer);
const camera = new CameraControls(stage, viewer);
/** The drawing rate, and "Software rendering" where WebGL has no GPU (SwiftShader). */
const renderStats = new RenderStats(stage, viewer);

/** A viewer-level message (textContent only: file names and messages are never parsed as HTML). */
function setStatus(topic: 'page' | 'body' | 'file', text: string, kind: 'info' | 'error' = 'info'): void {
  status.say(topic, kind, text);
}
// "The body in its rest pose" ends when a motion is shown.
// An unknown ?backend= is said, not ignored silently.
if (backendParam !== null && backendParam !== 'auto' && prefer === 'auto') {
  status.notice('The address could not be used in full', [
    `?backend=${JSON.stringify(backendParam.slice(0, 40))} is not "wasm" or "webgpu"; the model runs on the fastest backend available`,
  ]);
}
if (bodyPick.problem) status.notice('The address could not be used in full', [bodyPick.problem]);
for (const t of ['motion', 'append'] as const) viewer.on(t, () => { if (viewer.numFrames > 0) status.expire('body'); });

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
  const amass = parseAmassNpz(bytes);
  if (amass.numFrames < 1) throw new Error(`main: "${name}" holds no frames`);
  // AMASS poses are on SMPL-H's rest frames (its trans for that body's J_0): onto the page's own
  const parsed = defaultBody
    ? { ...amass, frames: mapFrames(invertPoseMap(smplh?.current?.poseMap ?? smplhMap(defaultBody.restJoints, motionKind(), smplh?.current?.restJoints ?? referenceSkeleton())), amass.frames) }
    : amass;
  const motion = parsed.fps === FPS ? parsed : resampleMotion(parsed, FPS);
  app.showImported(motion.frames);
  viewer.setMotion(motion);
  const from = parsed.fps === FPS ? '' : ` (resampled from ${+parsed.fps.toFixed(3)} fps)`;
  setStatus('file', `Playing "${name}": ${motion.numFrames} frames, ${(motion.numFrames / FPS).toFixed(2)} s at ${FPS} fps${from}. Edit the timeline to return to it.`);
  return motion;
}

const drop = new FileDrop(stage, byId<HTMLInputElement>('motion-file'),
  (bytes, name) => { playNpz(bytes, name); },
  (err, name) => setStatus('file', `Could not play "${name}": ${describe(err)}. The previous motion is still playing.`, 'error'));
// Files dropped anywhere on the page are ours, never a navigation away from it.
for (const type of ['dragover', 'drop']) window.addEventListener(type, (e) => e.preventDefault());

/** The bundle's own body file (or the page's CC0 body for a body-null bundle). */
function ownBodyUrl(c: Awaited<typeof choice>): string {
  return c.manifest?.body ? c.source.resolve(c.manifest.body.file) : BODY_URL;
}

let resolveBody: (b: { body: Body; bytes: Uint8Array } | null) => void = () => {};
const bodyLoaded = new Promise<{ body: Body; bytes: Uint8Array } | null>((r) => { resolveBody = r; });

/** `?model=` (or a share link's model id) picks the model folder; checked before the app starts. */
const choice = chooseStartModel(window);
/** The body the page loaded (the bundle's, or the CC0 body when the bundle brings none). */
let defaultBody: Body | null = null;

async function start(): Promise<void> {
  let body;
  let bytes: Uint8Array;
  const c = await choice;
  // A folder with its own body asset uses it; a body-null folder (official) gets the CC0 body meanwhile.
  // The mannequin (the default) stands for the CC0 body it names (app/BodyChoice).
  const bodyUrl = ownBodyUrl(c);
  try {
    const loaded = await loadBodyChoice(bodyPick.kind, c.manifest?.body ?? null, bodyUrl, MANNEQUIN_URL, fetchBytes);
    ({ body, bytes } = loaded);
    if (bodySelect) bodySelect.kind = loaded.kind;
    if (loaded.note) setStatus('page', `${loaded.note}.`);
  } catch (err) {
    resolveBody(null);
    setStatus('page', `Could not load the body (${bodyUrl}): ${describe(err)}`, 'error');
    throw err;
  }
  viewer.setBody(body);
  defaultBody = body;
  resolveBody({ body, bytes });
  if (viewer.numFrames === 0) setStatus('body', `Body "${body.name}" (${body.positions.length / 3} vertices) in its rest pose. Add an action, or drop an AMASS .npz on the view to play it.`);
  await smplh?.restore();
  const motionUrl = params.get('motion');
  if (motionUrl) {
    try { playNpz(await fetchBytes(motionUrl), motionUrl); } catch (err) { setStatus('file', `Could not play ${motionUrl}: ${describe(err)}`, 'error'); }
  }
}

const els = {
  stage, palette: byId('palette'), timeline: byId('timeline'), inspector: byId('inspector'),
  toolbar: byId('toolbar'), status: byId('gen-status'), now: byId('now'), notes: byId('timeline-notes'),
};
let app = new App({ viewer, bundleUrl: BUNDLE, embed, prefer, body: bodyLoaded, els, status, source: choice.then((c) => c.source), worker: earlyWorker, workerDeferred: earlyWorkerDeferred, demo, storedSteps, onStoredStep: showForget });

// The model and body bar (not in the embed widget): model picker, "Load SMPL-H".
const bar = document.createElement('div');
bar.className = 'model-bar';
const modelSlot = document.createElement('div');
bar.append(modelSlot);
if (!embed) document.querySelector('.topbar')?.after(bar);
/** Whose rest frames the page's motion follows: SMPL-H for a body-less (official) bundle, else our rig. */
function motionKind(): RestFrameKind {
  return app.manifest && !app.manifest.body ? 'smplh' : 'rig';
}

const smplh = embed ? null : new SmplhLoader(bar, {
  setBody: (b) => {
    // a user's SMPL-H body under our rig's motion: the rest-frame mapping (docs/contracts.md)
    let unmapped = '';
    if (b !== defaultBody && defaultBody) {
      try {
        // (lifted so that its soles stand where the rig's do: the motion is grounded on the rig)
        b.poseMap = motionKind() === 'rig' ? withGroundLift(smplhMap(defaultBody.restJoints, 'rig', b.restJoints), defaultBody, b) : undefined;
      } catch (err) {
        b.poseMap = undefined; // shown with the rig's rotations as they are
        unmapped = ` Its rest frames could not be mapped (${describe(err)}): the motion is applied unmapped.`;
      }
    }
    viewer.setBody(b);
    app.body = b;
    setStatus('body', `Body "${b.name}" (${b.positions.length / 3} vertices); the timeline and its motion are unchanged.${unmapped}`, unmapped ? 'error' : 'info');
  },
  fallbackBody: () => defaultBody,
});
let picker: ModelPicker | null = null;

/** Shows the other CC0 body: same skeleton, so the motion, timeline and link are unchanged. */
async function switchBody(kind: BodyKind): Promise<void> {
  saveBodyPref(pageStorage(), kind);
  const c = await choice;
  try {
    const loaded = await loadBodyChoice(kind, c.manifest?.body ?? null, ownBodyUrl(c), MANNEQUIN_URL, fetchBytes);
    if (bodySelect) bodySelect.kind = loaded.kind;
    defaultBody = loaded.body;
    if (smplh?.current) {
      setStatus('body', `Your SMPL-H body stays on view; "${loaded.body.name}" is shown when you remove it.`);
      return;
    }
    viewer.setBody(loaded.body);
    app.body = loaded.body;
    setStatus('body', loaded.note ? `${loaded.note}.` : `Body "${loaded.body.name}"; the timeline and its motion are unchanged.`);
  } catch (err) {
    if (bodySelect && defaultBody) bodySelect.kind = defaultBody.variantOf ? 'mannequin' : 'detailed';
    setStatus('body', `Could not load the ${kind} body: ${describe(err)}. The current body stays.`, 'error');
  }
}
const bodySelect = embed ? null : new BodySelect(bar, bodyPick.kind, (k) => { void switchBody(k); });
// The generated steps the page keeps on this device (core/stepStore) are deleted here; the timeline
// stays. Shown once this visit has kept or shown a step (App onStoredStep).
const forgetStored = embed ? null : document.createElement('button');
if (forgetStored) {
  forgetStored.type = 'button';
  forgetStored.id = 'forget-stored';
  forgetStored.className = 'button secondary';
  forgetStored.textContent = 'Forget stored steps';
  forgetStored.title = 'Delete the generated steps this browser keeps (IndexedDB) to show a link again without the model. The timeline stays.';
  forgetStored.hidden = true;
  forgetStored.addEventListener('click', () => {
    forgetStored.hidden = true;
    void app.forgetStoredSteps().then((done) => { if (!done) showForget(); }); // (failed: offer it again)
  });
  bar.append(forgetStored);
}
function showForget(): void { if (forgetStored) forgetStored.hidden = false; }

/** After an app (re)start: ask for SMPL-H where the bundle brings no body; credit the model. */
function afterStart(): void {
  const m = app.manifest;
  if (!m) return;
  smplh?.setNeeded(m.body === null, m.id);
  if (smplh?.current) app.body = smplh.current;
  const credit = document.getElementById('model-credit');
  if (credit) credit.textContent = m.body === null || m.attribution.includes('MultiAct_RELEASE') ? `Model "${m.id}": ${m.attribution}` : '';
}

/** Re-mounts the app on the user's local model files, keeping the timeline (as far as its labels exist). */
function openLocal(pick: LocalPick): void {
  const keep = app.timeline;
  app.dispose();
  app = new App({ viewer, bundleUrl: BUNDLE, embed, prefer, body: Promise.resolve(null), els, status, source: Promise.resolve(pick.source), initialTimeline: keep.segments.length ? keep : undefined, demo, storedSteps, onStoredStep: showForget });
  app.body = smplh?.current ?? viewer.body;
  appReady = app.start().then(afterStart);
}

const ready = start();
let appReady = app.start().then(afterStart);
// The first draw compiles shaders, which with software WebGL blocks this thread for a while: first
// let the app read the manifest and hand the worker its models (messages to a worker that is still
// starting wait on this thread).
viewer.holdDrawing(app.generatorUnderway, 1000);
// Nothing to generate (empty timeline) or the bundle failed: full viewer quality now. Otherwise the
// viewer adds it itself once the first generated frame is on screen.
// (It waits for a first frame on screen, and with software WebGL it waits for the user: RenderStats.)
void appReady.then(() => { if (!app.loop || app.timeline.segments.length === 0) viewer.requestEnhance(); });
void choice.then((c) => {
  if (c.problems.length) setStatus('page', `${c.problems.join('; ')}.`, 'error');
  if (embed) return;
  picker = new ModelPicker(modelSlot, {
    shareFragment: () => encodeShareLink(app.timeline, app.finish),
    openLocal,
    navigate: (url) => window.location.assign(url),
  }, c);
});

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
      view(dir: CameraView): void;
      /** The camera's position and orbit target (three.js coordinates, Y up). */
      camera(): { position: number[]; target: number[] };
      /** The WebGL renderer's name, whether it is software, and the last second's drawing rate. */
      rendering(): { renderer: string; software: boolean; fps: number };
      bodyVertices(): number;
      bodyName(): string;
      /** The "Body" select's value (null in the embed widget, which has none). */
      bodyChoice(): BodyKind | null;
      modelId(): string | null;
      smplhMessage(): { text: string; error: boolean };
      modelMessage(): { text: string; error: boolean };
      /** Clean-up settings and what finishing did to each shown step. */
      finish(): { settings: FinishSettings; reports: StepFinishReport[] };
      setFinish(s: FinishSettings): void;
      /** The timeline's motion as generated (before clean-up). */
      rawFrames(): number[];
      /** The SMPL-H-layout reference skeleton NPZ export targets without a user body (core/smplhReference). */
      smplhReference(height?: number): number[];
    };
  }
}
window.__multiact = {
  ready,
  get appReady() { return appReady; },
  viewer,
  get app() { return app; },
  frame: () => viewer.frame,
  numFrames: () => viewer.numFrames,
  playing: () => viewer.playing,
  status: () => {
    // the viewer-level message (played file, body, page problems): the newest live one
    const m = status.of('file') ?? status.of('page') ?? status.of('body');
    return { text: m?.text ?? '', error: m?.kind === 'error' };
  },
  genStatus: () => ({ text: byId('gen-status').querySelector('.status-main')?.textContent ?? '', kind: app.status.kind, notice: app.status.noticeText }),
  timeline: () => JSON.parse(JSON.stringify(app.timeline)),
  states: () => Object.fromEntries(app.states),
  idle: () => app.loop?.isIdle() ?? false,
  frames: () => Array.from(viewer.frames),
  shareUrl: () => app.shareUrl(),
  bodyScreenBox: () => viewer.bodyScreenBox(),
  setBodyVisible: (v) => { viewer.bodyVisible = v; },
  view: (dir) => viewer.view(dir),
  camera: () => ({ position: viewer.rig.camera.position.toArray(), target: viewer.rig.controls.target.toArray() }),
  rendering: () => ({ ...viewer.rendererInfo, fps: renderStats.fps }),
  bodyVertices: () => (viewer.body ? viewer.body.positions.length / 3 : 0),
  bodyName: () => viewer.body?.name ?? '',
  bodyChoice: () => bodySelect?.kind ?? null,
  modelId: () => app.manifest?.id ?? null,
  smplhMessage: () => ({ text: smplh?.lastMessage ?? '', error: smplh?.lastError ?? false }),
  modelMessage: () => ({ text: picker?.lastMessage ?? '', error: picker?.lastError ?? false }),
  finish: () => JSON.parse(JSON.stringify({ settings: app.finish, reports: app.finishReports })),
  setFinish: (s) => app.setFinish(s),
  rawFrames: () => Array.from(assemble(app.loop?.results() ?? [])),
  smplhReference: (h) => Array.from(referenceSkeleton(h)),
};

if (import.meta.hot) import.meta.hot.dispose(() => { drop.dispose(); controls.dispose(); camera.dispose(); renderStats.dispose(); viewer.dispose(); app.client?.dispose(); });
