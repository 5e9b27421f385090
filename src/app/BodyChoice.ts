/**
 * Which CC0 body the page shows: the gender-neutral mannequin (the default, also in the embed widget)
 * or the detailed MakeHuman body the model bundle names. Both share one skeleton, faces and skin
 * weights (public/models/mannequin.bin names body.bin in its header "variant_of"), so the choice
 * changes only how the figure looks: never the motion, a share link or the saved timeline.
 *
 * The choice comes from `?body=mannequin|detailed`, else (the full page only) the saved preference,
 * else the mannequin. It is a page setting, not timeline state: the share link and autosave leave it
 * out, so a link opens on whatever body its viewer picked (a teacher's embed: the mannequin).
 */
import type { Body } from '../core/body';
import { parseBodyAsset } from '../core/bodyAsset';
import type { Manifest } from '../core/manifest';

export type BodyKind = 'mannequin' | 'detailed';
export const BODY_KINDS: readonly BodyKind[] = ['mannequin', 'detailed'];
export const DEFAULT_BODY: BodyKind = 'mannequin';
/** The mannequin's file in the page's own models/ folder. */
export const MANNEQUIN_FILE = 'mannequin.bin';
/** localStorage key of the full page's choice. */
export const BODY_PREF_KEY = 'multiact.body';

const W = 'BodyChoice';
const LABELS: Record<BodyKind, string> = { mannequin: 'Mannequin', detailed: 'Detailed (anatomical)' };

function isKind(v: unknown): v is BodyKind {
  return v === 'mannequin' || v === 'detailed';
}

/**
 * The body to start with. `param` is the `?body=` value (null when absent), `saved` the stored
 * preference (ignored in the embed widget, whose host decides with `?body=`). An unknown `?body=` is
 * reported in `problem` and the default is used.
 */
export function chooseBodyKind(param: string | null, saved: string | null, embed: boolean): { kind: BodyKind; problem?: string } {
  if (param !== null) {
    if (isKind(param)) return { kind: param };
    return {
      kind: DEFAULT_BODY,
      problem: `?body=${JSON.stringify(param.slice(0, 40))} is not "mannequin" or "detailed"; the ${DEFAULT_BODY} is shown`,
    };
  }
  if (!embed && isKind(saved)) return { kind: saved };
  return { kind: DEFAULT_BODY };
}

/** Whether `body` may stand for the bundle's body: a variant must name the manifest's body by sha256. */
export function fitsBundle(body: Body, manifestBody: Manifest['body']): boolean {
  if (!body.variantOf) return true;
  return manifestBody === null || body.variantOf.sha256 === manifestBody.sha256;
}

export interface LoadedBody { body: Body; bytes: Uint8Array; url: string; kind: BodyKind; note?: string }

/**
 * Fetches and parses the chosen body. `ownUrl` is the bundle's body (or the page's CC0 body for a
 * body-null bundle), `mannequinUrl` the page's mannequin. The mannequin is used only where it fits
 * the bundle (fitsBundle); elsewhere the bundle's own body is loaded and `note` says why.
 */
export async function loadBodyChoice(
  kind: BodyKind, manifestBody: Manifest['body'], ownUrl: string, mannequinUrl: string,
  fetchBytes: (url: string) => Promise<Uint8Array>,
): Promise<LoadedBody> {
  if (!isKind(kind)) throw new Error(`${W}.loadBodyChoice: unknown body ${JSON.stringify(kind)}`);
  let note: string | undefined;
  if (kind === 'mannequin') {
    const bytes = await fetchBytes(mannequinUrl);
    const body = parseBodyAsset(bytes);
    if (fitsBundle(body, manifestBody)) return { body, bytes, url: mannequinUrl, kind };
    note = `The mannequin is made for the CC0 body (sha256 ${body.variantOf!.sha256.slice(0, 12)}...); this model brings its own body, shown instead`;
  }
  const bytes = await fetchBytes(ownUrl);
  return { body: parseBodyAsset(bytes), bytes, url: ownUrl, kind: 'detailed', note };
}

/** The saved choice, or null where storage is unavailable (private mode, sandboxed iframe). */
export function readBodyPref(storage: Pick<Storage, 'getItem'> | null): string | null {
  try { return storage?.getItem(BODY_PREF_KEY) ?? null; } catch { return null; }
}

export function saveBodyPref(storage: Pick<Storage, 'setItem'> | null, kind: BodyKind): void {
  try { storage?.setItem(BODY_PREF_KEY, kind); } catch { /* not saved: the choice holds for this visit */ }
}

/** The "Body" select of the model bar. */
export class BodySelect {
  readonly element: HTMLLabelElement;
  readonly select: HTMLSelectElement;

  constructor(parent: HTMLElement, kind: BodyKind, onChange: (kind: BodyKind) => void) {
    const doc = parent.ownerDocument;
    this.element = doc.createElement('label');
    this.element.className = 'body-choice';
    const label = doc.createElement('span');
    label.className = 'model-label';
    label.textContent = 'Body';
    this.element.append(label);
    this.select = doc.createElement('select');
    this.select.id = 'body-choice';
    this.select.className = 'model-select'; // (styled, and 44 px tall on a phone, as the model select)
    this.select.title = 'How the figure looks; the motion is the same on both';
    for (const k of BODY_KINDS) {
      const o = doc.createElement('option');
      o.value = k;
      o.textContent = LABELS[k];
      this.select.append(o);
    }
    this.select.value = kind;
    this.select.addEventListener('change', () => {
      if (isKind(this.select.value)) onChange(this.select.value);
    });
    this.element.append(this.select);
    parent.append(this.element);
  }

  get kind(): BodyKind { return this.select.value as BodyKind; }
  set kind(k: BodyKind) { this.select.value = k; }
}
