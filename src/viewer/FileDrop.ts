/**
 * Accepts one file dropped on `target` (anywhere on it) or picked with `input`, and hands its bytes
 * and name to `onFile`. Shows a drop highlight via the `dragging` class on `target`. Reading errors
 * go to `onError`. `dispose()` removes the listeners.
 */
export class FileDrop {
  private readonly offs: (() => void)[] = [];
  private depth = 0;

  constructor(
    private readonly target: HTMLElement,
    input: HTMLInputElement | null,
    private readonly onFile: (bytes: Uint8Array, name: string) => void | Promise<void>,
    private readonly onError: (err: unknown, name: string) => void,
  ) {
    const on = (t: EventTarget, type: string, fn: (e: Event) => void) => {
      t.addEventListener(type, fn);
      this.offs.push(() => t.removeEventListener(type, fn));
    };
    on(target, 'dragenter', (e) => { e.preventDefault(); this.depth++; target.classList.add('dragging'); });
    on(target, 'dragover', (e) => { e.preventDefault(); const d = (e as DragEvent).dataTransfer; if (d) d.dropEffect = 'copy'; });
    on(target, 'dragleave', () => { this.depth = Math.max(0, this.depth - 1); if (this.depth === 0) target.classList.remove('dragging'); });
    on(target, 'drop', (e) => {
      e.preventDefault();
      this.depth = 0;
      target.classList.remove('dragging');
      const file = (e as DragEvent).dataTransfer?.files?.[0];
      if (file) void this.read(file);
    });
    if (input) {
      on(input, 'change', () => {
        const file = input.files?.[0];
        if (file) void this.read(file).finally(() => { input.value = ''; });
      });
    }
  }

  private async read(file: File): Promise<void> {
    try {
      const bytes = new Uint8Array(await file.arrayBuffer());
      await this.onFile(bytes, file.name);
    } catch (err) {
      this.onError(err, file.name);
    }
  }

  dispose(): void { for (const off of this.offs.splice(0)) off(); }
}
