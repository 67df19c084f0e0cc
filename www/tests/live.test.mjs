// Browser tests of the live page (www/live.html) in headless Chromium: a simulated ride replayed
// through a mock navigator.bluetooth (veloframe IMU profile frames built with the Rust encoder,
// plus CSC notifications), faster than real time; what the page records must be exactly what was
// sent. Run: node --test (in www/tests).
import { test } from "node:test";
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { resolve } from "node:path";
import {
  sharedBrowserAndWasm,
  newPage,
  openLive,
  syntheticRide,
  rideFromCsv,
  notificationStream,
  parseCsv,
  geodesicDeg,
  CANONICAL_HEADER,
  ARTIFACTS,
} from "./live/harness.mjs";
import { installMockBluetooth } from "./live/mock-bluetooth.mjs";

const IMU_SERVICE = "7e1a0001-3c5d-4f6b-9a2e-5b8c0d4f6a71";
const IMU_FORMAT = "7e1a0003-3c5d-4f6b-9a2e-5b8c0d4f6a71";
const CSC_SERVICE = "00001816-0000-1000-8000-00805f9b34fb";
// Mounting error allowed against the ride's truth once the estimator is in the build, degrees.
const MOUNTING_TOLERANCE_DEG = 5;
// The simulated 10-minute ride, live against its file: issue 11's goal is 0.3° and ±1 braking.
// 0.286° (8 brakings against 8) in 16 of 16 runs since a slow crank's stop is decided to within
// 1 µs of the decay timeout; before, 0.286° in 16 of 28 runs and 0.325° in the others, by the
// run's ride-clock origin (docs/live-page.md).
const LIVE_VS_FILE_DEG = 0.3;
const LIVE_VS_FILE_BRAKINGS = 1;

const shared = sharedBrowserAndWasm();

/** Opens the live page with the mock device offering the IMU and CSC services. */
async function livePageWithMock(stream, extra = {}) {
  const page = await newPage(shared.env.browser, {
    init: [
      [
        installMockBluetooth,
        {
          name: "veloframe IMU",
          services: [IMU_SERVICE, CSC_SERVICE],
          values: { [IMU_FORMAT]: stream.format },
          ...extra,
        },
      ],
    ],
  });
  await openLive(page, shared.env.url);
  return page;
}

async function connect(page) {
  await page.locator("#connect").click();
  await page.waitForFunction(() => window.veloframeLive.links[0]?.uiState === "connected", null, {
    timeout: 10_000,
  });
}

/** Waits until the page has recorded `n` rows (the worker has caught up). */
async function waitForRows(page, n, timeout = 60_000) {
  await page.waitForFunction((n) => window.veloframeLive.samples >= n, n, { timeout });
  return page.evaluate(() => window.veloframeLive.samples);
}

async function downloadCsv(page, button = "#download") {
  const [dl] = await Promise.all([page.waitForEvent("download"), page.locator(button).click()]);
  return readFileSync(await dl.path(), "utf8");
}

