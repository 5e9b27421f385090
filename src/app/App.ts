/**
 * The app controller: owns the timeline (plain state + history), the ephemeral UI state, the
 * generation loop and its worker, and keeps the views and the 3D viewer in step with them.
 */
import type { Body } from '../core/body';
import { describeReport } from '../core/finish/describe';
import { MotionFinisher, finishBodyOf, stepsOf, type StepFinishReport } from '../core/finish/finishMotion';
import { DEFAULT_FINISH, activeOptions, sameSettings, settingsFromUnknown, type FinishSettings } from '../core/finish/options';
import { modelOf, parseManifest, show, type Manifest } from '../core/manifest';
import { assemble, MultiActLoop, type ActorBatch, type MacvaeBatch, type SegmentState, type StepResult } from '../core/multiact';
import { randomSeed } from '../core/rng';
import { decodeShareLink, encodeShareLink } from '../core/shareLink';
import { bundleScope, IdbStepStore } from '../core/stepStore';
import { forgetStoredLinks, rememberStoredLink } from '../core/storedLinks';
import {
  canRedo, canUndo, commit, emptyHistory, emptyTimeline, newSegment, redo, timelineFromUnknown, undo,
  type Edit, type History, type Timeline,
} from '../core/timeline';
import { GeneratorClient } from '../worker/GeneratorClient';
import { sha256Hex } from '../worker/ortRunner';
import type { BackendPreference, ModelFile } from '../worker/protocol';
import type { Viewer } from '../viewer/Viewer';
import { Autosave } from './autosave';
import { pageStorage } from './pageStorage';
import { demoTimeline, modelNote } from './demo';
import { CleanupControls } from './CleanupControls';
import { EmbedApi, embedCode } from './embed';
import { Inspector } from './Inspector';
import { nowLabel, spanIndexAt, spans, totalFrames, type Span } from './layout';
import { Palette } from './Palette';
import { ScrubBar } from './ScrubBar';
import { StatusLine } from './StatusLine';
import { TimelineView } from './TimelineView';
import { TimelineViewport } from './TimelineViewport';
import { Toolbar } from './Toolbar';
import { ExportDialog } from './ExportDialog';
import { type ExportOptions, exportFileName, prepareExport } from '../core/motionExport';
import { seconds } from './time';
import type { ModelSource } from '../core/modelRegistry';

export interface AppElements {
  stage: HTMLElement;
  palette: HTMLElement;
  timeline: HTMLElement;
  inspector: HTMLElement;
  toolbar: HTMLElement;
  status: HTMLElement;
  now: HTMLElement;
  /** Under the strip, outside its scroller (the "?" legend, the model note); default: none. */
  notes?: HTMLElement;
}

export interface AppOptions {
  viewer: Viewer;
  els: AppElements;
  bundleUrl: string;
  embed: boolean;
  prefer: BackendPreference;
  /** The body the page loads (with its bytes, checked against the manifest); null if it failed. */
  body: Promise<{ body: Body; bytes: Uint8Array } | null>;
  /** Where the bundle's files come from (ModelPicker); default: the folder `bundleUrl`. */
  source?: Promise<ModelSource>;
  /** Start from this timeline (re-mounted on another model), reconciled with the new manifest. */
  initialTimeline?: Timeline;
  /** A generator worker the page started early (its script loads meanwhile); used for the first spawn. */
  worker?: Worker;
  /** The page's status area (shared with the viewer's messages; kept across re-mounts). */
  status?: StatusLine;
  /** A first visit (no link, no autosave) opens the demo timeline (app/demo); false: empty (`?demo=0`). */
  demo?: boolean;
  /**
   * Keep generated steps on this device and show them again on a later visit (core/stepStore; not for
   * the user's local model files). Default true; false with `?stored=0`.
   */
  storedSteps?: boolean;
  /** Called when a step is kept on this device or shown from it (the page offers "Forget stored steps"). */
  onStoredStep?: () => void;
  /**
   * The early `worker` waits to be asked before it starts its WASM runtime (earlyWorker.ts: a link
   * whose steps are all stored). The models' load is then put off until the first motion is on
   * screen; a step that misses the store loads them itself.
   */
  workerDeferred?: boolean;
}

interface Alternatives {
  segmentId: string;
  index: number;
  results: StepResult[] | null;
  previewing: number | null;
}

const FPS = 20;
/**
 * With software WebGL, the shortest time between draws while the generator works (ms). Each draw
 * there holds the main thread until the CPU rasterizer has finished it (about 30 ms quiet, 60-150 ms
 * while the generator takes the other core, measured on 2 cores), and a step's result waits behind
 * it: spacing the draws lets the steps run back to back. Hardware WebGL draws every frame.
 */
const SOFTWARE_BUSY_DRAW_MS = 250;
/** localStorage key of the clean-up settings (the timeline's autosave has its own). */
export const FINISH_KEY = 'multiact-web.finish.v1';

