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

/** { pid: { type, ms } } for every Chromium process below `root` (default: this process). */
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
      if (type) out[c.pid] = { type, ms: c.cpuTicks * TICK_MS };
      walk(c.pid);
    }
  };
  walk(root);
  return out;
}

/** CPU ms spent between two snapshots, in all and by process type. */
export function cpuDelta(a, b) {
  if (!a || !b) return null;
  const by = {};
  let total = 0;
  for (const [pid, p] of Object.entries(b)) {
    const d = p.ms - (a[pid]?.type === p.type ? a[pid].ms : 0);
    by[p.type] = (by[p.type] ?? 0) + d;
    total += d;
  }
  return { total_ms: total, by_type: by };
}
