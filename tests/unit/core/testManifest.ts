/** A small valid manifest object for unit tests (labels are test data, not app code). */
export function rawManifest(over: Record<string, unknown> = {}): Record<string, unknown> {
  const neutral = new Array(315).fill(0);
  for (let k = 0; k < 52; k++) { neutral[6 * k] = 1; neutral[6 * k + 4] = 1; }
  neutral[0] = 1; neutral[1] = 0; neutral[2] = 0; neutral[3] = 0; neutral[4] = 0; neutral[5] = -1; // Rx(+90)
  neutral[314] = 0.95;
  const io = (names: string[]) => names.map((name) => ({ name, dtype: 'float32', shape: ['B'] }));
  return {
    format: 'multiact-manifest', version: 1, id: 'test-model-1', fps: 20, window: 120,
    labels: ['walk', 'wave', 'kick', 'jump'],
    styles: ['normal', 'happy'],
    default_lengths: {
      walk: { transition: 10, action: 40 }, wave: { transition: 8, action: 30 },
      kick: { transition: 10, action: 25 }, jump: { transition: 6, action: 20 },
    },
    pairs_seen: [{ prev: 'walk', next: 'wave', count: 12 }, { prev: 'wave', next: 'kick', count: 3 }],
    neutral_pose: neutral,
    trained_on: 'test', license: 'CC-BY-NC-4.0', attribution: 'test attribution',
    body: { file: 'body.bin', sha256: 'a'.repeat(64), bytes: 100, license: 'CC0-1.0' },
    models: [
      { kind: 'macvae', file: 'macvae.onnx', sha256: 'b'.repeat(64), bytes: 1000, latent: 8, config: {},
        inputs: io(['prev', 'prev_len', 'trans_len', 'curr_len', 'action', 'style', 'z_p', 'z_c']),
        outputs: [{ name: 'motion', dtype: 'float32', shape: ['B', 120, 315] }] },
      { kind: 'actor', file: 'actor.onnx', sha256: 'c'.repeat(64), bytes: 1000, latent: 8, config: {},
        inputs: io(['action', 'style', 'length', 'z']),
        outputs: [{ name: 'motion', dtype: 'float32', shape: ['B', 120, 315] }] },
    ],
    ...over,
  };
}
