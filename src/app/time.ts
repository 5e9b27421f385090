/**
 * Seconds are what the page shows (chips, inspector, readouts, messages); frames are its unit
 * underneath (20 fps) and appear in tooltips. One formatter and one parser, so they agree.
 */
export const FPS = 20;

/** "2 s", "2.05 s", "0.4 s": frames as seconds, at most 2 decimals (one frame is 0.05 s). */
export function seconds(frames: number, unit = true): string {
  const s = String(Math.round((frames / FPS) * 100) / 100);
  return unit ? `${s} s` : s;
}

/** "40 frames (20 fps)" for a tooltip. */
export function framesNote(frames: number): string {
  return `${frames} frame${frames === 1 ? '' : 's'} at ${FPS} fps`;
}

/** Seconds typed by a person -> whole frames (nearest), or null when it is not a finite number. */
export function framesFromSeconds(text: string): number | null {
  const t = text.trim().replace(/\s*s$/, '').replace(',', '.');
  if (t === '') return null;
  const v = Number(t);
  return Number.isFinite(v) ? Math.round(v * FPS) : null;
}
