import { describe, expect, it } from 'vitest';
import { shownMessage, type Message } from '../../../src/app/StatusLine';

const msg = (kind: Message['kind'], text: string, seq: number, retry = false): Message =>
  ({ kind, text, details: [], seq, retry: retry ? () => {} : undefined });

describe('shownMessage', () => {
  it('shows the newest message', () => {
    expect(shownMessage([msg('info', 'a', 1), msg('warn', 'b', 3), msg('info', 'c', 2)])?.text).toBe('b');
    expect(shownMessage([])).toBeNull();
  });

  it('keeps an error that offers Retry over newer messages of other topics', () => {
    // the model could not start (seq 1), then a stored step was shown and the timeline went idle (seq 2, 3)
    const live = [msg('error', 'Could not start the model', 1, true), msg('info', 'Shown 1/1', 2), msg('info', 'All 1 action generated', 3)];
    expect(shownMessage(live)?.text).toBe('Could not start the model');
  });

  it('lets a newer message win over an error without Retry (an event, not a state)', () => {
    expect(shownMessage([msg('error', 'Export as GLB failed', 1), msg('info', 'Generated 2/3', 2)])?.text).toBe('Generated 2/3');
  });

  it('shows the newest of two errors that offer Retry', () => {
    expect(shownMessage([msg('error', 'model', 1, true), msg('error', 'Step 2 failed', 4, true), msg('info', 'x', 5)])?.text).toBe('Step 2 failed');
  });
});
