/**
 * Steps kept on this device (core/stepStore, IndexedDB): a second visit of the same link shows the
 * steps generated on the first one, the same frames, without asking the model; `?stored=0` generates
 * them again (the same frames: same build and backend); a visit of a link stored whole starts the
 * runtime only after its first motion (core/storedLinks, earlyWorker.ts) and still generates an added
 * chip; "Forget stored steps" empties the store and the notes, keeping the motion on view; the store
 * keeps at most its limit, the oldest written going first.
 * Run: node --test tests/e2e/appStoredSteps.test.mjs
 */
import assert from 'node:assert/strict';
import { after, before, describe, it } from 'node:test';
import { startApp } from './harness.mjs';
import { appReady, dragChip, replaceWithLabels, waitGenerated } from './appHelpers.mjs';

const state = (page) => page.evaluate(() => {
  const a = window.__multiact.app;
  let h = 0x811c9dc5; // FNV-1a over the frames' float bits
  const bits = new Uint32Array(new Float32Array(window.__multiact.frames()).buffer);
  for (const b of bits) h = Math.imul(h ^ b, 0x01000193) >>> 0;
  return { stored: a.loop.storedSteps, frames: bits.length / 315, hash: h, stepTimes: a.stepTimes.slice(), status: window.__multiact.genStatus().text };
});

describe('steps kept on this device', { timeout: 600_000 }, () => {
  let app;
  before(async () => { app = await startApp({ viewport: { width: 1280, height: 800 } }); });
  after(async () => { await app?.close(); });

  it('a second visit of a link shows the first visit\'s steps without the model; ?stored=0 generates them again', async (t) => {
    const { page, errors } = await app.open('?demo=0');
    await appReady(page, 120_000);
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    await replaceWithLabels(page, [labels[0], labels[3], labels[5]], 9100);
    await waitGenerated(page, 3, 300_000);
    const first = await state(page);
    const link = await page.evaluate(() => window.__multiact.shareUrl());
    t.diagnostic(`first visit: ${first.frames} frames, hash ${first.hash}, steps ${first.stepTimes.map(Math.round).join('/')} ms, stored ${first.stored}`);
    assert.equal(first.stored, 0, 'a fresh profile had stored steps');
    await page.waitForTimeout(300); // (the puts are not awaited)

    const hash = link.slice(link.indexOf('#'));
    const second = await app.open(`?demo=0${hash}`);
    await waitGenerated(second.page, 3, 300_000);
    const again = await state(second.page);
    t.diagnostic(`second visit: stored ${again.stored}, steps ${again.stepTimes.join('/')} ms; status "${again.status}"`);
    assert.equal(again.stored, 3, 'the second visit did not use the stored steps');
    assert.deepEqual(again.stepTimes, [0, 0, 0], 'the model ran on the second visit');
    assert.equal(again.hash, first.hash, 'the stored steps are not the frames of the first visit');
    assert.match(again.status, /All 3 actions generated/);
    // that visit came from a link and stored all of it (core/storedLinks): a later visit of the link
    // starts the generator's runtime only once its motion is on screen (earlyWorker.ts); the second
    // one, which had no such note, started it with the worker
    const order = (page) => page.evaluate(async () => {
      while (!performance.getEntriesByName('worker:runtime-start').length) await new Promise((r) => setTimeout(r, 50));
      const at = (n) => performance.getEntriesByName(n)[0]?.startTime;
      return { workerStart: at('worker:start'), runtimeStart: at('worker:runtime-start'), motion: at('viewer:motion-render') };
    });
    const o2 = await order(second.page);
    const third = await app.open(`?demo=0${hash}`);
    await waitGenerated(third.page, 3, 300_000);
    const o3 = await order(third.page);
    t.diagnostic(`runtime start / first motion drawn (ms): second visit ${o2.runtimeStart.toFixed(0)} / ${o2.motion.toFixed(0)}, third ${o3.runtimeStart.toFixed(0)} / ${o3.motion.toFixed(0)}`);
    assert.ok(o2.runtimeStart < o2.motion, 'without the note the runtime did not start with the worker');
    assert.ok(o3.runtimeStart > o3.motion, 'the third visit started the runtime before its stored motion was drawn');
    // and the deferred worker still generates: one more chip comes from the model
    await dragChip(third.page, labels[1]);
    await waitGenerated(third.page, 4, 300_000);
    const more = await state(third.page);
    assert.equal(more.stored, 3);
    assert.ok(more.stepTimes[3] > 0, `the added chip was not generated (step times ${more.stepTimes.join('/')})`);

    const fresh = await app.open(`?demo=0&stored=0${hash}`);
    await waitGenerated(fresh.page, 3, 300_000);
    const regenerated = await state(fresh.page);
    t.diagnostic(`?stored=0: stored ${regenerated.stored}, steps ${regenerated.stepTimes.map(Math.round).join('/')} ms`);
    assert.equal(regenerated.stored, 0);
    assert.ok(regenerated.stepTimes.every((ms) => ms > 0), 'with ?stored=0 a step was not generated');
    assert.equal(regenerated.hash, first.hash, 'the model gave other frames for the same link');

    // "Forget stored steps" (the model bar): the store and the link notes are emptied, the motion on
    // view stays, and the next visit of the link generates every step with its runtime started at once
    const before = await state(second.page);
    await second.page.click('#forget-stored');
    await second.page.waitForFunction(() => /Stored steps deleted/.test(window.__multiact.genStatus().text), null, { timeout: 30_000 });
    const kept2 = await state(second.page);
    assert.equal(kept2.hash, before.hash, 'Forget changed the motion on view');
    const afterForget = await app.open(`?demo=0${hash}`);
    await waitGenerated(afterForget.page, 3, 300_000);
    const gen = await state(afterForget.page);
    const o4 = await order(afterForget.page);
    t.diagnostic(`after Forget: stored ${gen.stored}, steps ${gen.stepTimes.map(Math.round).join('/')} ms, runtime start ${o4.runtimeStart.toFixed(0)} / first motion ${o4.motion.toFixed(0)} ms`);
    assert.equal(gen.stored, 0, 'a step was still shown from the store after Forget');
    assert.ok(gen.stepTimes.every((ms) => ms > 0), 'after Forget a step was not generated');
    assert.equal(gen.hash, first.hash, 'the model gave other frames for the same link');
    assert.ok(o4.runtimeStart < o4.motion, 'the link note survived Forget (the runtime was put off)');

    // the limit: a store of 2 keeps the last two written
    const kept = await second.page.evaluate(async () => {
      const Store = window.__multiact.app.loop.store.constructor;
      const s = new Store(`limit-test-${Date.now()}`, 2);
      const step = (k) => ({ key: k, transition: new Float32Array(0), action: new Float32Array(315), transLen: 0, currLen: 1, seed: 1, ms: 1 });
      for (const k of ['a', 'b', 'c']) { await s.put(step(k)); await new Promise((r) => setTimeout(r, 5)); }
      return Promise.all(['a', 'b', 'c'].map(async (k) => (await s.get(k)) !== undefined));
    });
    assert.deepEqual(kept, [false, true, true], 'the oldest record was not the one deleted');
    assert.deepEqual([...errors, ...second.errors, ...third.errors, ...fresh.errors, ...afterForget.errors], []);
  });
});
