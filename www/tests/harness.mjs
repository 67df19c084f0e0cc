// Shared by the browser tests and the benchmark: serves www/ on a free 127.0.0.1 port, drives
// Debian's headless Chromium with playwright-core, and simulates rides with the wasm core in Node.
import { mkdirSync } from "node:fs";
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

/** Geodesic angle between two rotation matrices (rows), degrees. */
export function geodesicDeg(a, b) {
  // trace(aᵀ·b) = Σ a_ij b_ij
  let tr = 0;
  for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) tr += a[i][j] * b[i][j];
  return (Math.acos(Math.max(-1, Math.min(1, (tr - 1) / 2))) * 180) / Math.PI;
}