export class App {
  manifest: Manifest | null = null;
  private bodyValue: Body | null = null;
  /** Clean-up (motion finishing) settings: display and export only; generation never depends on them. */
  finish: FinishSettings = { ...DEFAULT_FINISH };
  /** What finishing did to each step shown (empty while the raw output is shown). */
  finishReports: StepFinishReport[] = [];
  private finisher: MotionFinisher | null = null;
  /** The shown (finished) frames of the timeline's steps, valid up to shownLength values. */
  private shown = new Float32Array(0);
  private cleanup: CleanupControls | null = null;
  timeline: Timeline = emptyTimeline('');
  history: History = emptyHistory();
  readonly states = new Map<string, SegmentState>();
  selection: string | null = null;
  /**
   * Playback loops over the selected chip's frames (its transition included). View state, like
   * Follow or the speed: not in the timeline, its history or the share link; off once no chip is
   * selected.
   */
  private loopChip = false;
  /** A narrow screen shows the inspector as a bottom sheet: open when a chip was picked on the timeline (not when one was just added). */
  private sheetOpen = false;
  alternatives: Alternatives | null = null;
  loop: MultiActLoop | null = null;
  client: GeneratorClient | null = null;
  readonly stepTimes: number[] = [];
  readonly status: StatusLine;
  private spans: Span[] = [];
  private view: TimelineView | null = null;
  /** The strip's scale, zoom and playhead following. */
  private viewport: TimelineViewport | null = null;
  /** Pixels per frame the chips' labels need (TimelineView.labelScale, from the last layout). */
  private labelPx = 0;
  private scrub: ScrubBar | null = null;
  private inspector: Inspector | null = null;
  private toolbar: Toolbar | null = null;
  private embedApi: EmbedApi | null = null;
  private readonly autosave = new Autosave();
  private nowKey = -1;
  private imported = false;
  /** The imported motion shown (page rest frames), while `imported`. */
  private importedFrames: Float32Array | null = null;
  /** The body the bundle's motion is made for (its own body asset), and the one finishing uses. */
  private motionBody: Body | null = null;
  private finishedOn: Body | null = null;
  private exportDialog: ExportDialog | null = null;
  private scrubResume = false;
  private readonly viewer: Viewer;
  private readonly els: AppElements;
  private readonly win: Window;

  /**
   * Settles once the generator worker has the models to load (its first progress message), or when
   * there is none to start (the bundle failed) or it failed: the page may then do heavy main-thread
   * work (the viewer's first shader compile) without holding back the worker.
   */
  readonly generatorUnderway: Promise<void>;
  private underway: () => void = () => {};

  constructor(private opts: AppOptions) {
    this.generatorUnderway = new Promise((r) => { this.underway = r; });
    this.viewer = opts.viewer;
    this.els = opts.els;
    this.win = opts.els.stage.ownerDocument.defaultView!;
    this.status = opts.status ?? new StatusLine(opts.els.status);
  }

  private source: ModelSource | null = null;
  private readonly cleanups: (() => void)[] = [];

  /**
   * The body the motion is shown on. Its rest joints and soles drive the finishing pass, unless it
   * carries a pose map (a user's SMPL-H body under the rig's motion): the motion is finished on the
   * body it was made for, then mapped.
   */
  get body(): Body | null { return this.bodyValue; }
  set body(b: Body | null) {
    if (b === this.bodyValue) return;
    this.bodyValue = b;
    const fb = b?.poseMap && this.motionBody ? this.motionBody : b;
    if (fb === this.finishedOn && this.finisher) return;
    this.finishedOn = fb;
    this.finisher = null;
    try {
      if (fb) this.finisher = new MotionFinisher(finishBodyOf(fb));
    } catch (e) {
      this.status.warn('body', 'Clean-up is off: the body does not fit it', [(e as Error).message]);
    }
    if (this.manifest && activeOptions(this.finish) && (this.loop?.results().length ?? 0) > 0) this.rebuildMotion(this.loop!.results().length);
  }

  private url(file: string): string {
    if (this.source) return this.source.resolve(file);
    return new URL(file, new URL(this.opts.bundleUrl, this.win.location.href)).href;
  }

  private listen<K extends keyof WindowEventMap>(type: K, fn: (ev: WindowEventMap[K]) => void): void {
    this.win.addEventListener(type, fn);
    this.cleanups.push(() => this.win.removeEventListener(type, fn));
  }

  /** Stops the generator and removes the app's views and listeners (before re-mounting on another model). */
  dispose(): void {
    this.autosave.saveNow(this.timeline);
    for (const f of this.cleanups.splice(0)) f();
    this.client?.dispose();
    this.client = null;
    this.cleanup?.dispose();
    this.cleanup = null;
    this.viewport?.dispose();
    this.viewport = null;
    this.loop = null;
    this.manifest = null;
    for (const e of [this.els.palette, this.els.timeline, this.els.inspector, this.els.toolbar, this.els.notes]) e?.replaceChildren();
    this.status.expire('model', 'timeline', 'action');
    this.els.now.textContent = '';
  }

  private async fetchBytes(file: string, what: string): Promise<Uint8Array> {
    const url = this.url(file);
    let res: Response;
    try {
      res = await fetch(url);
    } catch (e) {
      throw new Error(`App: could not fetch the ${what} ${file}: ${(e as Error).message}`);
    }
    if (!res.ok) throw new Error(`App: the ${what} ${file} answered HTTP ${res.status}`);
    return new Uint8Array(await res.arrayBuffer());
  }

