/** Plain-text summaries of what finishing did to a step (the status line and the inspector). */
import type { StepFinishReport } from './finishMotion';

/** Changes smaller than these are not worth saying (cm). */
export const NOTE_SEAM_CM = 1;
export const NOTE_GROUND_CM = 0.5;
export const NOTE_FEET_CM = 1;

/**
 * The notable changes of a step, e.g. ["seam smoothed: 3.2 cm", "lifted onto the floor: 1.1 cm",
 * "feet held: up to 2.3 cm"]; [] when every change is under its threshold (all = true lists them all).
 */
export function describeReport(r: StepFinishReport, all = false): string[] {
  const out: string[] = [];
  if (all || r.seamCm >= NOTE_SEAM_CM) out.push(`seam smoothed: ${r.seamCm.toFixed(1)} cm`);
  if (all || Math.abs(r.groundLiftCm) >= NOTE_GROUND_CM) {
    out.push(r.groundLiftCm >= 0 ? `lifted onto the floor: ${r.groundLiftCm.toFixed(1)} cm` : `lowered onto the floor: ${(-r.groundLiftCm).toFixed(1)} cm`);
  }
  if (all || r.footLockCm >= NOTE_FEET_CM) out.push(`feet held: up to ${r.footLockCm.toFixed(1)} cm`);
  return out;
}
