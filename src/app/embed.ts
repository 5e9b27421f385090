/**
 * Embed mode (`?embed=1`) and its postMessage API.
 *
 * Inbound (from the host page; only from allowed origins, every message validated):
 *   { type: 'multiact:play' } | { type: 'multiact:pause' }
 *   { type: 'multiact:setTimeline', link: '#v1....' }  or  { ..., timeline: {version, modelId, segments} }
 * Outbound (to the allowed origins only):
 *   { type: 'multiact:ready', protocol: 1, modelId, labels }
 *   { type: 'multiact:stepDone', index, total, frames }
 *   { type: 'multiact:error', message }   (also the answer to a rejected message)
 * Allowed origins: the `origins` query parameter (comma separated), else the origin of the page
 * that embedded us (document.referrer), and always our own origin.
 */
export const EMBED_PROTOCOL = 1;

export type InboundMessage =
  | { type: 'multiact:play' }
  | { type: 'multiact:pause' }
  | { type: 'multiact:setTimeline'; link?: string; timeline?: unknown };

export type OutboundMessage =
  | { type: 'multiact:ready'; protocol: number; modelId: string; labels: string[] }
  | { type: 'multiact:stepDone'; index: number; total: number; frames: number }
  | { type: 'multiact:error'; message: string };

/** Origins the embed accepts commands from and sends events to. */
export function allowedOrigins(search: string, referrer: string, selfOrigin: string): string[] {
  const out = new Set<string>([selfOrigin]);
  const list = new URLSearchParams(search).get('origins');
  const add = (s: string) => {
    try {
      const u = new URL(s.trim());
      if (u.protocol === 'http:' || u.protocol === 'https:') out.add(u.origin);
    } catch { /* not an origin: ignored */ }
  };
  if (list) list.split(',').forEach(add);
  else if (referrer) add(referrer);
  return [...out];
}

/** Validates a message from the host page. */
export function parseInbound(data: unknown): { ok: true; msg: InboundMessage } | { ok: false; error: string } {
  if (typeof data !== 'object' || data === null) return { ok: false, error: 'embed: a message must be an object with a "type"' };
  const d = data as Record<string, unknown>;
  const t = d.type;
  if (t === 'multiact:play' || t === 'multiact:pause') return { ok: true, msg: { type: t } };
  if (t === 'multiact:setTimeline') {
    if (typeof d.link === 'string') {
      if (d.link.length > 10000) return { ok: false, error: `embed: setTimeline link is ${d.link.length} characters (at most 10000)` };
      return { ok: true, msg: { type: t, link: d.link } };
    }
    if (typeof d.timeline === 'object' && d.timeline !== null) return { ok: true, msg: { type: t, timeline: d.timeline } };
    return { ok: false, error: 'embed: setTimeline needs "link" (a #v1 share link) or "timeline" (an object)' };
  }
  const shown = typeof t === 'string' ? JSON.stringify(t.slice(0, 40)).replace(/[<>&]/g, '?') : typeof t;
  return { ok: false, error: `embed: unknown message type ${shown}` };
}

/** The HTML snippet a host page pastes to embed a timeline. */
export function embedCode(pageUrl: string, link: string): string {
  const u = new URL(pageUrl);
  u.search = '?embed=1';
  u.hash = link;
  const src = u.toString().replace(/&/g, '&amp;').replace(/"/g, '&quot;');
  return `<iframe src="${src}" width="640" height="420" style="border:0" allow="clipboard-write" title="MultiAct motion"></iframe>`;
}

export interface EmbedHandlers {
  play(): void;
  pause(): void;
  setTimeline(msg: Extract<InboundMessage, { type: 'multiact:setTimeline' }>): void;
}

/** Listens for host messages and posts events to the host (window.parent). */
export class EmbedApi {
  private readonly origins: string[];
  private readonly onMessage = (ev: MessageEvent) => this.receive(ev);

  constructor(private win: Window, private handlers: EmbedHandlers) {
    this.origins = allowedOrigins(win.location.search, win.document.referrer, win.location.origin);
    win.addEventListener('message', this.onMessage);
  }

  get allowed(): readonly string[] {
    return this.origins;
  }

  private receive(ev: MessageEvent): void {
    if (!this.origins.includes(ev.origin)) return; // not ours to obey; say nothing to strangers
    const r = parseInbound(ev.data);
    if (!r.ok) {
      this.reply(ev, { type: 'multiact:error', message: r.error });
      return;
    }
    if (r.msg.type === 'multiact:play') this.handlers.play();
    else if (r.msg.type === 'multiact:pause') this.handlers.pause();
    else this.handlers.setTimeline(r.msg);
  }

  private reply(ev: MessageEvent, msg: OutboundMessage): void {
    const src = ev.source as Window | null;
    src?.postMessage(msg, { targetOrigin: ev.origin });
  }

  /** Sends an event to the host page (if any) at every allowed origin. */
  post(msg: OutboundMessage): void {
    const parent = this.win.parent;
    if (!parent || parent === this.win) return;
    for (const o of this.origins) {
      try { parent.postMessage(msg, { targetOrigin: o }); } catch { /* parent gone */ }
    }
  }

  dispose(): void {
    this.win.removeEventListener('message', this.onMessage);
  }
}