  /** Loads the bundle and starts generating. Never throws: failures are shown, the timeline kept. */
  async start(): Promise<void> {
    this.status.info('model', 'Loading the model bundle\u2026');
    let m: Manifest;
    try {
      if (this.opts.source) this.source = await this.opts.source;
      const text = new TextDecoder().decode(await this.fetchBytes('manifest.json', 'model manifest'));
      m = parseManifest(text);
    } catch (e) {
      this.status.error('model', `Could not load the model bundle (${this.source?.describe ?? this.opts.bundleUrl}manifest.json)`, [(e as Error).message],
        'Your timeline is kept (in this link and in this browser); reload once the bundle is fixed.');
      this.underway();
      return;
    }
    this.manifest = m;
    performance.mark('app:manifest');
    this.timeline = emptyTimeline(m.id);
    this.buildViews(m);
    const problems = this.initialTimeline(m);
    this.cleanup?.set(this.finish);
    void this.checkBody(m);
    this.startGenerator(m);
    this.render();
    if (problems.length) this.status.notice('Some of the saved or shared timeline could not be used', problems);
    this.listen('hashchange', () => this.onHashChange());
    if (this.opts.embed) {
      this.embedApi = new EmbedApi(this.win, {
        play: () => this.viewer.play(),
        pause: () => this.viewer.pause(),
        setTimeline: (msg) => {
          const r = msg.link !== undefined ? decodeShareLink(msg.link, m) : null;
          if (r && !r.timeline) { this.embedApi?.post({ type: 'multiact:error', message: r.problems.join('; ') || 'embed: empty link' }); return; }
          const t = r?.timeline ?? this.fromObject(msg.timeline, m);
          if (r?.problems.length) this.embedApi?.post({ type: 'multiact:error', message: r.problems.join('; ') });
          if (r && !sameSettings(r.finish, this.finish)) this.setFinish(r.finish, false);
          this.edit({ kind: 'replace', timeline: t });
        },
      });
      this.embedApi.post({ type: 'multiact:ready', protocol: 1, modelId: m.id, labels: [...m.labels] });
    }
  }

  private fromObject(v: unknown, m: Manifest): Timeline {
    const { timeline, problems } = timelineFromUnknownSafe(v, m);
    if (problems.length) this.embedApi?.post({ type: 'multiact:error', message: problems.join('; ') });
    return timeline;
  }

  private initialTimeline(m: Manifest): string[] {
    // clean-up settings: this browser's last ones, unless a share link brings its own
    const problems: string[] = [];
    if (!this.opts.embed) {
      try {
        const text = this.win.localStorage?.getItem(FINISH_KEY);
        if (text) {
          const f = settingsFromUnknown(JSON.parse(text));
          this.finish = f.settings;
          problems.push(...f.problems.map((p) => `autosave: ${p}`));
        }
      } catch { /* storage unavailable or not JSON: the default clean-up */ }
    }
    if (this.opts.initialTimeline) {
      const r = timelineFromUnknownSafe(this.opts.initialTimeline, m);
      this.timeline = r.timeline;
      return [...problems, ...r.problems];
    }
    const hash = this.win.location.hash;
    if (hash && hash !== '#') {
      const r = decodeShareLink(hash, m);
      this.finish = r.finish;
      if (r.timeline) { this.timeline = r.timeline; return r.problems; }
      return r.problems;
    }
    if (this.opts.embed) return [];
    const saved = this.autosave.load(m);
    if (saved) { this.timeline = saved.timeline; return [...problems, ...saved.problems]; }
    const demo = this.opts.demo === false ? null : demoTimeline(m);
    if (demo) this.timeline = demo;
    return problems;
  }

  private buildViews(m: Manifest): void {
    const els = this.els;
    if (!this.opts.embed) {
      new Palette(els.palette, m, {
        add: (label) => this.insert(label, this.insertIndexAfterSelection()),
        dragStart: (label, ev) => this.view?.beginAdd(label, ev),
      });
    }
    this.scrub = new ScrubBar(els.timeline, {
      seek: (f) => this.viewer.seek(f),
      scrub: (on) => {
        if (on) { this.scrubResume = this.viewer.playing; this.viewer.pause(); } else if (this.scrubResume) this.viewer.play();
      },
    });
    this.viewport = new TimelineViewport(els.timeline, { zoomed: () => this.render() });
    this.view = new TimelineView(els.timeline, els.notes ?? els.timeline, m, {
      edit: (e) => this.edit(e),
      select: (id, openSheet = true) => {
        if (id === this.selection && (!openSheet || this.sheetOpen)) return;
        this.selection = id;
        this.sheetOpen = id !== null && (openSheet || this.sheetOpen);
        this.render();
      },
      insert: (label, index) => this.insert(label, index),
    });
    if (this.opts.embed) this.view.root.classList.add('readonly');
    const note = this.opts.embed ? '' : modelNote(m);
    if (note) {
      const p = this.win.document.createElement('p');
      p.className = 'model-note';
      p.textContent = note;
      (els.notes ?? els.timeline).append(p);
    }
    this.inspector = new Inspector(els.inspector, m, {
      edit: (e) => this.edit(e),
      resample: (id) => this.edit({ kind: 'update', id, patch: { seed: randomSeed() } }),
      alternatives: (id) => void this.runAlternatives(id),
      previewAlternative: (k) => this.previewAlternative(k),
      keepAlternative: (k) => this.keepAlternative(k),
      close: () => {
        const id = this.selection;
        this.selection = null;
        this.sheetOpen = false;
        this.render();
        if (id) this.view?.focusChip(id, false); // (back where the keyboard was; the chip stays unselected)
      },
      loopChip: (on) => this.setLoopChip(on),
    });
    this.toolbar = new Toolbar(els.toolbar, this.opts.embed, {
      undo: () => this.undo(),
      redo: () => this.redo(),
      share: () => void this.share(),
      embedCode: () => void this.copyEmbedCode(),
      clear: () => this.edit({ kind: 'replace', timeline: emptyTimeline(m.id) }),
      exportMotion: () => this.openExport(),
    });
    this.cleanup = new CleanupControls(els.status, 'before', (f) => this.setFinish(f));
    this.cleanup.set(this.finish);
    this.listen('keydown', (ev) => this.onKey(ev));
    this.listen('resize', () => this.render());
    this.cleanups.push(this.viewer.on('frame', (d) => this.onFrame(d.frame)));
  }

