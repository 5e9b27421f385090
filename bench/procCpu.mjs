/**
 * CPU time of headless Chromium's processes, read from /proc (Linux): a figure that, unlike wall
 * clock, hardly grows when other jobs share the cores, so a page-load change can be judged on a
 * loaded machine. The browser is a child of this Node process (playwright launches it), so its
 * processes are this process's descendants whose command line names the Chromium binary.
 *
 *   const a = cpuSnapshot(); ...; const d = cpuDelta(a, cpuSnapshot());
 *   d = { total_ms, by_type: { renderer, gpu-process, utility, browser, ... } }
 * Processes that start in between count from zero; one that exits in between is missing from the
 * second snapshot and its last interval is lost (rare during one visit). Resolution: one clock tick
 * (10 ms at the usual 100 Hz).
 */
import fs from 'node:fs';

const TICK_MS = 10; // sysconf(_SC_CLK_TCK) is 100 on Linux builds that matter here

function readStat(pid) {
  try {
    const s = fs.readFileSync(`/proc/${pid}/stat`, 'utf8');
    const rest = s.slice(s.lastIndexOf(')') + 2).split(' '); // after "pid (comm) "
    // rest[0] = state (field 3), so field n is rest[n - 3]
    return { ppid: Number(rest[1]), cpuTicks: Number(rest[11]) + Number(rest[12]) };
  } catch {
    return null;
  }
}

function typeOf(pid) {
  try {
    // Chromium rewrites its children's titles into one space-separated string
    const cmd = fs.readFileSync(`/proc/${pid}/cmdline`, 'utf8').split(/[\0 ]/);
    if (!cmd[0] || !/chrom/i.test(cmd[0])) return null;
    const t = cmd.find((a) => a.startsWith('--type='));
    if (!t) return 'browser';
    const sub = cmd.find((a) => a.startsWith('--utility-sub-type='));
    return t.slice(7) + (sub ? `:${sub.slice(20).split('.').pop()}` : '');
  } catch {
    return null;
  }
}

/** { comm: ms } over a process's threads (comm: the kernel's 15-character thread name). */
function threadsOf(pid) {
  const out = {};
  try {
    for (const tid of fs.readdirSync(`/proc/${pid}/task`)) {
      const st = readStat(`${pid}/task/${tid}`);
      if (!st) continue;
      // the main thread (tid = pid) carries the process's name; call it what it is
      const comm = String(tid) === String(pid) ? 'main' : fs.readFileSync(`/proc/${pid}/task/${tid}/comm`, 'utf8').trim();
      out[tid] = { comm, ms: st.cpuTicks * TICK_MS };
    }
  } catch { /* exited */ }
  return out;
}

/**
 * { pid: { type, ms, threads? } } for every Chromium process below `root` (default: this
 * process); renderers also by thread (threads: { tid: { comm, ms } }).
 */
export function cpuSnapshot(root = process.pid) {
  if (!fs.existsSync('/proc/self/stat')) return null;
  const children = new Map();
  for (const d of fs.readdirSync('/proc')) {
    if (!/^\d+$/.test(d)) continue;
    const st = readStat(d);
    if (!st) continue;
    if (!children.has(st.ppid)) children.set(st.ppid, []);
    children.get(st.ppid).push({ pid: Number(d), ...st });
  }
  const out = {};
  const walk = (pid) => {
    for (const c of children.get(pid) ?? []) {
      const type = typeOf(c.pid);
      if (type) out[c.pid] = { type, ms: c.cpuTicks * TICK_MS, ...(type === 'renderer' ? { threads: threadsOf(c.pid) } : {}) };
      walk(c.pid);
    }
  };
  walk(root);
  return out;
}

/**
 * CPU ms spent between two snapshots: in all, by process type, and the renderers' by thread name
 * (renderer_threads: main = the page's main thread, DedicatedWorker = the generator
 * worker, ThreadPoolForeg/ThreadPoolBackg = V8's background compiles among others). The worker
 * thread's figure is the least disturbed by load: it does the model work and no polling or frames,
 * whereas the main thread, compositor and GPU process draw frames as long as the visit lasts.
 */
export function cpuDelta(a, b) {
  if (!a || !b) return null;
  const by = {};
  const threads = {};
  let total = 0;
  for (const [pid, p] of Object.entries(b)) {
    const same = a[pid]?.type === p.type;
    const d = p.ms - (same ? a[pid].ms : 0);
    by[p.type] = (by[p.type] ?? 0) + d;
    total += d;
    for (const [tid, t] of Object.entries(p.threads ?? {})) {
      const before = same ? a[pid].threads?.[tid] : undefined;
      threads[t.comm] = (threads[t.comm] ?? 0) + t.ms - (before?.comm === t.comm ? before.ms : 0);
    }
  }
  return { total_ms: total, by_type: by, renderer_threads: threads };
}
