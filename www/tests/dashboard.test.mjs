// Browser tests of the dashboard in real headless Chromium (run: node --test, in www/tests).
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { readFileSync, copyFileSync, readdirSync } from "node:fs";
import { resolve } from "node:path";
import {
  launch,
  openPage,
  settled,
  simulatedCsv,
  estimateInNode,
  wasm,
  geodesicDeg,
  rotationEntriesApart,
  ARTIFACTS,
  ROOT,
} from "./harness.mjs";

// Tolerance of the mounting estimate against the simulated truth, degrees (geodesic angle).
const MOUNTING_TOLERANCE_DEG = 5;

let env;
before(async () => {
  env = await launch();
});
after(async () => {
  await env?.close();
});

test("the page opens on the demo ride and shows its truth and error", async () => {
  const page = await openPage(env.browser, env.url);
  assert.equal(await settled(page), "ready", await page.locator("#error").textContent());
  const status = await page.locator("#status-text").getAttribute("data-status");
  assert.ok(
    ["uncalibrated", "orientation_found", "calibrated", "not_calibratable"].includes(status),
    status,
  );
  assert.equal(await page.locator("#truth").isVisible(), true);
  const r = await page.evaluate(() => ({
    est: window.veloframe.result.estimate.rotation_sf_to_bf,
    truth: window.veloframe.result.comparison.truth_rotation_sf_to_bf,
    error: window.veloframe.result.comparison.mounting_error_deg,
    plots: window.veloframe.plots.count,
  }));
  assert.ok(r.est, "the demo ride found no mounting");
  assert.ok(
    Math.abs(geodesicDeg(r.est, r.truth) - r.error) < 1e-6,
    "the page's error is the geodesic angle",
  );
  assert.ok(r.error < MOUNTING_TOLERANCE_DEG, `demo mounting error ${r.error}°`);
  assert.ok(r.plots >= 7, `only ${r.plots} plots drawn`);
  await page.screenshot({ path: resolve(ARTIFACTS, "dashboard-desktop-full.png"), fullPage: true });
  await page.locator("#card").scrollIntoViewIfNeeded();
  await page.evaluate(() => window.scrollTo(0, document.getElementById("result").offsetTop - 8));
  await page.screenshot({ path: resolve(ARTIFACTS, "dashboard-desktop.png") });
  assert.deepEqual(page.problems, []);
  await page.context().close();
});

test("an uploaded simulated ride gives the truth's mounting within tolerance", async () => {
  const ride = await simulatedCsv("commute_hills", 11, 600);
  const page = await openPage(env.browser, `${env.url}?demo=0`);
  assert.equal(await settled(page), "idle");
  // Without a demo the worker warms up on a short ride first; that must leave nothing behind.
  await page.waitForFunction(() => window.veloframe.warmUp?.ran === true);
  await page.evaluate(() => {
    const seen = (window.statusSeen = []);
    const status = document.getElementById("status");
    new MutationObserver(() => seen.push(status.textContent)).observe(status, {
      childList: true,
      characterData: true,
      subtree: true,
    });
  });
  await page.locator("#file").setInputFiles({
    name: "commute-seed11.csv",
    mimeType: "text/csv",
    buffer: Buffer.from(ride.csv),
  });
  await page.waitForFunction(
    () => document.body.dataset.state !== "idle" && document.body.dataset.state !== "busy",
    null,
    { timeout: 120_000 },
  );
  assert.equal(
    await page.evaluate(() => document.body.dataset.state),
    "ready",
    await page.locator("#error").textContent(),
  );
  const est = await page.evaluate(() => window.veloframe.result.estimate);
  assert.equal(await page.evaluate(() => window.veloframe.result.info.samples), ride.samples);
  const inNode = estimateInNode(await wasm(), ["commute-seed11.csv"], [Buffer.from(ride.csv)]);
  assert.deepEqual(est, inNode);
  // The file (7.7 MB: two 4 MiB pieces) shows how far its parse has got, not only its end.
  const seen = await page.evaluate(() => window.statusSeen);
  const parsed = seen.map((t) => /^Parsing the file: (\d+) % of/.exec(t)?.[1]).filter(Boolean);
  assert.ok(parsed.length >= 2 && Number(parsed[0]) < 100, `status lines: ${seen.join(" | ")}`);
  assert.ok(est.rotation_sf_to_bf, `no mounting: ${est.reasons.join("; ")}`);
  const error = geodesicDeg(est.rotation_sf_to_bf, ride.truth.rotation_sf_to_bf);
  assert.ok(error < MOUNTING_TOLERANCE_DEG, `mounting error ${error.toFixed(2)}°`);
  // The card shows the matrix the estimate gave.
  const cells = await page.locator("#matrix td").allTextContents();
  assert.equal(cells.length, 9);
  assert.ok(Math.abs(Number(cells[0]) - est.rotation_sf_to_bf[0][0]) < 1e-4);
  // Exports: the calibration JSON (versioned schema) and the bike-frame CSV.
  const [dl] = await Promise.all([
    page.waitForEvent("download"),
    page.locator("#export-json").click(),
  ]);
  const json = JSON.parse(readFileSync(await dl.path(), "utf8"));
  assert.equal(json.schema, "veloframe.calibration/1");
  assert.ok(rotationEntriesApart(json.rotation_sf_to_bf, est.rotation_sf_to_bf) < 1e-12);
  const [csv] = await Promise.all([
    page.waitForEvent("download"),
    page.locator("#export-csv").click(),
  ]);
  const lines = readFileSync(await csv.path(), "utf8")
    .trim()
    .split("\n");
  assert.equal(lines.length, ride.samples + 1);
  assert.match(lines[0], /^time_s,acc_x_mps2/);
  const [png] = await Promise.all([
    page.waitForEvent("download"),
    page.locator("#export-png").click(),
  ]);
  const bytes = readFileSync(await png.path());
  assert.deepEqual([...bytes.subarray(1, 4)], [0x50, 0x4e, 0x47]); // "PNG"
  assert.ok(bytes.length > 50_000, `report only ${bytes.length} bytes`);
  copyFileSync(await png.path(), resolve(ARTIFACTS, "report.png"));
  assert.deepEqual(page.problems, []);
  await page.context().close();
});

