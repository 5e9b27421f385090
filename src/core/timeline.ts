/**
 * The timeline: plain, versioned, serialisable state, edited only through `Edit` commands that
 * carry their own inverse, with an undo/redo history. Ephemeral UI state (drag, selection) lives in
 * the app, never here.
 */
import { isSeed } from './rng';
import { show, type Manifest } from './manifest';

export const TIMELINE_VERSION = 1;
/** Model window (frames) and the 4 frames of S_p that PrevNet reads (DESIGN §5). */
export const WINDOW = 120;
export const MIN_PREV = 4;
export const MIN_DURATION = 8;
export const MAX_TRANSITION = 40;
export const MAX_SEGMENTS = 64;

export interface Segment {
  /** Unique within the timeline; not part of the motion (a share link re-numbers them). */
  id: string;
  label: string;
  /** A style from the manifest, or '' when the model has none. */
  style: string;
  /** Action frames l_c. */
  duration: number;
  /** Transition frames l_t override; absent = the label's default from the manifest. */
  transition?: number;
  /** uint32 seed of this step's latent noise. */
  seed: number;
}

export interface Timeline {
  version: typeof TIMELINE_VERSION;
  modelId: string;
  segments: Segment[];
}

export type SegmentPatch = Partial<Pick<Segment, 'label' | 'style' | 'duration' | 'seed'>> & {
  /** A number sets the override, null clears it. */
  transition?: number | null;
};

export type Edit =
  | { kind: 'insert'; index: number; segment: Segment }
  | { kind: 'remove'; id: string }
  | { kind: 'move'; id: string; to: number }
  | { kind: 'update'; id: string; patch: SegmentPatch }
  | { kind: 'replace'; timeline: Timeline };

export interface History {
  past: { edit: Edit; inverse: Edit }[];
  future: { edit: Edit; inverse: Edit }[];
}

export const HISTORY_LIMIT = 200;

export function emptyTimeline(modelId: string): Timeline {
  return { version: TIMELINE_VERSION, modelId, segments: [] };
}

export function emptyHistory(): History {
  return { past: [], future: [] };
}

/** Largest action length for a transition length (l_t + l_c <= W - 4). */
export function maxDuration(transition: number): number {
  return WINDOW - MIN_PREV - transition;
}

/** The transition length of a segment: its override or the label's default. */
export function transitionOf(seg: Segment, m: Pick<Manifest, 'defaultLengths'>): number {
  return seg.transition ?? m.defaultLengths[seg.label]?.transition ?? 0;
}

/** Next free id of the form s<n>. */
export function nextId(t: Timeline): string {
  let max = 0;
  for (const s of t.segments) {
    const m = /^s(\d+)$/.exec(s.id);
    if (m) max = Math.max(max, Number(m[1]));
  }
  return `s${max + 1}`;
}

function indexOf(t: Timeline, id: string): number {
  const i = t.segments.findIndex((s) => s.id === id);
  if (i < 0) throw new Error(`timeline: no segment with id ${show(id)}`);
  return i;
}

function checkSegment(s: Segment): void {
  if (typeof s.id !== 'string' || s.id === '') throw new Error(`timeline: segment id ${show(s.id)} is empty`);
  if (!Number.isInteger(s.duration) || s.duration < MIN_DURATION) {
    throw new RangeError(`timeline: duration ${show(s.duration)} of ${s.id} must be an integer >= ${MIN_DURATION}`);
  }
  if (s.transition !== undefined && (!Number.isInteger(s.transition) || s.transition < 0 || s.transition > MAX_TRANSITION)) {
    throw new RangeError(`timeline: transition ${show(s.transition)} of ${s.id} must be an integer in [0, ${MAX_TRANSITION}]`);
  }
  if (s.transition !== undefined && s.duration > maxDuration(s.transition)) {
    throw new RangeError(`timeline: duration ${s.duration} + transition ${s.transition} of ${s.id} exceed ${WINDOW - MIN_PREV}`);
  }
  if (!isSeed(s.seed)) throw new RangeError(`timeline: seed ${show(s.seed)} of ${s.id} is not a uint32`);
}

/**
 * Applies an edit and returns the new timeline and the edit that undoes it. Pure: the input is not
 * modified. Throws on programmer error (unknown id, index out of range, invalid numbers).
 */