test("a 100 Hz ride through a mock Bluetooth device is recorded exactly, faster than real time", async (t) => {
  const ride = syntheticRide({ durationS: 90, rateHz: 100 });
  const stream = notificationStream(shared.vf, ride, { samplesPerFrame: 1 });
  const page = await livePageWithMock(stream);
  await connect(page);
  const mock = await page.evaluate(() => ({
    requests: window.__mockBle.requests,
    reads: window.__mockBle.reads,
    subscribed: [...window.__mockBle.subscribed],
  }));
  // The chooser asked for the chosen services and listed every service veloframe may use.
  assert.deepEqual(mock.requests[0].filters, [
    { services: [IMU_SERVICE] },
    { services: [CSC_SERVICE] },
  ]);
  for (const s of [
    IMU_SERVICE,
    CSC_SERVICE,
    "00001818-0000-1000-8000-00805f9b34fb",
    "0000181a-0000-1000-8000-00805f9b34fb",
    "ef680400-9b35-4933-9b10-52ffa9740042",
  ]) {
    assert.ok(mock.requests[0].optionalServices.includes(s), `optionalServices lacks ${s}`);
  }
  assert.deepEqual(mock.reads, [IMU_FORMAT], "the format characteristic is read first");
  assert.deepEqual(mock.subscribed.sort(), [
    "00002a5b-0000-1000-8000-00805f9b34fb",
    "7e1a0002-3c5d-4f6b-9a2e-5b8c0d4f6a71",
  ]);

  const started = Date.now();
  const delivered = await page.evaluate(
    (items) => window.__mockBle.play(items, { perTick: 250 }),
    stream.items,
  );
  assert.equal(delivered, stream.items.length);
  const rows = await waitForRows(page, stream.sent.length);
  const wallS = (Date.now() - started) / 1000;
  assert.equal(rows, stream.sent.length, "one row per IMU sample sent");
  assert.ok(wallS < 90, `replay took ${wallS.toFixed(1)} s for a 90 s ride`);

  // The rates the page shows come from the assembler's status: 100 Hz frames, 1 Hz CSC.
  await page.waitForFunction(
    () => window.veloframeLive.redraws > 0 && document.querySelector("#rates tbody tr"),
  );
  // Notifications after the last IMU row may still be on their way to the worker (bounded wait).
  await page
    .waitForFunction(
      (n) =>
        window.veloframeLive.status?.sources?.find((s) => s.source === "CSC Measurement")
          ?.received >= n,
      stream.csc.length,
      { timeout: 10_000 },
    )
    .catch(() => {});
  const st = await page.evaluate(() => window.veloframeLive.status);
  const imu = st.sources.find((s) => s.source === "veloframe IMU frames");
  const csc = st.sources.find((s) => s.source === "CSC Measurement");
  assert.equal(imu.received, stream.frames);
  assert.equal(imu.decoded, stream.frames);
  assert.equal(imu.rejected, 0);
  assert.ok(Math.abs(imu.rate_hz - 100) < 0.5, `IMU rate ${imu.rate_hz}`);
  assert.equal(csc.received, stream.csc.length);
  assert.ok(Math.abs(csc.rate_hz - 1) < 0.05, `CSC rate ${csc.rate_hz}`);
  assert.ok(Math.abs(st.imu_sample_rate_hz - 100) < 0.5);
  assert.equal(st.lost_samples, 0);
  assert.equal(st.row_source, "veloframe IMU frames");
  const shown = await page
    .locator('#rates tr[data-source="veloframe IMU frames"] td')
    .nth(1)
    .textContent();
  assert.match(shown, /^100\.0 Hz$/);

  // The recorded CSV is what was sent: counts × scale, device-timed rows 10 ms apart.
  const csv = parseCsv(await downloadCsv(page));
  assert.equal(csv.header, CANONICAL_HEADER);
  assert.equal(csv.rows.length, stream.sent.length);
  for (let r = 0; r < csv.rows.length; r++) {
    const c = stream.counts[stream.sent[r]];
    const row = csv.rows[r];
    for (let k = 0; k < 3; k++)
      assert.ok(
        row[1 + k] === c[k] * stream.accScale,
        `row ${r} acc ${k}: ${row[1 + k]} ≠ ${c[k] * stream.accScale}`,
      );
    for (let k = 0; k < 3; k++)
      assert.ok(
        row[4 + k] === c[3 + k] * stream.gyroScale,
        `row ${r} gyro ${k}: ${row[4 + k]} ≠ ${c[3 + k] * stream.gyroScale}`,
      );
    if (r > 0)
      assert.ok(
        Math.abs(row[0] - csv.rows[r - 1][0] - 0.01) < 1e-6,
        `row ${r} time step ${row[0] - csv.rows[r - 1][0]}`,
      );
  }
  // Speed from CSC: every notification with a new revolution gives one speed cell, close to the ride's.
  const speeds = csv.rows.filter((r) => Number.isFinite(r[7]));
  assert.ok(
    speeds.length >= stream.csc.length * 0.5,
    `${speeds.length} speed cells for ${stream.csc.length} CSC notifications`,
  );
  const t0 = csv.rows[0][0];
  let worst = 0;
  let cruising = 0;
  for (const row of speeds) {
    const i = Math.round((row[0] - t0) * 100);
    const truth = ride.speed_mps[Math.min(ride.speed_mps.length - 1, i)];
    const before = ride.speed_mps[Math.max(0, i - 300)];
    // Cruising (the same speed for the last 3 s): the wheel-event average equals the truth.
    if (truth > 3 && Math.abs(before - truth) < 1e-9)
      ((worst = Math.max(worst, Math.abs(row[7] - truth) / truth)), cruising++);
  }
  assert.ok(cruising > 10, `only ${cruising} cruising speed cells`);
  // Each revolution's value (not the notification's mean) is checked: the stream's event times lie
  // on the 10 ms sample grid (±1 % of a 1 s span), and the linear rate across a notification's
  // revolutions (slope from the previous span's mean) carries that into the values: 1.28 % measured.
  assert.ok(worst < 0.015, `worst CSC speed error while cruising ${(worst * 100).toFixed(2)} %`);

  // Redrawn once per animation frame at most, not per sample.
  const counts = await page.evaluate(() => ({
    redraws: window.veloframeLive.redraws,
    updates: window.veloframeLive.updates,
  }));
  assert.ok(
    counts.redraws <= counts.updates + 1 && counts.redraws < rows / 10,
    JSON.stringify(counts),
  );

  // The page converges to the ride's mounting (once the rows held for late speeds have settled).
  await waitSettled(page);
  const est = await page.evaluate(() => ({ estimate: window.veloframeLive.estimate }));
  assert.ok(est.estimate, "the live session reports an estimate");
  assert.ok(
    est.estimate.rotation_sf_to_bf,
    `no mounting after the ride: ${est.estimate.reasons?.join("; ")}`,
  );
  const error = geodesicDeg(est.estimate.rotation_sf_to_bf, ride.rotation);
  t.diagnostic(
    `live mounting error ${error.toFixed(2)}° after ${rows} rows (status ${est.estimate.status}); replay ${wallS.toFixed(1)} s wall time for a 90 s ride`,
  );
  assert.ok(error < MOUNTING_TOLERANCE_DEG, `mounting error ${error.toFixed(2)}°`);
  await page.screenshot({ path: resolve(ARTIFACTS, "live.png"), fullPage: true });
  assert.deepEqual(page.problems, []);
  await page.context().close();
});