  /** Checks the body that the page loaded against the manifest (a mismatch is reported, not fatal). */
  private async checkBody(m: Manifest): Promise<void> {
    const loaded = await this.opts.body.catch(() => null);
    if (!loaded) return; // the page already said why
    this.motionBody = loaded.body;
    if (this.bodyValue?.poseMap) { const b = this.bodyValue; this.bodyValue = null; this.body = b; } // (finish on the rig body)
    if (!this.bodyValue) this.body = loaded.body; // (a user's SMPL-H body, set meanwhile, stays)
    const { bytes } = loaded;
    const mb = m.body;
    if (!mb) return; // body-null bundle (official): the user brings SMPL-H, the CC0 body stands in
    const variant = loaded.body.variantOf; // the mannequin: it names the body it re-skins (app/BodyChoice)
    if (variant) {
      if (variant.sha256 !== mb.sha256) {
        this.status.warn('body', 'The body file does not match the model bundle', [
          `"${loaded.body.name}" is made for ${variant.file} with sha256 ${variant.sha256.slice(0, 12)}...; the manifest's ${mb.file} has sha256 ${mb.sha256.slice(0, 12)}...`,
        ], 'The motion is still generated; the body may look wrong.');
      }
      return;
    }
    const sha = bytes.length === mb.bytes ? await sha256Hex(bytes) : null;
    if (bytes.length !== mb.bytes || (sha !== null && sha !== mb.sha256)) {
      this.status.warn('body', 'The body file does not match the model bundle', [
        `${mb.file}: ${bytes.length} bytes${sha ? `, sha256 ${sha.slice(0, 12)}...` : ''}; the manifest says ${mb.bytes} bytes, sha256 ${mb.sha256.slice(0, 12)}...`,
      ], 'The motion is still generated; the body may look wrong.');
    }
  }

  /** The viewer now shows a motion from a file: stop feeding it generated steps until the next edit. */
  showImported(frames?: Float32Array): void {
    this.imported = true;
    this.importedFrames = frames ?? null;
  }

  /** Back to the timeline's motion after an imported one. */
  showTimeline(): void {
    if (!this.imported) return;
    this.imported = false;
    this.status.expire('file');
    this.rebuildMotion(this.loop?.results().length ?? 0);
  }

  private modelFiles(m: Manifest): ModelFile[] {
    return m.models.map((e) => ({
      kind: e.kind, url: this.url(e.file), bytes: e.bytes, sha256: e.sha256, latent: e.latent,
      inputs: e.inputs.map((t) => t.name), outputs: e.outputs.map((t) => t.name),
    }));
  }