export function applyEdit(t: Timeline, e: Edit): { timeline: Timeline; inverse: Edit } {
  const segs = t.segments.slice();
  switch (e.kind) {
    case 'insert': {
      if (!Number.isInteger(e.index) || e.index < 0 || e.index > segs.length) {
        throw new RangeError(`timeline: insert index ${e.index} outside [0, ${segs.length}]`);
      }
      if (segs.length >= MAX_SEGMENTS) throw new RangeError(`timeline: at most ${MAX_SEGMENTS} segments`);
      if (segs.some((s) => s.id === e.segment.id)) throw new Error(`timeline: id ${show(e.segment.id)} already used`);
      checkSegment(e.segment);
      segs.splice(e.index, 0, { ...e.segment });
      return { timeline: { ...t, segments: segs }, inverse: { kind: 'remove', id: e.segment.id } };
    }
    case 'remove': {
      const i = indexOf(t, e.id);
      const [seg] = segs.splice(i, 1);
      return { timeline: { ...t, segments: segs }, inverse: { kind: 'insert', index: i, segment: seg } };
    }
    case 'move': {
      const i = indexOf(t, e.id);
      if (!Number.isInteger(e.to) || e.to < 0 || e.to >= segs.length) {
        throw new RangeError(`timeline: move target ${e.to} outside [0, ${segs.length - 1}]`);
      }
      const [seg] = segs.splice(i, 1);
      segs.splice(e.to, 0, seg);
      return { timeline: { ...t, segments: segs }, inverse: { kind: 'move', id: e.id, to: i } };
    }
    case 'update': {
      const i = indexOf(t, e.id);
      const old = segs[i];
      const next: Segment = { ...old };
      const back: SegmentPatch = {};
      for (const key of Object.keys(e.patch) as (keyof SegmentPatch)[]) {
        if (key === 'transition') {
          back.transition = old.transition ?? null;
          const v = e.patch.transition;
          if (v === null || v === undefined) delete next.transition;
          else next.transition = v;
        } else if (key === 'label' || key === 'style') {
          back[key] = old[key];
          next[key] = e.patch[key] as string;
        } else if (key === 'duration' || key === 'seed') {
          back[key] = old[key];
          next[key] = e.patch[key] as number;
        } else {
          throw new Error(`timeline: unknown patch field ${show(key)}`);
        }
      }
      checkSegment(next);
      segs[i] = next;
      return { timeline: { ...t, segments: segs }, inverse: { kind: 'update', id: e.id, patch: back } };
    }
    case 'replace': {
      const seen = new Set<string>();
      for (const s of e.timeline.segments) {
        checkSegment(s);
        if (seen.has(s.id)) throw new Error(`timeline: id ${show(s.id)} used twice`);
        seen.add(s.id);
      }
      return { timeline: cloneTimeline(e.timeline), inverse: { kind: 'replace', timeline: cloneTimeline(t) } };
    }
  }
}

export function cloneTimeline(t: Timeline): Timeline {
  return { version: t.version, modelId: t.modelId, segments: t.segments.map((s) => ({ ...s })) };
}

/** Applies an edit and records it; clears the redo list. */
export function commit(t: Timeline, h: History, e: Edit): { timeline: Timeline; history: History } {
  const { timeline, inverse } = applyEdit(t, e);
  const past = [...h.past, { edit: e, inverse }];
  if (past.length > HISTORY_LIMIT) past.splice(0, past.length - HISTORY_LIMIT);
  return { timeline, history: { past, future: [] } };
}

export function canUndo(h: History): boolean { return h.past.length > 0; }
export function canRedo(h: History): boolean { return h.future.length > 0; }

export function undo(t: Timeline, h: History): { timeline: Timeline; history: History } {
  const last = h.past[h.past.length - 1];
  if (!last) return { timeline: t, history: h };
  const { timeline } = applyEdit(t, last.inverse);
  return { timeline, history: { past: h.past.slice(0, -1), future: [...h.future, last] } };
}

export function redo(t: Timeline, h: History): { timeline: Timeline; history: History } {
  const next = h.future[h.future.length - 1];
  if (!next) return { timeline: t, history: h };
  const { timeline } = applyEdit(t, next.edit);
  return { timeline, history: { past: [...h.past, next], future: h.future.slice(0, -1) } };
}

/** The style new chips get: "normal" when the model has it, else its first style, else ''. */
export function defaultStyle(m: Pick<Manifest, 'styles'>): string {
  return m.styles.includes('normal') ? 'normal' : m.styles[0] ?? '';
}

/** A new segment with the label's default lengths. */
export function newSegment(t: Timeline, m: Manifest, label: string, seed: number, style?: string): Segment {
  const d = m.defaultLengths[label];
  if (!d) throw new Error(`timeline: unknown label ${show(label)} for model ${m.id}`);
  const transition = Math.min(d.transition, MAX_TRANSITION);
  return {
    id: nextId(t), label, style: style ?? defaultStyle(m),
    duration: Math.max(MIN_DURATION, Math.min(d.action, maxDuration(transition))), seed,
  };
}

