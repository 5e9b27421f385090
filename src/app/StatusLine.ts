/**
 * The page's one status area. Each message belongs to a topic (the body, the model, the timeline's
 * generation, the last action, a played file...) and lasts while what it describes is true: the
 * owner expires the topic when that state ends (an edit ends "Exported x.npz", a shown motion ends
 * "the body in its rest pose"). The area shows the newest live message (shownMessage); when it
 * expires the one before it shows again. An error with a Retry button is a state that waits on the
 * user (the model could not start, a step failed): it stays shown over newer messages of other
 * topics until its own topic changes or expires (a stored step shown after the model failed to
 * start used to hide that failure under "All 1 action generated"). A message has optional details
 * (a list), a hint and a Retry button.
 * Beside it, a sticky notice (what a link or autosave could not use) stays until dismissed.
 * Everything is set with textContent: messages quote links, files and worker errors.
 */
export type StatusKind = 'info' | 'warn' | 'error';

/** What a message is about; the owner of that state expires it. */
export type StatusTopic = 'page' | 'body' | 'file' | 'model' | 'timeline' | 'action';

export interface Message {
  kind: StatusKind;
  text: string;
  details: string[];
  hint?: string;
  retry?: () => void;
  seq: number;
}

/** Errors that wait on the user (they offer Retry) outrank the rest; then the newest (highest seq). */
export function shownMessage(live: Iterable<Message>): Message | null {
  const rank = (x: Message) => (x.kind === 'error' && x.retry ? 1 : 0);
  let m: Message | null = null;
  for (const x of live) if (!m || rank(x) > rank(m) || (rank(x) === rank(m) && x.seq > m.seq)) m = x;
  return m;
}

export class StatusLine {
  kind: StatusKind = 'info';
  text = '';
  details: string[] = [];
  noticeText = '';

  private readonly noticeEl: HTMLElement;
  private readonly mainEl: HTMLElement;
  private readonly live = new Map<StatusTopic, Message>();
  private seq = 0;

  constructor(private root: HTMLElement) {
    const doc = root.ownerDocument;
    this.noticeEl = doc.createElement('div');
    this.noticeEl.className = 'status-notice';
    this.noticeEl.hidden = true;
    this.noticeEl.setAttribute('role', 'alert');
    this.mainEl = doc.createElement('div');
    this.mainEl.className = 'status-main';
    this.mainEl.setAttribute('role', 'status');
    this.mainEl.setAttribute('aria-live', 'polite');
    root.append(this.noticeEl, this.mainEl);
  }

  /** A sticky warning with details, shown above the status until dismissed. */
  notice(text: string, details: string[]): void {
    const doc = this.root.ownerDocument;
    const head = doc.createElement('span');
    head.className = 'status-text';
    head.textContent = `${text}:`;
    const close = doc.createElement('button');
    close.type = 'button';
    close.className = 'button status-dismiss';
    close.textContent = 'Dismiss';
    close.addEventListener('click', () => { this.noticeEl.hidden = true; this.noticeText = ''; });
    this.noticeEl.replaceChildren(head, this.list(details), close);
    this.noticeEl.hidden = false;
    this.noticeText = `${text}: ${details.join(' | ')}`;
  }

  /** Sets the message of `topic` (replacing its last one) and shows it. */
  say(topic: StatusTopic, kind: StatusKind, text: string, details: string[] = [], hint?: string, retry?: () => void): void {
    this.live.set(topic, { kind, text, details, hint, retry, seq: ++this.seq });
    this.draw();
  }

  info(topic: StatusTopic, text: string, details: string[] = []): void { this.say(topic, 'info', text, details); }
  warn(topic: StatusTopic, text: string, details: string[], hint?: string): void { this.say(topic, 'warn', text, details, hint); }
  error(topic: StatusTopic, text: string, details: string[], hint?: string, retry?: () => void): void { this.say(topic, 'error', text, details, hint, retry); }

  /** The state these topics described has ended: their messages go (the one before shows again). */
  expire(...topics: StatusTopic[]): void {
    let changed = false;
    for (const t of topics) changed = this.live.delete(t) || changed;
    if (changed) this.draw();
  }

  /** The live message of a topic (null when it has none). */
  of(topic: StatusTopic): { kind: StatusKind; text: string } | null {
    const m = this.live.get(topic);
    return m ? { kind: m.kind, text: m.details.length ? `${m.text} ${m.details.join(' ')}` : m.text } : null;
  }

  private list(details: string[]): HTMLElement {
    const doc = this.root.ownerDocument;
    const ul = doc.createElement('ul');
    ul.className = 'status-details';
    for (const d of details.slice(0, 12)) {
      const li = doc.createElement('li');
      li.textContent = d;
      ul.append(li);
    }
    if (details.length > 12) {
      const li = doc.createElement('li');
      li.textContent = `\u2026and ${details.length - 12} more`;
      ul.append(li);
    }
    return ul;
  }

  private draw(): void {
    const m = shownMessage(this.live.values());
    this.kind = m?.kind ?? 'info';
    this.text = m?.text ?? '';
    this.details = m?.details ?? [];
    const doc = this.mainEl.ownerDocument;
    const parts: Node[] = [];
    if (m) {
      const head = doc.createElement('span');
      head.className = 'status-text';
      head.textContent = m.details.length && m.kind !== 'info' ? `${m.text}:` : m.text;
      parts.push(head);
      if (m.details.length) parts.push(this.list(m.details));
      if (m.hint) {
        const h = doc.createElement('span');
        h.className = 'status-hint';
        h.textContent = m.hint;
        parts.push(h);
      }
      if (m.retry) {
        const retry = m.retry;
        const b = doc.createElement('button');
        b.type = 'button';
        b.className = 'button status-retry';
        b.textContent = 'Retry';
        b.addEventListener('click', () => retry());
        parts.push(b);
      }
    }
    this.mainEl.replaceChildren(...parts);
    // an info message is one line, cut to fit (app.css): the whole of it in the tooltip
    this.mainEl.title = m && m.kind === 'info' && m.details.length ? [m.text, ...m.details].join(' ') : '';
    this.root.dataset.kind = this.kind;
    this.root.classList.toggle('error', this.kind === 'error');
  }
}
