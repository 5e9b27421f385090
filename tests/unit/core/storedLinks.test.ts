import { describe, expect, it } from 'vitest';
import { forgetStoredLinks, linkDigest, linkStored, rememberStoredLink, STORED_LINKS_KEY } from '../../../src/core/storedLinks';

class MemoryStorage {
  map = new Map<string, string>();
  full = false;
  getItem(k: string) { return this.map.get(k) ?? null; }
  setItem(k: string, v: string) { if (this.full) throw new DOMException('quota', 'QuotaExceededError'); this.map.set(k, v); }
  removeItem(k: string) { this.map.delete(k); }
}

describe('storedLinks', () => {
  it('remembers a link once all its steps are stored, and only share links (#v...)', () => {
    const s = new MemoryStorage();
    expect(linkStored(s, '#v1.AAA')).toBe(false);
    rememberStoredLink(s, '#v1.AAA');
    expect(linkStored(s, '#v1.AAA')).toBe(true);
    expect(linkStored(s, '#v1.AAB')).toBe(false); // one edit is another link
    rememberStoredLink(s, '');
    rememberStoredLink(s, '#other');
    expect(JSON.parse(s.getItem(STORED_LINKS_KEY)!)).toEqual([linkDigest('#v1.AAA')]);
    expect(linkStored(null, '#v1.AAA')).toBe(false);
  });

  it('keeps the newest `limit` links, a link remembered again counting as new', () => {
    const s = new MemoryStorage();
    for (const h of ['#v1', '#v2', '#v3']) rememberStoredLink(s, h, 3);
    rememberStoredLink(s, '#v1', 3); // now the newest
    rememberStoredLink(s, '#v4', 3); // #v2 goes
    expect(['#v1', '#v2', '#v3', '#v4'].map((h) => linkStored(s, h))).toEqual([true, false, true, true]);
    expect(JSON.parse(s.getItem(STORED_LINKS_KEY)!)).toHaveLength(3);
    expect(() => rememberStoredLink(s, '#v5', 0)).toThrow(/storedLinks: limit must be a positive integer, got 0/);
  });

  it('a damaged entry or a full storage is "not stored", never an error', () => {
    const s = new MemoryStorage();
    s.map.set(STORED_LINKS_KEY, '{not json');
    expect(linkStored(s, '#v1')).toBe(false);
    rememberStoredLink(s, '#v1'); // starts the list again
    expect(linkStored(s, '#v1')).toBe(true);
    s.full = true;
    expect(() => rememberStoredLink(s, '#v2')).not.toThrow();
    expect(linkStored(s, '#v2')).toBe(false);
    const throwing = { getItem: () => { throw new Error('denied'); }, setItem: () => { throw new Error('denied'); } };
    expect(linkStored(throwing, '#v1')).toBe(false);
    expect(() => rememberStoredLink(throwing, '#v1')).not.toThrow();
  });

  it('forgets every noted link, and a refused storage is no error', () => {
    const s = new MemoryStorage();
    for (const h of ['#v1', '#v2']) rememberStoredLink(s, h);
    forgetStoredLinks(s);
    expect(['#v1', '#v2'].map((h) => linkStored(s, h))).toEqual([false, false]);
    expect(s.getItem(STORED_LINKS_KEY)).toBeNull();
    expect(() => forgetStoredLinks({ removeItem: () => { throw new Error('denied'); } })).not.toThrow();
    expect(() => forgetStoredLinks(null)).not.toThrow();
  });

  it('digests are 8 hex digits and differ for links one character apart', () => {
    expect(linkDigest('#v1.ARRiYW5k')).toMatch(/^[0-9a-f]{8}$/);
    expect(linkDigest('#v1.ARRiYW5k')).not.toBe(linkDigest('#v1.ARRiYW5l'));
  });
});
