import { createHash } from 'node:crypto';
import fs from 'node:fs';
import path from 'node:path';
import { VitePWA } from 'vite-plugin-pwa';
import { defineConfig } from 'vitest/config';

// COOP/COEP make the page cross-origin isolated, so onnxruntime-web can use WASM threads.
// The embed mode works without them (it falls back to one thread).
const isolation = {
  'Cross-Origin-Opener-Policy': 'same-origin',
  'Cross-Origin-Embedder-Policy': 'require-corp',
};

/**
 * The bundled models' precache entries (the service worker's), read from the public folder's
 * manifest.json: the manifest, each model file and the body asset, and beside them the page's own
 * default body models/mannequin.bin. Each revision is the bundle id plus the file's sha256, so a new bundle (a new id, or new bytes under the same id) replaces the
 * old files in the cache, and an unchanged file is not fetched again. Nothing else under models/
 * (a user's official folder served beside the bundle, say) is precached, and the service worker
 * has no runtime caching: user-loaded files never enter its cache.
 */
function bundleEntries(publicDir: string): { url: string; revision: string }[] {
  const file = path.join(publicDir, 'models', 'manifest.json');
  if (!fs.existsSync(file)) return [];
  const raw = fs.readFileSync(file);
  const m = JSON.parse(raw.toString('utf8')) as { id: string; models: { file: string; sha256: string }[]; body?: { file: string; sha256: string } | null };
  const rev = (sha: string) => `${m.id}.${sha.slice(0, 16)}`;
  const files = [...m.models, ...(m.body ? [m.body] : [])];
  // the page's default body, the CC0 mannequin (src/app/BodyChoice.ts): not in the manifest, which names
  // the body the models were made for; the mannequin names that body in its own header
  const mannequin = path.join(publicDir, 'models', 'mannequin.bin');
  if (fs.existsSync(mannequin)) files.push({ file: 'mannequin.bin', sha256: createHash('sha256').update(fs.readFileSync(mannequin)).digest('hex') });
  return [
    { url: 'models/manifest.json', revision: rev(createHash('sha256').update(raw).digest('hex')) },
    ...files.map((f) => ({ url: `models/${f.file}`, revision: rev(f.sha256) })),
  ];
}

export default defineConfig(({ mode }) => {
  const publicDir = path.resolve(process.env.MULTIACT_PUBLIC_DIR ?? 'public');
  return {
    base: './',
    publicDir,
    server: { headers: isolation },
    preview: { headers: isolation },
    worker: { format: 'es' },
    optimizeDeps: { exclude: ['onnxruntime-web'] },
    plugins: mode === 'test' ? [] : [VitePWA({
      registerType: 'autoUpdate',
      injectRegister: false, // src/serviceWorker.ts registers it, after the page's own loads
      includeManifestIcons: false, // the glob below takes the icons
      manifest: {
        name: 'MultiAct Web',
        short_name: 'MultiAct',
        description: 'Long-term 3D human motion from a sequence of action labels, generated in the browser.',
        start_url: './',
        scope: './',
        display: 'standalone',
        background_color: '#1b2433',
        theme_color: '#1b2433',
        icons: [
          { src: 'icons/icon-192.png', sizes: '192x192', type: 'image/png' },
          { src: 'icons/icon-512.png', sizes: '512x512', type: 'image/png' },
          { src: 'icons/icon-maskable-512.png', sizes: '512x512', type: 'image/png', purpose: 'maskable' },
          { src: 'icons/icon.svg', sizes: 'any', type: 'image/svg+xml' },
        ],
      },
      workbox: {
        // the app shell and the onnxruntime WASM build the page uses (ort-wasm-simd-threaded.wasm);
        // the WebGPU build's WASM (asyncify) is left to the network: offline, WebGPU falls back to WASM
        globPatterns: ['**/*.{js,css,html,wasm,svg,png}'],
        globIgnores: ['models/**', '**/*asyncify*', '**/*.map'],
        additionalManifestEntries: bundleEntries(publicDir),
        maximumFileSizeToCacheInBytes: 40 * 1024 * 1024,
        cleanupOutdatedCaches: true,
        navigateFallback: 'index.html',
        navigateFallbackDenylist: [/\/models\//],
        clientsClaim: true,
        skipWaiting: true,
        runtimeCaching: [],
      },
    })],
    test: {
      include: ['tests/unit/**/*.test.ts'],
      environment: 'node',
      testTimeout: 30000,
    },
  };
});
