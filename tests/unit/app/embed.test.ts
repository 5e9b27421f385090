import { describe, expect, it } from 'vitest';
import fc from 'fast-check';
import { allowedOrigins, embedCode, parseInbound } from '../../../src/app/embed';

describe('embed', () => {
  it('allow-list: origins param, else the referrer, always self', () => {
    expect(allowedOrigins('?embed=1&origins=https://a.edu,https://b.org:8443/x,javascript:alert(1),nonsense', 'https://evil.com/', 'https://app.io'))
      .toEqual(['https://app.io', 'https://a.edu', 'https://b.org:8443']);
    expect(allowedOrigins('?embed=1', 'https://school.edu/page.html', 'https://app.io')).toEqual(['https://app.io', 'https://school.edu']);
    expect(allowedOrigins('', '', 'https://app.io')).toEqual(['https://app.io']);
  });

  it('validates messages', () => {
    expect(parseInbound({ type: 'multiact:play' })).toEqual({ ok: true, msg: { type: 'multiact:play' } });
    expect(parseInbound({ type: 'multiact:setTimeline', link: '#v1.AA' })).toMatchObject({ ok: true });
    expect(parseInbound({ type: 'multiact:setTimeline' })).toMatchObject({ ok: false, error: expect.stringMatching(/needs "link"/) });
    expect(parseInbound('play')).toMatchObject({ ok: false });
    expect(parseInbound({ type: '<script>' })).toEqual({ ok: false, error: 'embed: unknown message type "?script?"' });
    fc.assert(fc.property(fc.anything(), (v) => {
      const r = parseInbound(v);
      if (!r.ok) expect(r.error).not.toMatch(/[<>]/);
    }), { numRuns: 2000 });
  });

  it('embed code escapes the URL', () => {
    const code = embedCode('https://app.io/multiact/?x=1#old', '#v1.AbC-_');
    expect(code).toBe('<iframe src="https://app.io/multiact/?embed=1#v1.AbC-_" width="640" height="420" style="border:0" allow="clipboard-write" title="MultiAct motion"></iframe>');
  });
});