  private startGenerator(m: Manifest): void {
    const client = new GeneratorClient(
      () => {
        const early = this.opts.worker;
        this.opts.worker = undefined;
        return early ?? new Worker(new URL('../worker/generator.worker.ts', import.meta.url), { type: 'module' });
      },
      this.modelFiles(m), this.opts.prefer,
      {
        progress: (msg) => { this.underway(); this.status.info('model', `Model: ${msg}\u2026`); },
        restarted: (reason) => this.status.notice('The generator stopped and was restarted', [reason]),
        loaded: (info) => {
          this.underway();
          for (const [name, t] of info.marks ?? []) performance.mark(`worker:${name}`, { startTime: t - performance.timeOrigin });
          const warm = Object.entries(info.warmupMs).map(([k, v]) => `${k} ${v!.toFixed(0)} ms`).join(', ');
          this.status.info('model', `Model ready on ${info.backend}${info.backend === 'wasm' ? ` (${info.threads} thread${info.threads > 1 ? 's' : ''})` : ''}${warm ? `; warm-up step ${warm}` : ''}.`, info.notes);
        },
      },
    );
    this.client = client;
    performance.mark('app:generator');
    // The first MACVAE step waits (at most 300 ms) until the first motion is on screen: on a
    // 2-core machine with software WebGL, starting it at once slowed those first frames 2-3x.
    const runner = {
      actor: (b: ActorBatch) => client.actor(b),
      macvae: async (b: MacvaeBatch) => {
        if (this.viewer.numFrames > 0) await this.viewer.motionPresented(300);
        return client.macvae(b);
      },
    };
    const store = this.opts.storedSteps !== false && !this.source?.local ? new IdbStepStore(bundleScope(m)) : null;
    store?.warm();
    this.loop = new MultiActLoop(runner, m, {
      reset: (keep) => this.rebuildMotion(keep),
      step: (i, r, seg) => {
        // A stored step is motion to show now: the first draw need not wait for the generator (main.ts holdDrawing).
        if (r.stored) this.underway();
        if (store) this.opts.onStoredStep?.();
        // While an imported file or an alternative take is shown, the motion is rebuilt afterwards.
        const note = this.imported || this.alternatives?.previewing != null ? this.finishStep(i, false) : this.finishStep(i, true);
        this.stepTimes.push(r.ms);
        performance.mark(`app:step${i}`);
        const total = this.timeline.segments.length;
        this.status.info('timeline', `${r.stored ? 'Shown' : 'Generated'} ${i + 1}/${total}: ${seg.label} (${r.transLen ? `${seconds(r.transLen)} transition + ` : ''}${seconds(r.currLen)}) ${r.stored ? 'as generated on an earlier visit' : `in ${r.ms.toFixed(0)} ms`}${note ? `; clean-up: ${note}` : ''}.`);
        this.embedApi?.post({ type: 'multiact:stepDone', index: i, total, frames: this.viewer.numFrames });
        this.render();
      },
      state: (id, s, err) => {
        this.states.set(id, s);
        if (s === 'generating' || s === 'error') this.spaceDraws(s === 'generating');
        if (s === 'error' && err) {
          const i = this.timeline.segments.findIndex((x) => x.id === id);
          const label = this.timeline.segments[i]?.label ?? id;
          this.status.error('timeline', `Step ${i + 1} (${label}) failed`, [err.message], 'The timeline is kept; edit it or press Retry.', () => this.loop?.retry());
          this.embedApi?.post({ type: 'multiact:error', message: `step ${i + 1} (${label}) failed: ${err.message}` });
        }
        this.renderSoon();
      },
      idle: () => {
        this.spaceDraws(false);
        const n = this.timeline.segments.length;
        // every step of this link is now in the store: a later visit of it may put off the runtime
        if (store && n && this.loop?.results().length === n) rememberStoredLink(pageStorage(this.win), this.win.location.hash);
        if (n) this.status.info('timeline', `All ${n} action${n > 1 ? 's' : ''} generated: ${seconds(this.viewer.numFrames)} of motion.`);
      },
    }, { store });
    const load = () => client.load().catch((e) => {
      this.underway();
      this.status.error('model', 'Could not start the model', [(e as Error).message], 'The timeline is kept; press Retry to try again.', () => this.loop?.retry());
    });
    // A deferred worker (a link whose steps are stored) loads once the first motion is on screen.
    if (this.opts.workerDeferred && store) void this.generatorUnderway.then(() => this.viewer.motionPresented(2000)).then(load);
    else void load();
    this.opts.workerDeferred = false; // (a re-mounted app's worker is a new one)
    this.loop.setTimeline(this.timeline);
  }

  private renderPending = false;

  /** Spaces the viewer's draws while the generator works, with software WebGL only (SOFTWARE_BUSY_DRAW_MS). */
  private spaceDraws(busy: boolean): void {
    this.viewer.drawEveryMs = busy && this.viewer.rendererInfo.software ? SOFTWARE_BUSY_DRAW_MS : 0;
  }

  private renderSoon(): void {
    if (this.renderPending) return;
    this.renderPending = true;
    queueMicrotask(() => { this.renderPending = false; this.render(); });
  }

  /** Re-creates the viewer's motion from the first `keep` steps (after an edit upstream). */
  private rebuildMotion(keep: number, extra?: StepResult): void {
    if (this.imported) return;
    const results = (this.loop?.results() ?? []).slice(0, keep);
    if (extra) results.push(extra);
    const frames = this.shownFrames(results, extra === undefined);
    const n = frames.length / 315;
    if (n === 0) { this.viewer.clearMotion(); return; }
    const playing = this.viewer.playing || this.viewer.numFrames === 0;
    this.viewer.setMotion({ fps: FPS, numFrames: n, frames }, { autoplay: playing, startFrame: Math.min(this.viewer.frame, n - 1) });
  }

  /** Applies an undoable edit. Programmer errors (bad edit) surface as a status message. */
  edit(e: Edit): void {
    try {
      const r = commit(this.timeline, this.history, e);
      this.setState(r.timeline, r.history);
    } catch (err) {
      this.status.error('action', 'That edit could not be applied', [(err as Error).message]);
    }
  }

  undo(): void { if (canUndo(this.history)) { const r = undo(this.timeline, this.history); this.setState(r.timeline, r.history); } }
  redo(): void { if (canRedo(this.history)) { const r = redo(this.timeline, this.history); this.setState(r.timeline, r.history); } }

