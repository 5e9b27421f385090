import fs from 'node:fs';
import { createHash } from 'node:crypto';
import { describe, expect, it } from 'vitest';
import {
  BODY_PREF_KEY, chooseBodyKind, DEFAULT_BODY, fitsBundle, loadBodyChoice, readBodyPref, saveBodyPref,
} from '../../../src/app/BodyChoice';
import { parseBodyAsset } from '../../../src/core/bodyAsset';
import type { Manifest } from '../../../src/core/manifest';

const DETAILED = 'public/models/body.bin';
const MANNEQUIN = 'public/models/mannequin.bin';
const sha = (p: string) => createHash('sha256').update(fs.readFileSync(p)).digest('hex');

describe('chooseBodyKind', () => {
  it('defaults to the mannequin, on the page and in the embed widget', () => {
    expect(DEFAULT_BODY).toBe('mannequin');
    expect(chooseBodyKind(null, null, false)).toEqual({ kind: 'mannequin' });
    expect(chooseBodyKind(null, null, true)).toEqual({ kind: 'mannequin' });
  });

  it('takes ?body= first, then the saved choice, which an embed ignores', () => {
    expect(chooseBodyKind('detailed', 'mannequin', false)).toEqual({ kind: 'detailed' });
    expect(chooseBodyKind('mannequin', 'detailed', false)).toEqual({ kind: 'mannequin' });
    expect(chooseBodyKind(null, 'detailed', false)).toEqual({ kind: 'detailed' });
    expect(chooseBodyKind(null, 'detailed', true)).toEqual({ kind: 'mannequin' }); // the host decides, with ?body=
    expect(chooseBodyKind('detailed', null, true)).toEqual({ kind: 'detailed' });
    expect(chooseBodyKind(null, 'nude', false)).toEqual({ kind: 'mannequin' }); // a stale stored value
  });

  it('says what was wrong with an unknown ?body= and shows the mannequin', () => {
    const r = chooseBodyKind('Detailed', null, false);
    expect(r.kind).toBe('mannequin');
    expect(r.problem).toMatch(/\?body="Detailed" is not "mannequin" or "detailed"/);
  });

  it('stores the choice where storage works and survives where it throws', () => {
    const mem = new Map<string, string>();
    const store = { getItem: (k: string) => mem.get(k) ?? null, setItem: (k: string, v: string) => { mem.set(k, v); } };
    saveBodyPref(store, 'detailed');
    expect(mem.get(BODY_PREF_KEY)).toBe('detailed');
    expect(readBodyPref(store)).toBe('detailed');
    const broken = { getItem: () => { throw new Error('SecurityError'); }, setItem: () => { throw new Error('QuotaExceeded'); } };
    expect(readBodyPref(broken)).toBeNull();
    expect(() => saveBodyPref(broken, 'mannequin')).not.toThrow();
    expect(readBodyPref(null)).toBeNull();
  });
});

describe.skipIf(!fs.existsSync(MANNEQUIN) || !fs.existsSync(DETAILED))('the two committed CC0 bodies', () => {
  const fetchFile = async (url: string) => new Uint8Array(fs.readFileSync(url));
  const bundleBody = (sha256: string): Manifest['body'] => ({ file: 'body.bin', sha256, bytes: 1, license: 'CC0-1.0' });

  it('share one skeleton, faces and weights; the mannequin is matte grey and names body.bin', () => {
    const d = parseBodyAsset(fs.readFileSync(DETAILED));
    const m = parseBodyAsset(fs.readFileSync(MANNEQUIN));
    expect([...m.restJoints]).toEqual([...d.restJoints]);
    expect([...m.parents]).toEqual([...d.parents]);
    expect(m.jointNames).toEqual(d.jointNames);
    expect(m.faces).toEqual(d.faces);
    expect(m.skinIndices).toEqual(d.skinIndices);
    expect(m.skinWeights).toEqual(d.skinWeights);
    expect(m.positions).not.toEqual(d.positions);
    expect(m.variantOf).toEqual({ file: 'body.bin', sha256: sha(DETAILED) });
    const a = m.appearance!;
    const rgb = [a.color >> 16, (a.color >> 8) & 255, a.color & 255];
    expect(Math.max(...rgb) - Math.min(...rgb)).toBeLessThan(16);
    expect(a.roughness).toBeGreaterThanOrEqual(0.8);
    expect(a.metalness).toBe(0);
    expect(d.appearance).toBeUndefined();
    expect(d.variantOf).toBeUndefined();
    expect(m.license).toBe('CC0-1.0');
    expect(m.notice).toMatch(/MakeHuman/);
  });

  it('loads the mannequin for the bundle whose body it names, and for a body-null bundle', async () => {
    const m = await loadBodyChoice('mannequin', bundleBody(sha(DETAILED)), DETAILED, MANNEQUIN, fetchFile);
    expect(m.kind).toBe('mannequin');
    expect(m.url).toBe(MANNEQUIN);
    expect(m.body.name).toBe('makehuman-cc0-mannequin');
    expect(m.note).toBeUndefined();
    const official = await loadBodyChoice('mannequin', null, DETAILED, MANNEQUIN, fetchFile);
    expect(official.kind).toBe('mannequin');
    const d = await loadBodyChoice('detailed', bundleBody(sha(DETAILED)), DETAILED, MANNEQUIN, fetchFile);
    expect(d.kind).toBe('detailed');
    expect(d.body.name).toBe('makehuman-cc0-tpose');
  });

  it("falls back to a bundle's own body when the mannequin was not made for it, and says so", async () => {
    const asked: string[] = [];
    const r = await loadBodyChoice('mannequin', bundleBody('b'.repeat(64)), DETAILED, MANNEQUIN,
      async (url) => { asked.push(url); return fetchFile(url); });
    expect(asked).toEqual([MANNEQUIN, DETAILED]);
    expect(r.kind).toBe('detailed');
    expect(r.url).toBe(DETAILED);
    expect(r.note).toMatch(/made for the CC0 body .*this model brings its own body/);
    expect(fitsBundle(r.body, bundleBody('b'.repeat(64)))).toBe(true); // a body that names none fits any
  });

  it('lets a failed fetch reach the caller (the page keeps its current body)', async () => {
    await expect(loadBodyChoice('mannequin', null, DETAILED, 'models/missing.bin',
      async (url) => { throw new Error(`main: GET ${url} answered HTTP 404`); })).rejects.toThrow(/missing\.bin answered HTTP 404/);
  });
});