test("a malformed file shows a clear error and the page still works afterwards", async () => {
  const page = await openPage(env.browser, `${env.url}?demo=0`);
  await settled(page);
  await page.locator("#file").setInputFiles({
    name: "broken.csv",
    mimeType: "text/csv",
    buffer: Buffer.from("time_s,acc_x_mps2\n0.0,abc\n\u0000\u0001garbage\n"),
  });
  await page.waitForFunction(() => document.body.dataset.state === "error", null, {
    timeout: 60_000,
  });
  const message = await page.locator("#error").textContent();
  assert.match(message, /broken\.csv/);
  assert.equal(await page.locator("#error").isVisible(), true);
  await page.screenshot({ path: resolve(ARTIFACTS, "dashboard-error.png") });
  // The worker survived: a demo ride still runs.
  await page.locator("#minutes").fill("3");
  await page.locator("#demo").click();
  await page.waitForFunction(() => document.body.dataset.state === "ready", null, {
    timeout: 120_000,
  });
  assert.equal(await page.locator("#error").isVisible(), false);
  assert.ok(await page.evaluate(() => window.veloframe.result.info.samples > 0));
  await page.context().close();
});

test("cancel stops a long analysis and the page keeps working", async () => {
  const page = await openPage(env.browser, `${env.url}?demo=0`);
  await settled(page);
  await page.locator("#minutes").fill("120");
  await page.locator("#demo").click();
  await page.waitForFunction(() => document.body.dataset.state === "busy");
  assert.equal(await page.locator("#cancel").isEnabled(), true);
  await page.locator("#cancel").click();
  await page.waitForFunction(() => document.body.dataset.state === "cancelled");
  assert.match(await page.locator("#status").textContent(), /Cancelled/);
  await page.locator("#minutes").fill("2");
  await page.locator("#demo").click();
  await page.waitForFunction(() => document.body.dataset.state === "ready", null, {
    timeout: 120_000,
  });
  await page.context().close();
});

