/**
 * Only the first-frame measurement of bench/run.mjs (vite build, COOP/COEP server, headless Chromium
 * with the bench's flags), printed as JSON: node bench/firstFrameOnly.mjs [--runs 3] [--out file.json]
 */
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { startServer, withBrowser } from './chromium.mjs';
import { buildApp, firstFrame } from './firstFrame.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const argv = process.argv.slice(2);
const opt = (k, d) => (argv.includes(k) ? argv[argv.indexOf(k) + 1] : d);
const log = (m) => process.stderr.write(`[first-frame] ${m}\n`);
const built = buildApp(ROOT);
try {
  const server = await startServer({ roots: { '/': built } });
  try {
    const r = await withBrowser((browser) => firstFrame(() => browser.newContext({ viewport: { width: 1280, height: 800 } }), server.url + '/', { runs: Number(opt('--runs', 3)), log }));
    const s = JSON.stringify(r, null, 1);
    if (opt('--out')) fs.writeFileSync(opt('--out'), s);
    console.log(r.median_ms !== undefined ? `first frame: median ${r.median_ms.toFixed(0)} ms, min ${r.min_ms.toFixed(0)}, max ${r.max_ms.toFixed(0)} over ${r.runs} runs` : s);
  } finally {
    await server.close();
  }
} finally {
  fs.rmSync(built, { recursive: true, force: true });
}
