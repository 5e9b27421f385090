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