test("zoom is shared by every time plot and fetches finer data", async () => {
  const page = await openPage(env.browser, env.url);
  assert.equal(await settled(page), "ready");
  const before = await page.evaluate(() => window.veloframe.plots.range);
  const pointsIn = (lo, hi) =>
    page.evaluate(
      ([lo, hi]) =>
        window.veloframe.plots.plots.get("raw_acc").data[0].filter((t) => t >= lo && t <= hi)
          .length,
      [lo, hi],
    );
  const mid = (before[0] + before[1]) / 2;
  const quarter = (before[1] - before[0]) / 8;
  const coarse = await pointsIn(mid - quarter, mid + quarter);
  await page.locator("#zoom-in").click();
  await page.locator("#zoom-in").click();
  await page.waitForTimeout(600);
  const fine = await pointsIn(mid - quarter, mid + quarter);
  assert.ok(fine > 2 * coarse, `zoomed data not finer: ${coarse} -> ${fine} points`);
  const ranges = await page.evaluate(() =>
    [...window.veloframe.plots.plots]
      .filter(([id]) => id !== "spectrum")
      .map(([id, u]) => [id, u.scales.x.min, u.scales.x.max]),
  );
  const [, min, max] = ranges[0];
  assert.ok(Math.abs(max - min - (before[1] - before[0]) / 4) < 1, `${min}..${max}`);
  for (const [id, a, b] of ranges)
    assert.ok(Math.abs(a - min) < 1e-6 && Math.abs(b - max) < 1e-6, `${id} not linked`);
  // Keyboard: the event table rows are focusable and Enter zooms to the event.
  const rows = page.locator("#events tbody tr");
  if ((await rows.count()) > 0) {
    await rows.first().focus();
    await page.keyboard.press("Enter");
    const r = await page.evaluate(() => window.veloframe.plots.range);
    const e = await page.evaluate(() => window.veloframe.result.events[0]);
    assert.ok(r[0] <= e.start_s && r[1] >= e.end_s, JSON.stringify({ r, e }));
  }
  await page.context().close();
});

test("the phone layout is one column without sideways scrolling", async () => {
  const page = await openPage(env.browser, env.url, { width: 390, height: 844 });
  assert.equal(await settled(page), "ready");
  const layout = await page.evaluate(() => {
    const box = (id) => document.getElementById(id).getBoundingClientRect();
    return {
      scroll: document.documentElement.scrollWidth,
      inner: innerWidth,
      card: box("card"),
      view: box("view"),
      plots: box("plots-section"),
    };
  });
  assert.ok(
    layout.scroll <= layout.inner,
    `page is ${layout.scroll}px wide in a ${layout.inner}px screen`,
  );
  assert.ok(layout.view.top >= layout.card.bottom - 1, "the 3D view sits below the result card");
  assert.ok(Math.abs(layout.view.left - layout.card.left) < 2);
  assert.ok(layout.plots.width <= layout.inner);
  await page.screenshot({ path: resolve(ARTIFACTS, "dashboard-mobile-top.png") });
  await page.evaluate(() => window.scrollTo(0, document.getElementById("result").offsetTop - 4));
  await page.screenshot({ path: resolve(ARTIFACTS, "dashboard-mobile.png") });
  await page.context().close();
});

test("phone exports: several files of one export, a ZIP and a FIT file all read", async () => {
  const data = resolve(ROOT, "tests/data");
  const phyphox = readdirSync(resolve(data, "phyphox")).map((f) => resolve(data, "phyphox", f));
  const page = await openPage(env.browser, `${env.url}?demo=0`);
  await settled(page);
  for (const files of [
    phyphox,
    [resolve(data, "sensor_logger.zip")],
    [resolve(data, "bike_computer.fit")],
  ]) {
    await page.evaluate(() => {
      window.veloframe.result = null;
    });
    await page.locator("#file").setInputFiles(files);
    await page.waitForFunction(
      () => window.veloframe.result || document.body.dataset.state === "error",
      null,
      { timeout: 60_000 },
    );
    await page.waitForFunction(() => document.body.dataset.state !== "busy");
    const r = await page.evaluate(() => ({
      state: document.body.dataset.state,
      error: document.getElementById("error").textContent,
      info: window.veloframe.result?.info,
    }));
    assert.equal(r.state, "ready", `${files.join(", ")}: ${r.error}`);
    assert.ok(r.info.samples >= 100, JSON.stringify(r.info));
    assert.match(await page.locator("#facts").textContent(), new RegExp(r.info.format));
  }
  assert.deepEqual(page.problems, []);
  await page.context().close();
});

test("every control has an accessible name and the status line is live", async () => {
  const page = await openPage(env.browser, env.url);
  await settled(page);
  const unnamed = await page.evaluate(() =>
    [...document.querySelectorAll("button, input, select")]
      .filter(
        (el) => !(el.labels?.length || el.getAttribute("aria-label") || el.textContent.trim()),
      )
      .map((el) => el.outerHTML.slice(0, 80)),
  );
  assert.deepEqual(unnamed, []);
  assert.equal(await page.locator("#status").getAttribute("aria-live"), "polite");
  // Keyboard: Tab from the top reaches the file picker and the demo button.
  const reached = new Set();
  for (let i = 0; i < 12; i++) {
    await page.keyboard.press("Tab");
    reached.add(await page.evaluate(() => document.activeElement?.id));
  }
  assert.ok(reached.has("file") && reached.has("demo"), [...reached].join(","));
  await page.context().close();
});
