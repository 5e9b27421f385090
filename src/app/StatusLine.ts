/**
 * The status line: one message with optional details (a list) and an optional Retry button, plus a
 * sticky notice (what a link or autosave could not use) that stays until dismissed.
 * Everything is set with textContent: messages quote links, files and worker errors.
 */
export type StatusKind = 'info' | 'warn' | 'error';

export class StatusLine {
  kind: StatusKind = 'info';
  text = '';
  details: string[] = [];

  private readonly noticeEl: HTMLElement;
  private readonly mainEl: HTMLElement;
  noticeText = '';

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

  private get el(): HTMLElement {
    return this.mainEl;
  }

  /** A sticky warning with details, shown above the status until dismissed. */
  notice(text: string, details: string[]): void {
    const doc = this.root.ownerDocument;
    const head = doc.createElement('span');
    head.className = 'status-text';
    head.textContent = `${text}:`;
    const ul = doc.createElement('ul');
    ul.className = 'status-details';
    for (const d of details.slice(0, 12)) {
      const li = doc.createElement('li');
      li.textContent = d;
      ul.append(li);
    }
    const close = doc.createElement('button');
    close.type = 'button';
    close.className = 'button status-dismiss';
    close.textContent = 'Dismiss';
    close.addEventListener('click', () => { this.noticeEl.hidden = true; this.noticeText = ''; });
    this.noticeEl.replaceChildren(head, ul, close);
    this.noticeEl.hidden = false;
    this.noticeText = `${text}: ${details.join(' | ')}`;
  }

  private set(kind: StatusKind, text: string, details: string[], hint?: string, retry?: () => void): void {
    this.kind = kind;
    this.text = text;
    this.details = details;
    const doc = this.el.ownerDocument;
    const head = doc.createElement('span');
    head.className = 'status-text';
    head.textContent = details.length && kind !== 'info' ? `${text}:` : text;
    const parts: Node[] = [head];
    if (details.length) {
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
      parts.push(ul);
    }
    if (hint) {
      const h = doc.createElement('span');
      h.className = 'status-hint';
      h.textContent = hint;
      parts.push(h);
    }
    if (retry) {
      const b = doc.createElement('button');
      b.type = 'button';
      b.className = 'button status-retry';
      b.textContent = 'Retry';
      b.addEventListener('click', () => retry());
      parts.push(b);
    }
    this.el.replaceChildren(...parts);
    this.root.dataset.kind = kind;
    this.root.classList.toggle('error', kind === 'error');
  }

  info(text: string, details: string[] = []): void { this.set('info', text, details); }
  warn(text: string, details: string[], hint?: string): void { this.set('warn', text, details, hint); }
  error(text: string, details: string[], hint?: string, retry?: () => void): void { this.set('error', text, details, hint, retry); }
}
