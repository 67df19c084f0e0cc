// Shared by the browser tests and the benchmark: serves www/ on a free 127.0.0.1 port, drives
// Debian's headless Chromium with playwright-core, and simulates rides with the wasm core in Node.
import { readFileSync, mkdirSync, readdirSync } from "node:fs";
import { dirname, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";
import { startServer } from "../../scripts/serve.mjs";

const here = dirname(fileURLToPath(import.meta.url));
export const WWW = resolve(here, "..");
export const ROOT = resolve(here, "../..");
export const ARTIFACTS = resolve(ROOT, "artifacts");

export const CHROMIUM = process.env.CHROMIUM ?? "/usr/bin/chromium";
export const ARGS = [
  "--headless",
  "--no-sandbox",
  "--disable-gpu",
  "--disable-background-networking",
  "--disable-component-update",
  "--no-first-run",
  "--disable-quic",
  "--disable-sync",
];

/** Starts the static server and the browser (extra Chromium flags optional); `close()` stops both. */
export async function launch(extraArgs = []) {
  const server = await startServer(WWW, 0);
  const url = `http://127.0.0.1:${server.address().port}/`;
  const browser = await chromium.launch({
    executablePath: CHROMIUM,
    args: [...ARGS, ...extraArgs],
  });
  mkdirSync(ARTIFACTS, { recursive: true });
  return {
    url,
    browser,
    async close() {
      await browser.close();
      await new Promise((ok) => server.close(ok));
    },
  };
}

/** Opens the page, collecting console errors and uncaught exceptions in `page.problems`. */
export async function openPage(browser, url, viewport = { width: 1280, height: 900 }) {
  const context = await browser.newContext({ viewport, acceptDownloads: true });
  const page = await context.newPage();
  page.problems = [];
  page.on("pageerror", (e) => page.problems.push(`pageerror: ${e.message}`));
  page.on("console", (m) => {
    if (m.type() === "error") page.problems.push(`console: ${m.text()}`);
  });
  await page.goto(url);
  return page;
}

/** Waits until the page has finished an analysis (state ready or error). */
export async function settled(page, timeout = 120_000) {
  await page.waitForFunction(
    () => ["ready", "error", "idle"].includes(document.body.dataset.state),
    null,
    { timeout },
  );
  return page.evaluate(() => document.body.dataset.state);
}

/** The package in Node (the same build the dashboard loads: `veloframe/full`, wasm read on import). */
export async function wasm() {
  return import("../pkg/full-node.js");
}

/** A simulated ride as canonical CSV text plus its truth. */
export async function simulatedCsv(scenario, seed, durationS) {
  const vf = await wasm();
  const s = vf.Session.simulate(scenario, BigInt(seed), durationS);
  const out = { csv: s.rideCsv(), truth: s.truth(), samples: s.sampleCount() };
  s.free();
  return out;
}

/**
 * The estimate of one ride (its files' names and bytes) read and estimated in Node with the same
 * wasm build and the default settings, as the pages show it; null when the files cannot be read.
 */
export function estimateInNode(vf, names, files) {
  try {
    const s = vf.Session.read(names, files);
    s.start(vf.defaultSettings());
    s.feed(s.sampleCount());
    const e = s.estimate();
    s.free();
    return e;
  } catch {
    return null;
  }
}

/** The largest difference between two rotation matrices' entries (rows). For "the same
 * rotation" use this, not `geodesicDeg`: the angle between two equal matrices is the acos of a
 * trace that rounding leaves a few ulps off 3, up to 2e-6° (≥ 1e-6° for a quarter of random
 * rotations), and a `< 1e-6°` check of an exported rotation failed once on that. */
export function rotationEntriesApart(a, b) {
  const other = b.flat();
  return Math.max(...a.flat().map((v, i) => Math.abs(v - other[i])));
}

/** Geodesic angle between two rotation matrices (rows), degrees. */
export function geodesicDeg(a, b) {
  // trace(aᵀ·b) = Σ a_ij b_ij
  let tr = 0;
  for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) tr += a[i][j] * b[i][j];
  return (Math.acos(Math.max(-1, Math.min(1, (tr - 1) / 2))) * 180) / Math.PI;
}

/** One reading of /proc/<pid>/stat or /proc/<pid>/task/<tid>/stat, or null if it ended. */
function procStat(path) {
  try {
    const stat = readFileSync(path, "utf8");
    const close = stat.lastIndexOf(")");
    const f = stat.slice(close + 2).split(" ");
    const name = stat.slice(stat.indexOf("(") + 1, close);
    return { name, ppid: f[1], s: (Number(f[11]) + Number(f[12])) / CLOCK_TICKS_PER_S };
  } catch {
    return null;
  }
}

/** USER_HZ, the unit of the times in /proc/<pid>/stat (100 on every common Linux kernel). */
const CLOCK_TICKS_PER_S = 100;

/**
 * CPU seconds (user + system) of the browser this Node process started, per process type
 * (browser, renderer, gpu-process, utility) and thread name (Chromium names its threads:
 * CrRendererMain is the page, DedicatedWorker the Web Workers, ThreadPoolForeg background work
 * such as file reading and wasm compilation), from /proc on Linux. `sample()` while the work runs
 * (threads that end keep their last reading), `summary()` after. On a shared machine the CPU time
 * says what the work costs whatever the load; elsewhere it says "not available".
 */
export class CpuMeter {
  constructor() {
    /** @type {Map<string, {key: string, s: number}>} */
    this.first = this.read();
    this.last = new Map(this.first);
  }

  read() {
    const out = new Map();
    let pids;
    try {
      pids = readdirSync("/proc").filter((d) => /^\d+$/.test(d));
    } catch {
      return out;
    }
    const parent = new Map(pids.map((p) => [p, procStat(`/proc/${p}/stat`)?.ppid]));
    const mine = (pid) => {
      for (let p = parent.get(pid), n = 0; p && n < 32; p = parent.get(p), n++)
        if (p === String(process.pid)) return true;
      return false;
    };
    for (const pid of pids.filter(mine)) {
      let type = "browser";
      let tids = [];
      try {
        type =
          /--type=([\w-]+)/.exec(readFileSync(`/proc/${pid}/cmdline`, "utf8"))?.[1] ?? "browser";
        tids = readdirSync(`/proc/${pid}/task`);
      } catch {
        continue;
      }
      for (const tid of tids) {
        const t = procStat(`/proc/${pid}/task/${tid}/stat`);
        if (t) out.set(`${pid}/${tid}`, { key: `${type} ${t.name}`, s: t.s });
      }
    }
    return out;
  }

  sample() {
    for (const [id, t] of this.read()) this.last.set(id, t);
  }

  /** Total and the busiest process/thread kinds since the meter was made. */
  summary(top = 6) {
    this.sample();
    if (!this.last.size) return "CPU time not available";
    const by = new Map();
    let total = 0;
    for (const [id, t] of this.last) {
      const d = t.s - (this.first.get(id)?.s ?? 0);
      total += d;
      by.set(t.key, (by.get(t.key) ?? 0) + d);
    }
    const parts = [...by]
      .filter(([, s]) => s >= 0.01)
      .sort((a, b) => b[1] - a[1])
      .slice(0, top);
    return `browser CPU ${total.toFixed(2)} s: ${parts.map(([k, s]) => `${k} ${s.toFixed(2)}`).join(", ")}`;
  }
}