/** Candidate segment data from an untrusted source (link, autosave, postMessage). */
export interface RawSegment {
  label?: unknown;
  style?: unknown;
  duration?: unknown;
  transition?: unknown;
  seed?: unknown;
}

/**
 * Turns untrusted segment data into a valid timeline for this manifest, keeping what it can:
 * unknown labels are dropped, unknown styles fall back to the default, out-of-range numbers are
 * clamped, and every change is listed in `problems` (plain text, no markup).
 */
export function reconcile(raw: RawSegment[], m: Manifest, sourceModel?: string): { timeline: Timeline; problems: string[] } {
  const problems: string[] = [];
  if (sourceModel !== undefined && sourceModel !== m.id) {
    problems.push(`made for model ${show(sourceModel)}, this page runs ${show(m.id)}: kept the chips whose labels it knows`);
  }
  const t = emptyTimeline(m.id);
  const list = raw.slice(0, MAX_SEGMENTS);
  if (raw.length > MAX_SEGMENTS) problems.push(`dropped ${raw.length - MAX_SEGMENTS} chips beyond the limit of ${MAX_SEGMENTS}`);
  list.forEach((r, i) => {
    const n = i + 1;
    if (typeof r.label !== 'string' || !m.defaultLengths[r.label] || !m.labels.includes(r.label)) {
      problems.push(`chip ${n}: dropped unknown label ${show(r.label)}`);
      return;
    }
    const label = r.label;
    let style = defaultStyle(m);
    if (r.style !== undefined && r.style !== '' && r.style !== style) {
      if (typeof r.style === 'string' && m.styles.includes(r.style)) style = r.style;
      else problems.push(`chip ${n} (${label}): unknown style ${show(r.style)}, used ${show(style)}`);
    }
    let transition: number | undefined;
    if (r.transition !== undefined && r.transition !== null) {
      const v = r.transition;
      if (typeof v !== 'number' || !Number.isFinite(v)) {
        problems.push(`chip ${n} (${label}): transition ${show(v)} is not a number, used the default`);
      } else {
        transition = Math.min(MAX_TRANSITION, Math.max(0, Math.round(v)));
        if (transition !== v) problems.push(`chip ${n} (${label}): transition ${show(v)} set to ${transition}`);
      }
    }
    const lt = transition ?? Math.min(m.defaultLengths[label].transition, MAX_TRANSITION);
    const hi = maxDuration(lt);
    let duration = Math.min(m.defaultLengths[label].action, hi);
    const dv = r.duration;
    if (typeof dv !== 'number' || !Number.isFinite(dv)) {
      problems.push(`chip ${n} (${label}): duration ${show(dv)} is not a number, used ${duration}`);
    } else {
      duration = Math.min(hi, Math.max(MIN_DURATION, Math.round(dv)));
      if (duration !== dv) problems.push(`chip ${n} (${label}): duration ${show(dv)} set to ${duration} (allowed ${MIN_DURATION}..${hi})`);
    }
    let seed = 0;
    if (isSeed(r.seed)) seed = r.seed;
    else problems.push(`chip ${n} (${label}): seed ${show(r.seed)} is not a uint32, used 0`);
    const seg: Segment = { id: `s${t.segments.length + 1}`, label, style, duration, seed };
    if (transition !== undefined) seg.transition = transition;
    t.segments.push(seg);
  });
  return { timeline: t, problems };
}

/** Validates an untrusted timeline object (autosave, postMessage) against a manifest. */
export function timelineFromUnknown(v: unknown, m: Manifest): { timeline: Timeline; problems: string[] } {
  if (typeof v !== 'object' || v === null) {
    return { timeline: emptyTimeline(m.id), problems: [`timeline: expected an object, got ${show(v)}`] };
  }
  const o = v as { version?: unknown; modelId?: unknown; segments?: unknown };
  const pre: string[] = [];
  if (o.version !== TIMELINE_VERSION) pre.push(`timeline: version ${show(o.version)} is not ${TIMELINE_VERSION}; read it as version ${TIMELINE_VERSION}`);
  if (!Array.isArray(o.segments)) {
    return { timeline: emptyTimeline(m.id), problems: [...pre, `timeline: segments ${show(o.segments)} is not a list`] };
  }
  const raw = o.segments.map((s): RawSegment => (typeof s === 'object' && s !== null ? s as RawSegment : { label: s }));
  // No model id (absent or '') says nothing about the model: no "made for model" note.
  if (o.modelId !== undefined && typeof o.modelId !== 'string') pre.push(`timeline: modelId ${show(o.modelId)} is not text; ignored it`);
  const r = reconcile(raw, m, typeof o.modelId === 'string' && o.modelId !== '' ? o.modelId : undefined);
  return { timeline: r.timeline, problems: [...pre, ...r.problems] };
}
