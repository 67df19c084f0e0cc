// Browser benchmark (not a test): a 1-hour ride at 100 Hz as canonical CSV, from the file input's
// change event to the result card on screen ("result") and to every plot drawn ("plots"; two
// animation frames after each is rendered). Timings per phase come from the worker and the page.
// The file is chosen `pause_ms` after the page is idle: a person takes longer than that to pick a
// file, and in the first half second the browser is still busy with the page (compiling, laying
// out; ~0.5–0.8 s of CPU here). `pause_ms=0` measures a file chosen the instant the page is idle.
// For a folder of rides see bench-batch.mjs.
// Run: node www/tests/bench.mjs [minutes=60] [runs=3] [pause_ms=2000]   (needs www/pkg: bash
// scripts/serve.sh or `source scripts/lib.sh; build_wasm`)
import { writeFileSync } from "node:fs";
import { tmpdir, loadavg } from "node:os";
import { resolve } from "node:path";
import { launch, openPage, simulatedCsv, CpuMeter } from "./harness.mjs";

const minutes = Number(process.argv[2] ?? 60);
const runs = Number(process.argv[3] ?? 3);
const pauseMs = Number(process.argv[4] ?? 2000);
const ride = await simulatedCsv("commute_hills", 1, minutes * 60);
const mb = (Buffer.byteLength(ride.csv) / 1e6).toFixed(1);
console.log(
  `ride: ${minutes} min, ${ride.samples} samples, ${mb} MB of CSV; chosen ${pauseMs} ms after idle`,
);
// A file on disk, as a user's would be (a buffer would cross the DevTools protocol first).
const path = resolve(tmpdir(), `veloframe-bench-${minutes}min.csv`);
writeFileSync(path, ride.csv);
const env = await launch();
const times = [];
const cards = [];
try {
  for (let i = 0; i < runs; i++) {
    const page = await openPage(env.browser, `${env.url}?demo=0`);
    await page.waitForFunction(() => document.body.dataset.state === "idle");
    await new Promise((r) => setTimeout(r, pauseMs));
    const load = loadavg()[0];
    const meter = new CpuMeter();
    const sampler = setInterval(() => meter.sample(), 100);
    await page.locator("#file").setInputFiles(path);
    await page.waitForFunction(
      () =>
        ["ready", "error"].includes(document.body.dataset.state) &&
        window.veloframe.drawnMs != null,
      null,
      { timeout: 300_000 },
    );
    const r = await page.evaluate(() => ({
      ms: window.veloframe.drawnMs,
      resultMs: window.veloframe.resultMs,
      timings: window.veloframe.result?.timings,
      state: document.body.dataset.state,
      plots: window.veloframe.plots.count,
      error: document.getElementById("error").textContent,
    }));
    clearInterval(sampler);
    const cpu = meter.summary();
    if (r.state !== "ready") throw new Error(r.error);
    times.push(r.ms);
    cards.push(r.resultMs);
    const parts = Object.entries(r.timings ?? {})
      .map(([k, v]) => `${k.replace(/_ms$/, "")} ${Math.round(v)}`)
      .join(", ");
    console.log(
      `run ${i + 1}: drop to result ${(r.resultMs / 1000).toFixed(3)} s, to ${r.plots} plots drawn ` +
        `${(r.ms / 1000).toFixed(3)} s (load average ${load.toFixed(1)}; ${cpu}; ms: ${parts})`,
    );
    await page.context().close();
  }
} finally {
  await env.close();
}
const summary = (v) => {
  v.sort((a, b) => a - b);
  return `median ${(v[Math.floor(v.length / 2)] / 1000).toFixed(3)} s (best ${(v[0] / 1000).toFixed(3)} s)`;
};
console.log(
  `drop to result: ${summary(cards)}; drop to all plots: ${summary(times)}; over ${runs} runs`,
);
