/**
 * What a first visit (no link, no autosave) opens with: a short demo timeline, generated at once,
 * and one sentence on what the model can and cannot do. Both are built from the manifest (labels
 * never come from code unchecked): a model without the demo's labels gets its first label.
 */
import type { Manifest } from '../core/manifest';
import { emptyTimeline, newSegment, type Timeline } from '../core/timeline';

/**
 * The demo, in order: a gesture, a rest, a bow. For the bundled Bandai-Namco model each of its
 * pairs was seen in training (wave-right-hand -> stand 36 windows, stand -> bow 12), about 7 s.
 */
export const DEMO_LABELS: readonly string[] = ['wave-right-hand', 'stand', 'bow'];
/** Fixed seeds: every first visit shows the same takes. */
const DEMO_SEEDS = [20231, 7, 4242];

/** The demo timeline for `m`: DEMO_LABELS that `m` knows, else its first label; null for no labels. */
export function demoTimeline(m: Manifest): Timeline | null {
  let labels = DEMO_LABELS.filter((l) => m.labels.includes(l) && m.defaultLengths[l]);
  if (labels.length === 0) labels = m.labels.filter((l) => m.defaultLengths[l]).slice(0, 1);
  if (labels.length === 0) return null;
  const t = emptyTimeline(m.id);
  labels.forEach((l, i) => t.segments.push(newSegment(t, m, l, DEMO_SEEDS[i % DEMO_SEEDS.length])));
  return t;
}

/**
 * One sentence on what the model learned and where it guesses, or '' when the manifest does not
 * list the pairs it saw (then nothing can be said).
 */
export function modelNote(m: Manifest): string {
  const pairs = new Set(m.pairsSeen.filter((p) => p.count > 0).map((p) => `${p.prev}\u0000${p.next}`)).size;
  if (pairs === 0) return '';
  const n = m.labels.length;
  const source = /bandai.?namco/i.test(m.trainedOn) ? ' from Bandai-Namco\u2019s gesture and walking clips' : '';
  return `This model learned ${n} actions${source}, but saw only ${pairs} of the ${n * n} ordered pairs of them in training: the transitions between the others (marked ?) are guesses.`;
}
