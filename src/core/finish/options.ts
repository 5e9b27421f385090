/**
 * Motion finishing options (plain data) and their share-link encoding.
 *
 * Finishing is a display/export pass over the generated frames (finishMotion.ts); the model's
 * recurrence keeps conditioning on the raw frames, so these options never change what is generated.
 * `asGenerated` is the researchers' switch: it shows the raw model output while keeping the three
 * clean-up choices for when it is turned off again.
 */

export interface FinishOptions {
  /** Inertialize each step boundary (inertialize.ts). */
  seams: boolean;
  /** Re-ground each step on its foot contacts (contacts.ts). */
  ground: boolean;
  /** Pin planted feet with a two-bone leg IK (twoBoneIK.ts). */
  feet: boolean;
}

export interface FinishSettings extends FinishOptions {
  /** Show the raw model output, whatever the three clean-up choices say. */
  asGenerated: boolean;
}

/** Version of the finishing field of a share link (shareLink.ts). */
export const FINISH_FIELD_VERSION = 1;

export const DEFAULT_FINISH: Readonly<FinishSettings> = Object.freeze({ seams: true, ground: true, feet: true, asGenerated: false });

const BIT = { seams: 1, ground: 2, feet: 4, asGenerated: 8 } as const;
const ALL_BITS = 15;

/** The options a finishing pass runs with, or null when the page shows the raw output. */
export function activeOptions(s: FinishSettings): FinishOptions | null {
  if (s.asGenerated || !(s.seams || s.ground || s.feet)) return null;
  return { seams: s.seams, ground: s.ground, feet: s.feet };
}

export function sameSettings(a: FinishSettings, b: FinishSettings): boolean {
  return a.seams === b.seams && a.ground === b.ground && a.feet === b.feet && a.asGenerated === b.asGenerated;
}

/** Settings as a 4-bit number: seams 1, ground 2, feet 4, as generated 8. */
export function finishBits(s: FinishSettings): number {
  return (s.seams ? BIT.seams : 0) | (s.ground ? BIT.ground : 0) | (s.feet ? BIT.feet : 0) | (s.asGenerated ? BIT.asGenerated : 0);
}

/** Bits -> settings; unknown bits are a problem (the known ones are still read). */
export function settingsFromBits(bits: number): { settings: FinishSettings; problem?: string } {
  const settings: FinishSettings = {
    seams: (bits & BIT.seams) !== 0, ground: (bits & BIT.ground) !== 0,
    feet: (bits & BIT.feet) !== 0, asGenerated: (bits & BIT.asGenerated) !== 0,
  };
  if (!Number.isInteger(bits) || bits < 0 || bits > ALL_BITS) {
    return { settings: { ...DEFAULT_FINISH }, problem: `clean-up value ${bits > 1e9 ? 'too large' : bits} is not a combination of seams/ground/feet/as generated (0..${ALL_BITS}); used the default (all on)` };
  }
  return { settings };
}

/** Validates untrusted settings (autosave, postMessage); missing fields take the default. */
export function settingsFromUnknown(v: unknown): { settings: FinishSettings; problems: string[] } {
  const settings: FinishSettings = { ...DEFAULT_FINISH };
  const problems: string[] = [];
  if (v === undefined || v === null) return { settings, problems };
  if (typeof v !== 'object') return { settings, problems: [`clean-up: expected an object, got ${typeof v}`] };
  const o = v as Record<string, unknown>;
  for (const k of ['seams', 'ground', 'feet', 'asGenerated'] as const) {
    if (o[k] === undefined) continue;
    if (typeof o[k] === 'boolean') settings[k] = o[k] as boolean;
    else problems.push(`clean-up: ${k} must be true or false, got ${typeof o[k]}; used ${settings[k]}`);
  }
  return { settings, problems };
}
