import { describe, expect, it } from 'vitest';
import {
  DEFAULT_MODEL, KNOWN_MODELS, folderForManifestId, folderSource, folderUrlProblem, localSource, missingFiles,
  resolveModel, withModelParam,
} from '../../../src/core/modelRegistry';

const PAGE = 'https://example.org/app/index.html?x=1#v1.abc';

describe('modelRegistry', () => {
  it('resolves nothing to the bundled default', () => {
    for (const p of [null, undefined, '']) {
      const r = resolveModel(p);
      expect(r.folder.id).toBe(DEFAULT_MODEL);
      expect(r.folder.url).toBe('models/');
      expect(r.problem).toBeNull();
    }
  });

  it('resolves ?model=official and the manifest id a share link carries to the same folder', () => {
    expect(resolveModel('official').folder.url).toBe('models/official/');
    expect(resolveModel('multiact-official').folder.id).toBe('official');
    expect(folderForManifestId('multiact-official')?.id).toBe('official');
    expect(folderForManifestId('dev-untrained')).toBeNull();
    expect(folderForManifestId(undefined)).toBeNull();
  });

  it('accepts a relative folder URL and normalises the trailing slash', () => {
    const r = resolveModel('my-models/multiact');
    expect(r.problem).toBeNull();
    expect(r.folder.url).toBe('my-models/multiact/');
    expect(r.folder.id).toBe('my-models/multiact');
    expect(resolveModel('models/official').folder.id).toBe('official');
  });

  it('falls back to the default with a clear message for unknown ids', () => {
    const r = resolveModel('nosuchmodel');
    expect(r.folder.id).toBe(DEFAULT_MODEL);
    expect(r.problem).toContain('unknown model "nosuchmodel"');
    expect(r.problem).toContain('default');
    expect(r.problem).toContain('official');
    const odd = resolveModel('<img src=x>');
    expect(odd.folder.id).toBe(DEFAULT_MODEL);
    expect(odd.problem).not.toMatch(/[<>]/);
  });

  it('refuses folder URLs that leave the site or the folder tree', () => {
    for (const bad of ['https://evil.example/m/', '//evil.example/m/', '/abs/m/', 'a/../../m/', 'javascript:alert(1)/', 'a b/', 'm/?x=1', 'a\\b/']) {
      expect(folderUrlProblem(bad), bad).not.toBeNull();
      const r = resolveModel(bad);
      expect(r.folder.id, bad).toBe(DEFAULT_MODEL);
      expect(r.problem, bad).toContain('opened the default model instead');
    }
    expect(folderUrlProblem('models/official/')).toBeNull();
  });

  it('turns a folder into absolute file URLs against the page', () => {
    const off = folderSource(KNOWN_MODELS[1], PAGE);
    expect(off.resolve('manifest.json')).toBe('https://example.org/app/models/official/manifest.json');
    expect(off.resolve('macvae.onnx')).toBe('https://example.org/app/models/official/macvae.onnx');
    expect(off.param).toBe('official');
    expect(folderSource(KNOWN_MODELS[0], PAGE).param).toBeNull();
  });

  it('maps picked local files by name (folder pickers give relative paths)', () => {
    const s = localSource(new Map([['my-multiact/manifest.json', 'blob:a'], ['my-multiact/macvae.onnx', 'blob:b']]));
    expect(s.resolve('manifest.json')).toBe('blob:a');
    expect(s.resolve('macvae.onnx')).toBe('blob:b');
    expect(s.param).toBeNull();
    expect(() => s.resolve('actor.onnx')).toThrow(/"actor.onnx", which is not among the picked files/);
    expect(() => localSource(new Map([['macvae.onnx', 'blob:b']]))).toThrow(/no manifest.json \(got "macvae.onnx"\)/);
    expect(() => localSource(new Map([['a/manifest.json', 'blob:a'], ['b/manifest.json', 'blob:b']]))).toThrow(/two picked files are named "manifest.json"/);
    expect(missingFiles(['macvae.onnx', 'actor.onnx'], ['x/manifest.json', 'x/macvae.onnx'])).toEqual(['actor.onnx']);
  });

  it('writes ?model= into a page URL and keeps the share-link hash', () => {
    expect(withModelParam(PAGE, 'official')).toBe('https://example.org/app/index.html?x=1&model=official#v1.abc');
    expect(withModelParam('https://example.org/?model=official#v1.q', null)).toBe('https://example.org/#v1.q');
    expect(withModelParam('https://example.org/?model=bogus', DEFAULT_MODEL)).toBe('https://example.org/');
  });
});
