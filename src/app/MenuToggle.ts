/**
 * The phone layout's menu button: on a narrow screen the toolbar, the file picker and the model bar
 * fold into a menu that this button opens and closes (`body.menu-open`; CSS does the rest, see
 * phone.css). Escape or a toolbar action closes it. On a wide screen the button is not shown.
 */
export class MenuToggle {
  private readonly offs: (() => void)[] = [];

  constructor(private readonly button: HTMLButtonElement, private readonly body: HTMLElement) {
    button.setAttribute('aria-expanded', 'false');
    const on = <K extends keyof HTMLElementEventMap>(t: EventTarget, type: K, fn: (e: HTMLElementEventMap[K]) => void) => {
      t.addEventListener(type, fn as EventListener);
      this.offs.push(() => t.removeEventListener(type, fn as EventListener));
    };
    on(button, 'click', () => this.set(!this.open));
    on(body, 'keydown', (e) => { if (e.key === 'Escape' && this.open) { this.set(false); button.focus(); } });
    // A toolbar action (share, export, clear...) closes the menu so its result can be seen.
    on(body, 'click', (e) => {
      const t = e.target as HTMLElement | null;
      if (this.open && t?.closest('.toolbar button')) this.set(false);
    });
  }

  get open(): boolean {
    return this.body.classList.contains('menu-open');
  }

  set(open: boolean): void {
    this.body.classList.toggle('menu-open', open);
    this.button.setAttribute('aria-expanded', String(open));
    this.button.textContent = open ? '\u2715 Close' : '\u2630 Menu';
  }

  dispose(): void {
    for (const f of this.offs.splice(0)) f();
    this.set(false);
  }
}
