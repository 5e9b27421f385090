/** A stable colour per label (from its index in the manifest), shared by palette and timeline. */
import type { Manifest } from '../core/manifest';

export function labelColor(m: Manifest, label: string): string {
  const i = Math.max(0, m.labels.indexOf(label));
  const hue = Math.round((i * 137.508) % 360); // golden-angle spacing keeps neighbours apart
  return `hsl(${hue} 62% 52%)`;
}
