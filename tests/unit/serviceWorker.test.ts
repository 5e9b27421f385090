import { describe, expect, it } from 'vitest';
import { registerServiceWorker, type SwEnv } from '../../src/serviceWorker';

/** A fake container/environment recording what registerServiceWorker does, in order. */
function fakeEnv(opts: { controller: boolean; touched?: boolean; registerFails?: boolean }) {
  const events: string[] = [];
  const listeners: Record<string, (() => void)[]> = {};
  const env: SwEnv = {
    container: {
      controller: (opts.controller ? {} : null) as ServiceWorker | null,
      register: async (url: string | URL, o?: RegistrationOptions) => {
        events.push(`register ${String(url)} ${o?.scope} ${o?.updateViaCache}`);
        if (opts.registerFails) throw new Error('blocked');
        return {} as ServiceWorkerRegistration;
      },
      addEventListener: ((type: string, fn: () => void) => { (listeners[type] ??= []).push(fn); }) as ServiceWorkerContainer['addEventListener'],
    },
    loaded: async () => { events.push('loaded'); },
    wait: async (ms) => { events.push(`wait ${ms}`); },
    reload: () => { events.push('reload'); },
    touched: () => opts.touched ?? false,
    log: (m) => { events.push(`log ${m}`); },
  };
  const fire = (type: string) => { for (const fn of listeners[type] ?? []) fn(); };
  return { env, events, fire };
}

describe('registerServiceWorker', () => {
  it('first visit: waits for the load event and the delay, then registers; the first takeover does not reload', async () => {
    const { env, events, fire } = fakeEnv({ controller: false });
    expect(await registerServiceWorker(env, { firstVisitDelayMs: 1234 })).toBe('registered');
    expect(events).toEqual(['loaded', 'wait 1234', 'register ./sw.js ./ none']);
    fire('controllerchange');
    expect(events).not.toContain('reload');
  });

  it('later visit: registers at once; a new version taking over an untouched page reloads it once', async () => {
    const { env, events, fire } = fakeEnv({ controller: true });
    expect(await registerServiceWorker(env)).toBe('registered');
    expect(events[0]).toBe('register ./sw.js ./ none');
    fire('controllerchange');
    fire('controllerchange');
    expect(events.filter((e) => e === 'reload')).toHaveLength(1);
  });

  it('a page the visitor has touched is not reloaded; the new version waits for the next visit', async () => {
    const { env, events, fire } = fakeEnv({ controller: true, touched: true });
    await registerServiceWorker(env);
    fire('controllerchange');
    expect(events).not.toContain('reload');
    expect(events.some((e) => e.includes('opens on the next visit'))).toBe(true);
  });

  it('no service worker support, or a refused registration: the page goes on, the reason is logged', async () => {
    const none = fakeEnv({ controller: false });
    expect(await registerServiceWorker({ ...none.env, container: undefined })).toBe('unsupported');
    const refused = fakeEnv({ controller: true, registerFails: true });
    expect(await registerServiceWorker(refused.env)).toBe('failed');
    expect(refused.events.some((e) => e.startsWith('log serviceWorker: registration failed (blocked)'))).toBe(true);
  });
});
