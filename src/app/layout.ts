/**
 * Where each chip lies on the generated motion's frame axis: the timeline view, the scrub bar and
 * the "now playing" label share these spans, so they line up.
 */
import type { Manifest } from '../core/manifest';
import { stepSpec } from '../core/multiact';
import type { Timeline } from '../core/timeline';

export interface Span {
  id: string;
  index: number;
  label: string;
  /** Transition frames [start, actionStart), action frames [actionStart, end). */
  start: number;
  actionStart: number;
  end: number;
}

export function spans(t: Timeline, m: Manifest): Span[] {
  const out: Span[] = [];
  let f = 0;
  t.segments.forEach((seg, index) => {
    const s = stepSpec(seg, m, index);
    out.push({ id: seg.id, index, label: seg.label, start: f, actionStart: f + s.transLen, end: f + s.transLen + s.currLen });
    f += s.transLen + s.currLen;
  });
  return out;
}

export function totalFrames(sp: readonly Span[]): number {
  return sp.length ? sp[sp.length - 1].end : 0;
}

/** Index of the span holding frame f, -1 past the end (allocation-free: used on every frame). */
export function spanIndexAt(sp: readonly Span[], f: number): number {
  let lo = 0, hi = sp.length - 1;
  while (lo <= hi) {
    const mid = (lo + hi) >> 1;
    if (f < sp[mid].start) hi = mid - 1;
    else if (f >= sp[mid].end) lo = mid + 1;
    else return mid;
  }
  return -1;
}

/** The span holding frame f and whether f is in its transition; null past the end. */
export function spanAt(sp: readonly Span[], f: number): { span: Span; inTransition: boolean } | null {
  const i = spanIndexAt(sp, f);
  return i < 0 ? null : { span: sp[i], inTransition: f < sp[i].actionStart };
}

/** Text for the "now playing" line: "wave", or "walk → wave (transition)". */
export function nowLabel(sp: readonly Span[], f: number): string {
  const at = spanAt(sp, f);
  if (!at) return '';
  if (!at.inTransition) return at.span.label;
  const prev = at.span.index > 0 ? sp[at.span.index - 1].label : 'standing';
  return `${prev} \u2192 ${at.span.label} (transition)`;
}
