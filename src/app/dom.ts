/** A small element factory for the app's views: tag, class and optional text (set as textContent, never markup). */
export type ElementMaker = <K extends keyof HTMLElementTagNameMap>(tag: K, cls: string, text?: string) => HTMLElementTagNameMap[K];

export function elementMaker(doc: Document): ElementMaker {
  return (tag, cls, text) => {
    const e = doc.createElement(tag);
    e.className = cls;
    if (text !== undefined) e.textContent = text;
    return e;
  };
}

/**
 * A button that opens a hidden file input (the input itself takes no Tab stop: a focused
 * visually-hidden input shows no focus ring). Click, Enter and Space open the file chooser.
 */
export function fileButton(doc: Document, cls: string, text: string, input: HTMLInputElement): HTMLButtonElement {
  const b = doc.createElement('button');
  b.type = 'button';
  b.className = cls;
  b.textContent = text;
  input.tabIndex = -1;
  input.setAttribute('aria-hidden', 'true');
  b.addEventListener('click', () => input.click());
  return b;
}

/**
 * Sets an element's text only when it differs: writing the same text again still replaces the text
 * node and makes the next layout read (scrollWidth, clientWidth) lay the page out again.
 */
export function setText(el: HTMLElement, text: string): void {
  if (el.textContent !== text) el.textContent = text;
}

/** Sets an inline style property (CSS name, custom properties too) only when it differs; see setText. */
export function setStyle(el: HTMLElement, prop: string, value: string): void {
  if (el.style.getPropertyValue(prop) !== value) el.style.setProperty(prop, value);
}