test("a Thingy:52 gets its motion rate written, then its raw data and pressure are recorded", async () => {
  const THINGY_MOTION = "ef680400-9b35-4933-9b10-52ffa9740042";
  const THINGY_ENV = "ef680200-9b35-4933-9b10-52ffa9740042";
  const RAW = "ef680406-9b35-4933-9b10-52ffa9740042";
  const PRESSURE = "ef680202-9b35-4933-9b10-52ffa9740042";
  const CONFIG = "ef680401-9b35-4933-9b10-52ffa9740042";
  const page = await newPage(shared.env.browser, {
    init: [[installMockBluetooth, { name: "Thingy", services: [THINGY_MOTION, THINGY_ENV] }]],
  });
  await openLive(page, shared.env.url);
  // Choose only the Thingy sources, at 50 Hz.
  for (const box of await page.locator("#ble-source-list input").all()) {
    const id = await box.getAttribute("value");
    await (["thingy", "thingy_pressure"].includes(id) ? box.check() : box.uncheck());
  }
  await page.locator("#thingy-rate").selectOption("50");
  await connect(page);
  const mock = await page.evaluate(() => ({
    requests: window.__mockBle.requests,
    writes: window.__mockBle.writes,
    subscribed: [...window.__mockBle.subscribed],
  }));
  assert.deepEqual(mock.requests[0].filters, [{ namePrefix: "Thingy" }]);
  assert.deepEqual(
    mock.writes,
    [{ uuid: CONFIG, bytes: [...shared.vf.LiveSession.thingyMotionConfig(50)] }],
    "the motion rate is written before subscribing",
  );
  assert.deepEqual(mock.subscribed.sort(), [PRESSURE, RAW]);

  // 50 Hz raw notifications (accelerometer 6Q10 g, gyroscope 11Q5 °/s, compass) and 1 Hz pressure.
  const items = [];
  const counts = [];
  for (let i = 0; i < 250; i++) {
    const c = [10 * (i % 7) - 30, 5 * (i % 3), -1024 + (i % 11), 32 * (i % 5), -16, 8 * (i % 2)];
    counts.push(c);
    const b = new DataView(new ArrayBuffer(18));
    [...c, 100, -200, 300].forEach((v, k) => b.setInt16(2 * k, v, true));
    items.push({ uuid: RAW, bytes: [...new Uint8Array(b.buffer)], t_ms: i * 20 });
    if (i % 50 === 25) {
      const p = new DataView(new ArrayBuffer(5));
      p.setInt32(0, 1013, true);
      p.setUint8(4, 25);
      items.push({ uuid: PRESSURE, bytes: [...new Uint8Array(p.buffer)], t_ms: i * 20 + 1 });
    }
  }
  await page.evaluate((items) => window.__mockBle.play(items, { perTick: 100 }), items);
  await page.waitForFunction(() => window.veloframeLive.samples === 250);
  const st = await page.evaluate(() => window.veloframeLive.status);
  const raw = st.sources.find((s) => s.source === "Thingy Raw Data");
  assert.equal(raw.decoded, 250);
  assert.ok(Math.abs(raw.rate_hz - 50) < 0.5, `Thingy rate ${raw.rate_hz}`);
  assert.equal(st.row_source, "Thingy Raw Data");
  const csv = parseCsv(await downloadCsv(page));
  assert.equal(csv.rows.length, 250);
  for (let r = 0; r < 250; r++) {
    const c = counts[r];
    // The firmware sends the gravity direction; the assembler negates it into specific force.
    for (let k = 0; k < 3; k++)
      assert.ok(
        csv.rows[r][1 + k] === -((c[k] / 1024) * 9.80665),
        `row ${r} acc ${k}: ${csv.rows[r][1 + k]}`,
      );
    for (let k = 0; k < 3; k++)
      assert.ok(csv.rows[r][4 + k] === c[3 + k] / 32, `row ${r} gyro ${k}`);
  }
  const pressures = csv.rows.map((r) => r[9]).filter(Number.isFinite);
  assert.deepEqual(pressures, [101325, 101325, 101325, 101325, 101325]);
  assert.deepEqual(page.problems, []);
  await page.context().close();
});

