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
