/**
 * Skip links ("Skip to the actions", "Skip to the timeline"): the first Tab stops of the page,
 * shown when focused. They move focus to the region's roving Tab stop (a chip) without touching
 * the URL fragment, which holds share links.
 */
export function wireSkipLinks(doc: Document): () => void {
  const onClick = (ev: MouseEvent) => {
    const a = (ev.target as HTMLElement | null)?.closest<HTMLAnchorElement>('a[data-skip]');
    if (!a) return;
    ev.preventDefault();
    const region = doc.getElementById(a.dataset.skip ?? '');
    if (!region) return;
    // a chip (the region's roving Tab stop) first, else its first control
    const stop = region.querySelector<HTMLElement>('.chip[tabindex="0"]') ?? region.querySelector<HTMLElement>('[tabindex="0"], button:not([disabled])');
    if (stop) { stop.focus(); return; }
    region.tabIndex = -1;
    region.focus();
  };
  doc.addEventListener('click', onClick);
  return () => doc.removeEventListener('click', onClick);
}