/** The estimator on a simulated ride's file (the dashboard binding), for comparison. */
function fileEstimate(sim) {
  sim.start(undefined);
  while (sim.feed(100_000) < sim.sampleCount());
  sim.finish();
  return sim.estimate();
}

/** Waits (bounded) until the page has settled every row held for late wheel speeds. */
async function waitSettled(page) {
  await page.waitForFunction(() => window.veloframeLive.status?.samples_held === 0, null, {
    timeout: 20_000,
  });
}

test("a simulated 10-minute ride (veloframe::sim) streamed live gives the file's result", async (t) => {
  const ESS_SERVICE = "0000181a-0000-1000-8000-00805f9b34fb";
  const sim = shared.vf.Session.simulate("commute_hills", 7n, 600);
  const ride = rideFromCsv(sim.rideCsv());
  const truth = sim.truth();
  const file = fileEstimate(sim);
  sim.free();
  // ±8 g and ±2000 °/s ranges (4096 LSB/g, 16.4 LSB/°/s); 5 samples per notification (large MTU);
  // the CSC sensor's revolutions are the file's wheel and crank pulses.
  const stream = notificationStream(shared.vf, ride, {
    samplesPerFrame: 5,
    lsbPerG: 4096,
    lsbPerDps: 16.4,
    pulses: ride.pulses,
    circumferenceM: truth.wheel_circumference_m,
  });
  const page = await newPage(shared.env.browser, {
    init: [
      [
        installMockBluetooth,
        {
          name: "veloframe IMU",
          services: [IMU_SERVICE, CSC_SERVICE, ESS_SERVICE],
          values: { [IMU_FORMAT]: stream.format },
        },
      ],
    ],
  });
  await openLive(page, shared.env.url);
  await page.locator('#ble-source-list input[value="ess"]').check();
  // The rider enters the bike's wheel circumference.
  await page.locator("#wheel-circumference").fill(String(truth.wheel_circumference_m));
  await connect(page);
  const started = Date.now();
  await page.evaluate((items) => window.__mockBle.play(items, { perTick: 100 }), stream.items);
  const rows = await waitForRows(page, stream.sent.length, 120_000);
  const wallS = (Date.now() - started) / 1000;
  assert.equal(rows, ride.times_s.length);
  // The last rows are held for late wheel speeds until the sources go quiet (2 s), then settled.
  await waitSettled(page);
  await page
    .waitForFunction(
      (n) =>
        window.veloframeLive.status?.sources?.find((s) => s.source === "Pressure")?.decoded >= n,
      stream.pressure.length,
      { timeout: 10_000 },
    )
    .catch(() => {});
  const st = await page.evaluate(() => window.veloframeLive.status);
  assert.equal(st.lost_samples, 0);
  assert.equal(st.sources.find((s) => s.source === "Pressure").decoded, stream.pressure.length);
  const e = await page.evaluate(() => window.veloframeLive.estimate);
  assert.ok(e.rotation_sf_to_bf, `no mounting after 10 minutes: ${e.reasons.join("; ")}`);
  const error = geodesicDeg(e.rotation_sf_to_bf, truth.rotation_sf_to_bf);
  const apart = geodesicDeg(e.rotation_sf_to_bf, file.rotation_sf_to_bf);
  t.diagnostic(
    `simulated commute_hills seed 7, 600 s: live ${apart.toFixed(3)}° from the file's result (live ${error.toFixed(2)}° from truth, ${e.status}, ${e.events.braking_accepted} brakings; file ${geodesicDeg(file.rotation_sf_to_bf, truth.rotation_sf_to_bf).toFixed(2)}°, ${file.status}, ${file.events.braking_accepted} brakings), replay ${wallS.toFixed(1)} s wall time`,
  );
  // Issue 11 asks 0.3° and ±1 braking (docs/live.md).
  assert.ok(apart < LIVE_VS_FILE_DEG, `live is ${apart.toFixed(3)}° from the file's result`);
  assert.ok(
    Math.abs(e.events.braking_accepted - file.events.braking_accepted) <= LIVE_VS_FILE_BRAKINGS,
    `brakings: live ${e.events.braking_accepted}, file ${file.events.braking_accepted}`,
  );
  assert.deepEqual(page.problems, []);
  await page.context().close();
});
