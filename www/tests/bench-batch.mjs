// Browser benchmark (not a test): a folder of rides (default 100 rides of 15 minutes, canonical
// CSV at 100 Hz, scenarios and seeds cycled) chosen with the folder picker, from the input's
// change event to the whole batch table filled and drawn. Prints where the time went: reading the
// File in the workers (load), parsing (read), estimating, summed over rides, and the CPU seconds
// the browser's processes used (on a shared machine the wall clock mostly measures the others).
// Run: node www/tests/bench-batch.mjs [rides=100] [minutes=15] [runs=3]   (needs www/pkg)
// The rides are simulated once into $TMPDIR/veloframe-bench-rides-<rides>x<minutes>min and reused.
import { existsSync, mkdirSync, writeFileSync, readdirSync, statSync } from "node:fs";
import { tmpdir, loadavg } from "node:os";
import { resolve } from "node:path";
import { launch, openPage, wasm, CpuMeter } from "./harness.mjs";

const count = Number(process.argv[2] ?? 100);
const minutes = Number(process.argv[3] ?? 15);
const runs = Number(process.argv[4] ?? 3);
const SCENARIOS = [
  "commute_hills",
  "flat",
  "stop_and_go",
  "rough_road",
  "weak_sway",
  "no_braking",
  "large_biases",
  "loose_mount",
];

const dir = resolve(tmpdir(), `veloframe-bench-rides-${count}x${minutes}min`);
if (!existsSync(resolve(dir, ".complete"))) {
  mkdirSync(dir, { recursive: true });
  const vf = await wasm();
  for (let i = 0; i < count; i++) {
    const s = vf.Session.simulate(SCENARIOS[i % SCENARIOS.length], BigInt(1 + i), minutes * 60);
    writeFileSync(resolve(dir, `ride-${String(i + 1).padStart(3, "0")}.csv`), s.rideCsv());
    s.free();
  }
  writeFileSync(resolve(dir, ".complete"), "");
}
const files = readdirSync(dir).filter((f) => f.endsWith(".csv"));
const bytes = files.reduce((n, f) => n + statSync(resolve(dir, f)).size, 0);
console.log(
  `folder: ${files.length} rides of ${minutes} min, ${(bytes / 1e6).toFixed(0)} MB of CSV (${dir})`,
);

const env = await launch();
const times = [];
try {
  for (let i = 0; i < runs; i++) {
    const page = await openPage(env.browser, `${env.url}?demo=0`);
    await page.waitForFunction(() => document.body.dataset.state === "idle");
    await page.evaluate(() => {
      window.longTasks = [];
      new PerformanceObserver((l) => {
        for (const t of l.getEntries()) window.longTasks.push(t.duration);
      }).observe({ type: "longtask" });
      // Where the page thread's long frames went (Long Animation Frames API): scripts by what
      // invoked them, and style and layout.
      window.longFrames = [];
      new PerformanceObserver((l) => {
        for (const f of l.getEntries()) {
          const layoutMs = f.styleAndLayoutStart
            ? f.startTime + f.duration - f.styleAndLayoutStart
            : 0;
          window.longFrames.push({
            ms: f.duration,
            layoutMs,
            scripts: f.scripts.map((s) => ({
              what: `${s.invoker || s.name} ${s.sourceFunctionName || ""}`.trim(),
              ms: s.duration,
            })),
          });
        }
      }).observe({ type: "long-animation-frame" });
    });
    const load = loadavg()[0];
    const meter = new CpuMeter();
    const sampler = setInterval(() => meter.sample(), 100);
    await page.locator("#folder").setInputFiles(dir);
    await page.waitForFunction(() => document.body.dataset.batch === "done", null, {
      timeout: 600_000,
    });
    const r = await page.evaluate(() => {
      const b = window.veloframe.batch;
      const sum = (k) => b.rows.reduce((n, row) => n + (row.timings?.[k] ?? 0), 0);
      return {
        ms: b.doneMs,
        workers: b.workers,
        rows: b.rows.length,
        failed: b.rows.filter((row) => row.state !== "done").length,
        load: sum("load_ms"),
        read: sum("read_ms"),
        estimate: sum("estimate_ms"),
        longTasks: window.longTasks,
        longFrames: window.longFrames,
      };
    });
    clearInterval(sampler);
    const cpu = meter.summary();
    if (r.failed) throw new Error(`${r.failed} of ${r.rows} rides failed`);
    times.push(r.ms);
    const per = (v) =>
      `${Math.round(v)} ms (${((100 * v) / (r.workers * r.ms)).toFixed(0)} % of ${r.workers} workers' time)`;
    console.log(
      `run ${i + 1}: ${(r.ms / 1000).toFixed(2)} s from folder chosen to ${r.rows} rows drawn ` +
        `(load average ${load.toFixed(1)}; ${cpu}); summed over rides: ` +
        `load ${per(r.load)}, read ${per(r.read)}, estimate ${per(r.estimate)}; page thread: ` +
        `${r.longTasks.length} tasks over 50 ms, longest ${Math.round(Math.max(0, ...r.longTasks))} ms`,
    );
    const frames = [...r.longFrames].sort((a, b) => b.ms - a.ms).slice(0, 3);
    for (const f of frames) {
      const scripts = f.scripts
        .sort((a, b) => b.ms - a.ms)
        .slice(0, 3)
        .map((s) => `${s.what} ${Math.round(s.ms)} ms`)
        .join("; ");
      console.log(
        `  long frame ${Math.round(f.ms)} ms: style and layout ${Math.round(f.layoutMs)} ms; scripts: ${scripts || "none"}`,
      );
    }
    await page.context().close();
  }
} finally {
  await env.close();
}
times.sort((a, b) => a - b);
console.log(
  `median ${(times[Math.floor(times.length / 2)] / 1000).toFixed(2)} s (best ${(times[0] / 1000).toFixed(2)} s) over ${runs} runs`,
);
