/**
 * Autosave of the timeline to localStorage: plain versioned JSON under one key, written after each
 * edit (debounced) and read back on start. Storage errors (private mode, quota) never stop the app.
 */
import type { Manifest } from '../core/manifest';
import { timelineFromUnknown, type Timeline } from '../core/timeline';
import { pageStorage } from './pageStorage';

export const AUTOSAVE_KEY = 'multiact-web.timeline.v1';

export interface StorageLike {
  getItem(k: string): string | null;
  setItem(k: string, v: string): void;
}

export class Autosave {
  private timer: ReturnType<typeof setTimeout> | null = null;
  lastError: string | null = null;

  constructor(private store: StorageLike | null = pageStorage(), private delayMs = 250) {}

  /** The saved timeline for this manifest (validated), or null when nothing usable was saved. */
  load(m: Manifest): { timeline: Timeline; problems: string[] } | null {
    let text: string | null = null;
    try {
      text = this.store?.getItem(AUTOSAVE_KEY) ?? null;
    } catch (e) {
      this.lastError = `autosave: could not read localStorage (${(e as Error).message})`;
      return null;
    }
    if (!text) return null;
    let raw: unknown;
    try {
      raw = JSON.parse(text);
    } catch {
      return { timeline: { version: 1, modelId: m.id, segments: [] }, problems: ['autosave: the saved timeline was not valid JSON; started empty'] };
    }
    const r = timelineFromUnknown(raw, m);
    return { timeline: r.timeline, problems: r.problems.map((p) => `autosave: ${p}`) };
  }

  /** Saves after a short delay (coalescing bursts of edits). */
  save(t: Timeline): void {
    if (this.timer) clearTimeout(this.timer);
    this.timer = setTimeout(() => this.saveNow(t), this.delayMs);
  }

  saveNow(t: Timeline): void {
    if (this.timer) { clearTimeout(this.timer); this.timer = null; }
    try {
      this.store?.setItem(AUTOSAVE_KEY, JSON.stringify(t));
      this.lastError = null;
    } catch (e) {
      this.lastError = `autosave: could not write localStorage (${(e as Error).message})`;
    }
  }
}
