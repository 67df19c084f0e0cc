// Browser benchmark (not a test): a 1-hour ride at 100 Hz as canonical CSV, from the file input's
// change event to every plot drawn (two animation frames after the result is rendered).
// Run: node www/tests/bench.mjs [minutes=60] [runs=3]   (needs www/pkg: bash scripts/serve.sh or
// `source scripts/lib.sh; build_wasm`)
import { launch, openPage, simulatedCsv } from "./harness.mjs";

const minutes = Number(process.argv[2] ?? 60);
const runs = Number(process.argv[3] ?? 3);
const ride = await simulatedCsv("commute_hills", 1, minutes * 60);
const mb = (Buffer.byteLength(ride.csv) / 1e6).toFixed(1);
console.log(`ride: ${minutes} min, ${ride.samples} samples, ${mb} MB of CSV`);
const env = await launch();
const times = [];
try {
  for (let i = 0; i < runs; i++) {
    const page = await openPage(env.browser, `${env.url}?demo=0`);
    await page.waitForFunction(() => document.body.dataset.state === "idle");
    await page.locator("#file").setInputFiles({
      name: `bench-${minutes}min.csv`,
      mimeType: "text/csv",
      buffer: Buffer.from(ride.csv),
    });
    await page.waitForFunction(
      () =>
        ["ready", "error"].includes(document.body.dataset.state) &&
        window.veloframe.drawnMs != null,
      null,
      { timeout: 300_000 },
    );
    const r = await page.evaluate(() => ({
      ms: window.veloframe.drawnMs,
      timings: window.veloframe.result?.timings,
      state: document.body.dataset.state,
      plots: window.veloframe.plots.count,
      error: document.getElementById("error").textContent,
    }));
    if (r.state !== "ready") throw new Error(r.error);
    times.push(r.ms);
    const parts = Object.entries(r.timings ?? {})
      .map(([k, v]) => `${k.replace(/_ms$/, "")} ${Math.round(v)}`)
      .join(", ");
    console.log(
      `run ${i + 1}: ${(r.ms / 1000).toFixed(3)} s from drop to ${r.plots} plots drawn (ms: ${parts})`,
    );
    await page.context().close();
  }
} finally {
  await env.close();
}
times.sort((a, b) => a - b);
console.log(
  `median ${(times[Math.floor(times.length / 2)] / 1000).toFixed(3)} s (best ${(times[0] / 1000).toFixed(3)} s) over ${runs} runs`,
);
