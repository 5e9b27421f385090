import { describe, expect, it } from 'vitest';
import { ManifestError, PAIR_SOURCE_TEXT, modelOf, pairCount, pairSource, parseManifest, styleIndex, labelIndex, validateManifest } from '../../../src/core/manifest';
import { rawManifest } from './testManifest';

function problems(raw: unknown): string[] {
  try {
    validateManifest(raw);
  } catch (e) {
    expect(e).toBeInstanceOf(ManifestError);
    return (e as ManifestError).problems;
  }
  throw new Error('expected a ManifestError');
}

describe('manifest', () => {
  it('parses a valid manifest', () => {
    const m = parseManifest(JSON.stringify(rawManifest()));
    expect(m.labels).toEqual(['walk', 'wave', 'kick', 'jump']);
    expect(m.defaultLengths.kick).toEqual({ transition: 10, action: 25 });
    expect(m.neutralPose.length).toBe(315);
    expect(modelOf(m, 'macvae')?.file).toBe('macvae.onnx');
    expect(pairCount(m, 'walk', 'wave')).toBe(12);
    expect(pairCount(m, 'kick', 'walk')).toBe(0);
    expect(labelIndex(m, 'kick')).toBe(2);
    expect(styleIndex(m, 'happy')).toBe(1);
    expect(() => labelIndex(m, 'fly')).toThrow(/unknown label "fly"/);
  });

  it('pairs say whether they were learned from real or synthesized transitions (old manifests: real)', () => {
    const old = parseManifest(JSON.stringify(rawManifest()));
    expect(pairSource(old, 'walk', 'wave')).toBe('real');
    expect(old.pairsSeen.find((p) => p.prev === 'walk' && p.next === 'wave')).toMatchObject({ real: 12, synthetic: 0 });
    expect(pairSource(old, 'kick', 'walk')).toBe('never');
    const m = parseManifest(JSON.stringify(rawManifest({
      pairs_seen: [{ prev: 'walk', next: 'wave', count: 5, real: 2, synthetic: 3 },
        { prev: 'kick', next: 'walk', count: 4, real: 0, synthetic: 4 }],
    })));
    expect(pairSource(m, 'walk', 'wave')).toBe('real');
    expect(pairSource(m, 'kick', 'walk')).toBe('synthetic');
    expect(pairSource(m, 'wave', 'kick')).toBe('never');
    expect(PAIR_SOURCE_TEXT.synthetic).toBe('learned from synthesized transitions');
    expect(pairSource(parseManifest(JSON.stringify(rawManifest({ pairs_seen: [] }))), 'walk', 'wave')).toBe('unknown');
    expect(problems(rawManifest({ pairs_seen: [{ prev: 'walk', next: 'wave', count: 5, real: 1, synthetic: 1 }] })).join('\n'))
      .toMatch(/pairs_seen\[0\]\.count must be real \+ synthetic/);
  });

  it('reports invalid JSON', () => {
    expect(() => parseManifest('{"format": ')).toThrow(/not valid JSON/);
    expect(() => parseManifest('[1,2]')).toThrow(/not a JSON object/);
  });

  it('lists every problem with its path and value', () => {
    const p = problems(rawManifest({
      version: 2, labels: ['walk', 'walk', 7], neutral_pose: [1, 2],
      models: [{ kind: 'gan' }],
    }));
    expect(p.join('\n')).toMatch(/version must be 1/);
    expect(p.join('\n')).toMatch(/labels\[1\] is a duplicate \(got "walk"\)/);
    expect(p.join('\n')).toMatch(/labels\[2\] must be a string/);
    expect(p.join('\n')).toMatch(/neutral_pose must be 315 finite numbers \(got "list of 2"\)/);
    expect(p.join('\n')).toMatch(/kind must be "actor" or "macvae" \(got "gan"\)/);
    expect(p.join('\n')).toMatch(/no "macvae" model/);
  });

  it('catches missing inputs, unknown pair labels, unsafe file paths', () => {
    const raw = rawManifest();
    const models = raw.models as Record<string, unknown>[];
    models[0] = { ...models[0], file: '../../etc/passwd', inputs: [{ name: 'prev', dtype: 'float32', shape: [1] }] };
    raw.pairs_seen = [{ prev: 'walk', next: 'fly', count: 1 }];
    const p = problems(raw).join('\n');
    expect(p).toMatch(/relative path inside the bundle/);
    expect(p).toMatch(/lacks the input "z_c"/);
    expect(p).toMatch(/pairs_seen\[0\]\.next is not in labels \(got "fly"\)/);
  });

  it('never echoes markup in messages', () => {
    const p = problems(rawManifest({ id: '<img src=x onerror=alert(1)>' })).join('\n');
    expect(p).not.toMatch(/</);
    expect(p).toMatch(/manifest.id/);
  });
});
