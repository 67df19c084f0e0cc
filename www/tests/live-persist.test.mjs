// The live page's robustness in headless Chromium: a Bluetooth drop and reconnect keeps the
// assembler/estimator state and the recording (gaps marked), IndexedDB keeps the recording across
// a reload (offered back, resumed exactly), the CSV download has the canonical header and row
// count, and the page explains when Web Bluetooth is missing or refused. Run: node --test.
import { test } from "node:test";
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { chromium } from "playwright-core";
import {
  sharedBrowserAndWasm,
  newPage,
  openLive,
  syntheticRide,
  notificationStream,
  parseCsv,
  CANONICAL_HEADER,
  CHROMIUM,
  ARGS,
} from "./live/harness.mjs";
import { installMockBluetooth, removeBluetooth } from "./live/mock-bluetooth.mjs";

const IMU_SERVICE = "7e1a0001-3c5d-4f6b-9a2e-5b8c0d4f6a71";
const IMU_FORMAT = "7e1a0003-3c5d-4f6b-9a2e-5b8c0d4f6a71";
const CSC_SERVICE = "00001816-0000-1000-8000-00805f9b34fb";

const shared = sharedBrowserAndWasm();

const mockOptions = (stream, services = [IMU_SERVICE, CSC_SERVICE]) => ({
  name: "veloframe IMU",
  services,
  values: { [IMU_FORMAT]: stream.format },
});

async function downloadCsv(page, button = "#download") {
  const [dl] = await Promise.all([page.waitForEvent("download"), page.locator(button).click()]);
  return readFileSync(await dl.path(), "utf8");
}

test("a disconnect and reconnect keep the session and the recording; IndexedDB survives a reload", async () => {
  const ride = syntheticRide({ durationS: 8, rateHz: 100, seed: 3 });
  const stream = notificationStream(shared.vf, ride, { samplesPerFrame: 1 });
  const imuItems = stream.items.filter((it) => it.uuid.startsWith("7e1a0002"));
  const context = await shared.env.browser.newContext({ acceptDownloads: true });
  const page = await newPage(shared.env.browser, {
    context,
    init: [[installMockBluetooth, mockOptions(stream)]],
  });
  await openLive(page, shared.env.url);
  await page.locator("#connect").click();
  await page.waitForFunction(() => window.veloframeLive.links[0]?.uiState === "connected");

  // 3 s in real time, then the link drops; the first reconnect attempt fails, the second works.
  const first = await page.evaluate(async (items) => {
    const m = window.__mockBle;
    m.t0 = performance.now();
    const n = await m.play(
      items.filter((it) => it.t_ms < 3000),
      { t0_ms: m.t0, realtime: true },
    );
    m.failConnects = 1;
    m.drop();
    return n;
  }, imuItems);
  await page.waitForFunction(
    () => window.veloframeLive.links[0].uiState === "connected" && window.__mockBle.connects >= 3,
    null,
    { timeout: 15_000 },
  );
  const second = await page.evaluate(async (items) => {
    const m = window.__mockBle;
    const resumeAt = performance.now() - m.t0;
    const later = items.filter((it) => it.t_ms > resumeAt);
    const n = await m.play(later, { t0_ms: m.t0, realtime: true });
    return {
      n,
      skipped: items.length - later.length - items.filter((it) => it.t_ms < 3000).length,
    };
  }, imuItems);
  assert.ok(second.skipped > 50, `the drop lost only ${second.skipped} frames`);
  const total = first + second.n;
  await page.waitForFunction((n) => window.veloframeLive.samples >= n, total);
  await page.waitForFunction(() =>
    document.querySelector("#gaps").textContent.includes("disconnected"),
  );
  const st = await page.evaluate(() => window.veloframeLive.status);
  assert.equal(st.samples_emitted, total, "the assembler was not reset by the reconnect");
  assert.equal(
    st.lost_samples,
    second.skipped,
    "the sequence numbers count the frames missed while disconnected",
  );
  assert.equal(st.gaps.length, 1);
  assert.equal(st.gaps[0].reason, "samples_lost");
  assert.equal(st.gaps[0].missing_samples, second.skipped);
  const reads = await page.evaluate(() => window.__mockBle.reads.length);
  assert.equal(reads, 2, "the format is read again on reconnect, before the frames");
  const gapText = await page.locator("#gaps").textContent();
  assert.match(gapText, /samples_lost, \d+ samples missing/);
  assert.match(gapText, /veloframe IMU disconnected/);
  const disconnect = await page.evaluate(() => window.veloframeLive.disconnects[0]);
  assert.ok(
    disconnect.end_s > disconnect.start_s && disconnect.start_s > 2.5,
    JSON.stringify(disconnect),
  );
  const estimateBefore = await page.evaluate(() => window.veloframeLive.estimate);
  assert.equal(
    estimateBefore.samples_seen,
    total,
    "the estimator saw every row, across the reconnect",
  );
  const before = await downloadCsv(page);
  assert.equal(parseCsv(before).rows.length, total);

  // Close the tab (the recorder has flushed at least once a second) and open the page again.
  await page.waitForTimeout(1300);
  await page.close();
  const again = await newPage(shared.env.browser, { context });
  await openLive(again, shared.env.url);
  await again.waitForSelector("#resume:not([hidden])");
  assert.match(await again.locator("#resume-text").textContent(), /records/);
  await again.locator("#resume-continue").click();
  await again.waitForFunction((n) => window.veloframeLive.samples === n, total);
  const after = await downloadCsv(again);
  assert.equal(after, before, "the resumed recording gives the same CSV, byte for byte");
  const status = await again.evaluate(() => window.veloframeLive.status);
  assert.equal(status.lost_samples, second.skipped);
  assert.deepEqual(
    await again.evaluate(() => window.veloframeLive.estimate),
    estimateBefore,
    "the resumed estimator state is the same",
  );

  // Discard: gone from IndexedDB, nothing offered after the next reload.
  await again.locator("#discard").click();
  await again.waitForFunction(
    () => window.veloframeLive.samples === 0 && !window.veloframeLive.recording,
  );
  await again.reload();
  await again.waitForFunction(() => document.body.dataset.state === "ready");
  await again.waitForTimeout(300);
  assert.equal(await again.locator("#resume").isHidden(), true);
  assert.deepEqual(again.problems, []);
  await context.close();
});