  private setState(t: Timeline, h: History): void {
    if (this.imported) { this.imported = false; this.rebuildMotion(this.loop?.results().length ?? 0); }
    // what the last action, generation or played file said no longer holds after an edit
    this.status.expire('action', 'timeline', 'file');
    this.timeline = t;
    this.history = h;
    // (the sheet closes with it: a stale "open" would open it on the next chip's press, under the finger)
    if (this.selection && !t.segments.some((s) => s.id === this.selection)) { this.selection = null; this.sheetOpen = false; }
    if (this.alternatives) { this.alternatives = null; }
    if (!this.opts.embed) this.autosave.save(t);
    // A share link in the address bar follows the edits, so a reload never brings back an old one.
    if (this.win.location.hash.startsWith('#v')) this.win.history.replaceState(null, '', encodeShareLink(t, this.finish));
    this.loop?.setTimeline(t);
    this.render();
  }

  private insertIndexAfterSelection(): number {
    const i = this.timeline.segments.findIndex((s) => s.id === this.selection);
    return i < 0 ? this.timeline.segments.length : i + 1;
  }

  insert(label: string, index: number): void {
    const m = this.manifest;
    if (!m) return;
    const seg = newSegment(this.timeline, m, label, randomSeed());
    this.edit({ kind: 'insert', index, segment: seg });
    this.selection = seg.id;
    this.sheetOpen = false;
    this.render();
  }

  private async runAlternatives(id: string): Promise<void> {
    const index = this.timeline.segments.findIndex((s) => s.id === id);
    if (index < 0 || !this.loop) return;
    this.alternatives = { segmentId: id, index, results: null, previewing: null };
    this.render();
    try {
      const results = await this.loop.alternatives(index, 4);
      if (this.alternatives?.segmentId !== id) return;
      this.alternatives.results = results;
      this.status.info('action', `4 alternatives of step ${index + 1} in one batch: ${results[0].ms.toFixed(0)} ms. Preview one, then keep it.`);
    } catch (e) {
      this.alternatives = null;
      this.status.error('action', 'Alternatives failed', [(e as Error).message]);
    }
    this.render();
  }

  private previewAlternative(k: number | null): void {
    const a = this.alternatives;
    if (!a?.results) return;
    a.previewing = k;
    if (k === null) this.rebuildMotion(this.timeline.segments.length);
    else {
      this.rebuildMotion(a.index, a.results[k]);
      this.viewer.seek(this.spans[a.index]?.start ?? 0);
      this.viewer.play();
    }
    this.render();
  }

  private keepAlternative(k: number): void {
    const a = this.alternatives;
    if (!a?.results) return;
    const seed = a.results[k].seed;
    this.alternatives = null;
    this.rebuildMotion(a.index);
    this.edit({ kind: 'update', id: a.segmentId, patch: { seed } });
  }

  /**
   * Deletes the steps this page keeps on this device (every bundle's; core/stepStore) and its notes of
   * links stored whole (core/storedLinks). The timeline and the motion on view stay; a later visit of
   * a link generates its steps again. Resolves to whether the steps were deleted (a failure is said
   * on the status line).
   */
  async forgetStoredSteps(): Promise<boolean> {
    forgetStoredLinks(pageStorage(this.win));
    try {
      await new IdbStepStore('*').clear(); // (clear() empties every bundle's scope; this one is never read)
      this.status.info('page', 'Stored steps deleted from this device. The timeline and its motion stay; a later visit of a link generates its steps again.');
      return true;
    } catch (e) {
      this.status.error('page', 'Could not delete the stored steps', [(e as Error).message], 'The timeline is kept.');
      return false;
    }
  }

  shareUrl(): string {
    const u = new URL(this.win.location.href);
    if (u.searchParams.has('demo')) u.searchParams.delete('demo'); // (a link never opens the demo)
    u.hash = encodeShareLink(this.timeline, this.finish);
    return u.toString();
  }

  private async share(): Promise<void> {
    const url = this.shareUrl();
    this.win.history.replaceState(null, '', new URL(url).hash);
    try {
      await this.win.navigator.clipboard.writeText(url);
      this.status.info('action', 'Share link copied to the clipboard (and shown in the address bar).', [url]);
    } catch {
      this.status.info('action', 'Share link (copy it from here or from the address bar):', [url]);
    }
  }

  private async copyEmbedCode(): Promise<void> {
    const code = embedCode(this.win.location.href, encodeShareLink(this.timeline, this.finish));
    try {
      await this.win.navigator.clipboard.writeText(code);
      this.status.info('action', 'Embed code copied:', [code]);
    } catch {
      this.status.info('action', 'Embed code (copy it from here):', [code]);
    }
  }

  private onHashChange(): void {
    const m = this.manifest;
    if (!m) return;
    const hash = this.win.location.hash;
    if (!hash || hash === encodeShareLink(this.timeline, this.finish)) return;
    const r = decodeShareLink(hash, m);
    if (r.problems.length) this.status.notice('The link could not be used in full', r.problems);
    if (!sameSettings(r.finish, this.finish)) this.setFinish(r.finish, false);
    if (r.timeline && encodeShareLink(r.timeline) !== encodeShareLink(this.timeline)) this.edit({ kind: 'replace', timeline: r.timeline });
  }

