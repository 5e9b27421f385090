/**
 * The status line: one message with optional details (a list) and an optional Retry button.
 * Everything is set with textContent: messages quote links, files and worker errors.
 */
export type StatusKind = 'info' | 'warn' | 'error';

export class StatusLine {
  kind: StatusKind = 'info';
  text = '';
  details: string[] = [];

  constructor(private el: HTMLElement) {
    el.setAttribute('role', 'status');
    el.setAttribute('aria-live', 'polite');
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
    this.el.dataset.kind = kind;
    this.el.classList.toggle('error', kind === 'error');
  }

  info(text: string, details: string[] = []): void { this.set('info', text, details); }
  warn(text: string, details: string[], hint?: string): void { this.set('warn', text, details, hint); }
  error(text: string, details: string[], hint?: string, retry?: () => void): void { this.set('error', text, details, hint, retry); }
}