test("the download of a stored recording works without resuming by hand", async () => {
  const ride = syntheticRide({ durationS: 4, rateHz: 100, seed: 5 });
  const stream = notificationStream(shared.vf, ride, { samplesPerFrame: 5 });
  const context = await shared.env.browser.newContext({ acceptDownloads: true });
  const page = await newPage(shared.env.browser, {
    context,
    init: [[installMockBluetooth, mockOptions(stream)]],
  });
  await openLive(page, shared.env.url);
  await page.locator("#connect").click();
  await page.waitForFunction(() => window.veloframeLive.links[0]?.uiState === "connected");
  await page.evaluate((items) => window.__mockBle.play(items, { perTick: 50 }), stream.items);
  await page.waitForFunction((n) => window.veloframeLive.samples === n, stream.sent.length);
  await page.evaluate(() => window.veloframeLive.recorder.flush());
  await page.close();
  const again = await newPage(shared.env.browser, { context });
  await openLive(again, shared.env.url);
  await again.waitForSelector("#resume:not([hidden])");
  const csv = parseCsv(await downloadCsv(again, "#resume-download"));
  assert.equal(csv.header, CANONICAL_HEADER);
  assert.equal(csv.rows.length, stream.sent.length, "5 samples per frame, all recorded");
  await again.evaluate(() => window.veloframeLive.recorder.discard());
  await context.close();
});

test("the page says so when Web Bluetooth is missing", async () => {
  const page = await newPage(shared.env.browser, { init: [[removeBluetooth]] });
  await openLive(page, shared.env.url);
  const msg = page.locator("#ble-unavailable");
  assert.equal(await msg.isVisible(), true);
  assert.match(await msg.textContent(), /no Web Bluetooth.*Chrome or Edge.*Firefox and Safari/);
  assert.equal(await page.locator("#connect").isDisabled(), true);
  assert.equal(
    await page.locator("#phone-start").isDisabled(),
    false,
    "phone sensors stay available",
  );
  await page.context().close();
});

test("over plain http from a non-local host the page explains that a secure context is needed", async () => {
  // insecure.test resolves to the local server, but http://insecure.test is not a secure context.
  const port = new URL(shared.env.url).port;
  const browser = await chromium.launch({
    executablePath: CHROMIUM,
    args: [...ARGS, "--host-resolver-rules=MAP insecure.test 127.0.0.1"],
  });
  try {
    const page = await newPage(browser);
    await page.goto(`http://insecure.test:${port}/live.html`);
    assert.equal(await page.evaluate(() => isSecureContext), false);
    const msg = page.locator("#ble-unavailable");
    await msg.waitFor({ state: "visible" });
    assert.match(await msg.textContent(), /secure context.*https:\/\//);
    assert.equal(await page.locator("#connect").isDisabled(), true);
  } finally {
    await browser.close();
  }
});

test("a refused chooser, a denied permission and a device without the service are explained", async () => {
  const ride = syntheticRide({ durationS: 1 });
  const stream = notificationStream(shared.vf, ride);
  const page = await newPage(shared.env.browser, {
    init: [[installMockBluetooth, mockOptions(stream, ["0000180f-0000-1000-8000-00805f9b34fb"])]],
  });
  await openLive(page, shared.env.url);
  await page.evaluate(() => (window.__mockBle.deny = "NotFoundError"));
  await page.locator("#connect").click();
  await page.waitForSelector("#error:not([hidden])");
  assert.match(await page.locator("#error").textContent(), /No device chosen/);
  await page.evaluate(() => (window.__mockBle.deny = "NotAllowedError"));
  await page.locator("#connect").click();
  await page.waitForFunction(() =>
    /permission was denied/.test(document.querySelector("#error").textContent),
  );
  await page.evaluate(() => (window.__mockBle.deny = null));
  await page.locator("#connect").click();
  await page.waitForFunction(() =>
    /has none of the chosen services/.test(document.querySelector("#error").textContent),
  );
  assert.match(
    await page.locator("#error").textContent(),
    /veloframe IMU \(custom firmware.*Speed and cadence sensor/,
  );
  await page.context().close();
});