  /** The export dialog's view of the page: the shown motion, its chips, the selection. */
  private exportInput() {
    // the motion as shown: an imported file, or the timeline's (finished unless "as generated")
    const imported = this.imported && this.importedFrames;
    const frames = imported ? this.importedFrames! : this.shownFrames(this.loop?.results() ?? [], false);
    const n = frames.length / 315;
    const chips = imported ? [] : this.spans.filter((s) => s.start < n).map((s) => ({ index: s.index, label: s.label, start: s.start, end: Math.min(s.end, n) }));
    const sel = chips.filter((c) => this.spans[c.index]?.id === this.selection).map((c) => c.index);
    return { frames, chips, selected: sel };
  }

  private openExport(): void {
    if (this.exportInput().frames.length === 0) { this.status.warn('action', 'Nothing to export yet', ['Generate at least one step first.']); return; }
    let storage: Storage | null = null;
    try { storage = this.opts.embed ? null : this.win.localStorage; } catch { /* storage unavailable */ }
    this.exportDialog ??= new ExportDialog(this.win.document.body, {
      selection: () => { const x = this.exportInput(); return { count: x.selected.length, labels: x.selected.map((i) => x.chips.find((c) => c.index === i)!.label) }; },
      fileName: (o) => { const x = this.exportInput(); return exportFileName(prepareExport(x.frames, FPS, x.chips, x.selected, o), o, x.chips.length); },
      run: (o) => this.exportAs(o),
    }, storage);
    this.exportDialog.open();
  }

  /** Builds and downloads the file the options ask for; returns the line the status shows. */
  async exportAs(opts: ExportOptions): Promise<string> {
    const x = this.exportInput();
    if (x.frames.length === 0) throw new Error('nothing to export yet: generate at least one step first');
    try {
      const { exportMotion } = await import('./exportMotion');
      const r = exportMotion(this.win.document, {
        opts, frames: x.frames, chips: x.chips, selected: x.selected, body: this.body,
        motionRest: this.motionBody?.restJoints ?? null, motionKind: this.manifest && !this.manifest.body ? 'smplh' : 'rig',
      });
      const line = `Exported ${r.name} (${r.frames} frames at ${opts.fps} fps${r.clips.length > 1 ? `, ${r.clips.length} animations` : ''}).`;
      this.status.info('action', line);
      return line;
    } catch (e) {
      this.status.error('action', `Export as ${opts.format.toUpperCase()} failed`, [(e as Error).message]);
      throw e;
    }
  }

  private onKey(ev: KeyboardEvent): void {
    const t = ev.target as HTMLElement | null;
    if (t && (t.tagName === 'INPUT' || t.tagName === 'SELECT' || t.tagName === 'TEXTAREA')) return;
    if (this.opts.embed) return;
    const mod = ev.ctrlKey || ev.metaKey;
    if (mod && (ev.key === 'z' || ev.key === 'Z')) { ev.preventDefault(); if (ev.shiftKey) this.redo(); else this.undo(); }
    else if (mod && (ev.key === 'y' || ev.key === 'Y')) { ev.preventDefault(); this.redo(); }
    else if (!mod && !ev.altKey && (ev.key === 'l' || ev.key === 'L') && this.selection) { ev.preventDefault(); this.setLoopChip(!this.loopChip); }
  }

  /** Loop playback over the selected chip (on) or the whole motion (off); starts playing it. */
  setLoopChip(on: boolean): void {
    this.loopChip = on && this.selection !== null;
    this.render();
    if (this.loopChip) this.viewer.play();
  }

  private onFrame(frame: number): void {
    // Runs on every played frame: allocation-free unless the segment under the playhead changes.
    this.scrub?.setFrame(frame);
    if (this.viewer.playing) this.viewport?.follow(frame);
    const i = spanIndexAt(this.spans, frame);
    const key = i < 0 ? -1 : i * 2 + (frame < this.spans[i].actionStart ? 1 : 0);
    if (key !== this.nowKey) {
      this.nowKey = key;
      this.els.now.textContent = nowLabel(this.spans, frame);
      this.view?.root.querySelectorAll('.seg.playing').forEach((e) => e.classList.remove('playing'));
      if (i >= 0) this.view?.root.querySelector(`.seg[data-id="${CSS.escape(this.spans[i].id)}"]`)?.classList.add('playing');
    }
  }

  /**
   * Finishes step i (the earlier ones are finished already) and, when `show`, appends its frames
   * to the viewer. Returns what finishing changed in it worth saying ('' for nothing).
   */
  private finishStep(i: number, show: boolean): string {
    const results = (this.loop?.results() ?? []).slice(0, i + 1);
    const r = results[i];
    const opt = activeOptions(this.finish);
    if (!opt || !this.finisher || results.length !== i + 1) {
      this.finishReports.length = Math.min(this.finishReports.length, i);
      if (show) this.viewer.appendFrames(concatStep(r));
      return '';
    }
    const raw = assemble(results);
    if (this.shown.length < raw.length) {
      const grown = new Float32Array(Math.max(raw.length, 2 * this.shown.length));
      grown.set(this.shown);
      this.shown = grown;
    }
    this.finishReports = this.finisher.finish(raw, stepsOf(results), opt, this.shown, i);
    const start = raw.length - (r.transition.length + r.action.length);
    if (show) this.viewer.appendFrames(this.shown.slice(start, raw.length));
    return describeReport(this.finishReports[i]).join(', ');
  }

  /** The frames to show (and export) for step results: finished, or raw "as generated". */
  private shownFrames(results: readonly StepResult[], keepReports: boolean): Float32Array {
    const raw = assemble(results);
    const opt = activeOptions(this.finish);
    if (!opt || !this.finisher || raw.length === 0) {
      if (keepReports) this.finishReports = [];
      return raw;
    }
    const out = new Float32Array(raw.length);
    // a fresh pass (from step 0): the finisher's carried state then matches these results
    this.finisher.invalidate();
    const reports = this.finisher.finish(raw, stepsOf(results), opt, out, 0);
    if (keepReports) {
      this.finishReports = reports;
      if (this.shown.length < out.length) this.shown = new Float32Array(out.length);
      this.shown.set(out);
    } else {
      this.finisher.invalidate(); // (an export or preview pass: the next step re-finishes from 0)
    }
    return out;
  }

  /** Changes the clean-up settings: re-finishes what is shown (never regenerates). */
  setFinish(f: FinishSettings, save = true): void {
    if (sameSettings(f, this.finish)) return;
    this.finish = { ...f };
    this.cleanup?.set(this.finish);
    if (save && !this.opts.embed) {
      try { this.win.localStorage?.setItem(FINISH_KEY, JSON.stringify(this.finish)); } catch { /* storage unavailable */ }
    }
    if (this.win.location.hash.startsWith('#v')) this.win.history.replaceState(null, '', encodeShareLink(this.timeline, this.finish));
    if (!this.imported && this.alternatives?.previewing == null) this.rebuildMotion(this.loop?.results().length ?? 0);
    const on = activeOptions(this.finish);
    this.status.info('action', on ? `Clean-up: ${[on.seams && 'seams', on.ground && 'ground', on.feet && 'feet'].filter(Boolean).join(', ')} (display and export only; the motion is not regenerated).`
      : 'Showing the motion as generated (no clean-up).');
    this.render();
  }

  render(): void {
    const m = this.manifest;
    if (!m || !this.view) return;
    this.spans = spans(this.timeline, m);
    this.nowKey = -1;
    const total = totalFrames(this.spans);
    const vp = this.viewport!;
    let pxPerFrame = vp.scale(total, this.labelPx);
    this.view.render({ timeline: this.timeline, spans: this.spans, states: this.states, selection: this.selection, pxPerFrame });
    // widen the strip so that the chips' labels fit (measured once they are laid out)
    const need = this.view.labelScale();
    if (Math.abs(need - this.labelPx) > 0.01) {
      this.labelPx = need;
      const px = vp.scale(total, need);
      if (px !== pxPerFrame) {
        pxPerFrame = px;
        this.view.render({ timeline: this.timeline, spans: this.spans, states: this.states, selection: this.selection, pxPerFrame });
      }
    }
    this.scrub?.layout(total, this.viewer.numFrames, pxPerFrame);
    const i = this.timeline.segments.findIndex((s) => s.id === this.selection);
    const seg = i >= 0 ? this.timeline.segments[i] : null;
    this.els.inspector.classList.toggle('has-selection', seg !== null && this.sheetOpen);
    this.inspector?.show(seg, i, this.timeline.segments.length, i > 0 ? this.timeline.segments[i - 1].label : null, seg ? this.states.get(seg.id) : undefined, modelOf(m, 'actor') !== undefined);
    const fr = i >= 0 ? this.finishReports[i] : undefined;
    this.inspector?.showFinish(!seg ? '' : activeOptions(this.finish) === null ? 'Clean-up: off (shown as generated).'
      : fr ? `Clean-up: ${describeReport(fr, true).join(' \u00b7 ')}.` : '');
    const a = this.alternatives;
    this.inspector?.showAlternatives(a && a.segmentId === seg?.id ? a.results?.map((r) => r.seed) ?? null : null,
      a !== null && a.results === null, a?.previewing ?? null);
    this.toolbar?.update(canUndo(this.history), canRedo(this.history), this.timeline.segments.length > 0);
    // the selected chip's loop: its range follows the chip through edits; no selection ends it
    if (!seg) this.loopChip = false;
    const span = this.loopChip ? this.spans[i] : undefined;
    if (span) this.viewer.player.setRange(span.start, span.end); else this.viewer.player.setRange(null);
    this.inspector?.showLoop(this.loopChip);
    this.view.root.classList.toggle('looping-chip', this.loopChip);
    this.onFrame(this.viewer.frame);
  }
}

function concatStep(r: StepResult): Float32Array {
  const out = new Float32Array(r.transition.length + r.action.length);
  out.set(r.transition, 0);
  out.set(r.action, r.transition.length);
  return out;
}

function timelineFromUnknownSafe(v: unknown, m: Manifest): { timeline: Timeline; problems: string[] } {
  try {
    return timelineFromUnknown(v, m);
  } catch (e) {
    return { timeline: emptyTimeline(m.id), problems: [`embed: timeline could not be read (${show((e as Error).message, 80)})`] };
  }
}
