// The phone path of the live page in headless Chromium: the Generic Sensor API (Accelerometer and
// Gyroscope, stubbed classes with a known rate) gives rows and the rate delivered; where those
// classes are missing, throw or report an error the page falls back to devicemotion, which DevTools
// sensor overrides (Emulation.setSensorOverrideEnabled / setSensorOverrideReadings) drive for real;
// a geolocation override with a speed drives watchPosition; the recorded rows must carry the
// override values. Run: node --test (in www/tests).
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { launch, newPage, openLive, parseCsv, CANONICAL_HEADER } from "./live/harness.mjs";

let env;
before(async () => {
  env = await launch();
});
after(async () => {
  await env?.close();
});

// devicemotion reports rotationRate in °/s rounded to 0.1 (the spec's precision limit); the
// gyroscope sensor reading is in rad/s.
const toDps = (rad) => Math.round(((rad * 180) / Math.PI) * 10) / 10;

/**
 * Replaces the Generic Sensor API classes in the page: `mode` "missing" (no classes), "throw" (the
 * Gyroscope constructor throws a SecurityError, as under a permissions policy), "error" (start()
 * reports a NotReadableError) or "ok" (readings of `acc` m/s² and `gyro` rad/s every 1000/`hz` ms,
 * timestamps on the page clock). Constructor options land in window.__sensorOptions.
 */
function stubGenericSensors({ mode, hz, acc, gyro }) {
  for (const name of ["Accelerometer", "Gyroscope", "LinearAccelerationSensor", "GravitySensor"])
    delete window[name];
  if (mode === "missing") return;
  window.__sensorOptions = [];
  const make = (kind, xyz) =>
    class extends EventTarget {
      constructor(options) {
        super();
        window.__sensorOptions.push({ kind, ...options });
        if (mode === "throw" && kind === "gyroscope")
          throw new DOMException("stub: blocked by permissions policy", "SecurityError");
        this.x = this.y = this.z = this.timestamp = null;
      }
      start() {
        if (mode === "error") {
          setTimeout(() => {
            const e = new Event("error");
            e.error = new DOMException("stub: no such sensor", "NotReadableError");
            this.dispatchEvent(e);
          }, 10);
          return;
        }
        this.timer = setInterval(() => {
          [this.x, this.y, this.z] = xyz;
          this.timestamp = performance.now();
          this.dispatchEvent(new Event("reading"));
        }, 1000 / hz);
      }
      stop() {
        clearInterval(this.timer);
      }
    };
  window.Accelerometer = make("accelerometer", acc);
  window.Gyroscope = make("gyroscope", gyro);
}

test("the Generic Sensor API (stubbed Accelerometer and Gyroscope) gives rows and its rate", async () => {
  const reading = { acc: [1.25, -0.5, 9.75], gyro: [0.1, -0.2, 0.3] };
  const page = await newPage(env.browser, {
    init: [[stubGenericSensors, { mode: "ok", hz: 25, ...reading }]],
  });
  await openLive(page, env.url);
  await page.locator("#use-motion").check();
  await page.locator("#phone-start").click();
  await page.waitForFunction(() => window.veloframeLive.samples >= 60, null, { timeout: 15_000 });
  const st = await page.evaluate(() => window.veloframeLive.status);
  assert.equal(st.row_source, "Generic Sensor API");
  const src = st.sources.find((s) => s.source === "Generic Sensor API");
  assert.ok(src, JSON.stringify(st.sources));
  assert.equal(src.rejected, 0);
  assert.ok(src.rate_hz > 20 && src.rate_hz < 30, `Generic Sensor rate ${src.rate_hz} Hz`);
  assert.ok(!st.sources.some((s) => s.source === "DeviceMotionEvent"), "no devicemotion rows");
  // The rate delivered (not the 100 Hz asked) is shown.
  await page.waitForFunction(
    () => document.querySelector('#rates tr[data-source="Generic Sensor API"]'),
    null,
    { timeout: 5_000 },
  );
  const shown = await page
    .locator('#rates tr[data-source="Generic Sensor API"] td')
    .nth(1)
    .textContent();
  assert.match(shown, /^2\d\.\d Hz$/);
  const log = await page.locator("#log").textContent();
  assert.match(log, /Generic Sensor API, 100 Hz asked/);
  const options = await page.evaluate(() => window.__sensorOptions);
  assert.deepEqual(options, [
    { kind: "accelerometer", frequency: 100, referenceFrame: "device" },
    { kind: "gyroscope", frequency: 100, referenceFrame: "device" },
  ]);
  await page.locator("#phone-stop").click();
  await page.waitForTimeout(200);
  const [dl] = await Promise.all([
    page.waitForEvent("download"),
    page.locator("#download").click(),
  ]);
  const csv = parseCsv(readFileSync(await dl.path(), "utf8"));
  assert.equal(csv.header, CANONICAL_HEADER);
  assert.ok(csv.rows.length >= 60, `${csv.rows.length} rows`);
  // Units and frame as devicemotion's: m/s² as given, rad/s → °/s, x, y, z in order.
  for (const row of csv.rows) {
    for (let k = 0; k < 3; k++) {
      assert.ok(Math.abs(row[1 + k] - reading.acc[k]) < 1e-6, `acc ${row}`);
      assert.ok(Math.abs(row[4 + k] - (reading.gyro[k] * 180) / Math.PI) < 1e-6, `gyro ${row}`);
    }
  }
  assert.deepEqual(page.problems, []);
  await page.context().close();
});

for (const mode of ["missing", "throw", "error"]) {
  test(`Generic Sensor API ${mode === "missing" ? "missing" : mode === "throw" ? "constructor throws" : "start() fails"}: sensor overrides reach the devicemotion fallback and are recorded`, async () => {
    const page = await newPage(env.browser, {
      init: [[stubGenericSensors, { mode, hz: 25, acc: [0, 0, 9.8], gyro: [0, 0, 0] }]],
    });
    await openLive(page, env.url);
    const cdp = await page.context().newCDPSession(page);
    for (const type of ["accelerometer", "linear-acceleration", "gyroscope"]) {
      try {
        await cdp.send("Emulation.setSensorOverrideEnabled", { enabled: true, type });
      } catch (e) {
        test.skip(
          `Emulation.setSensorOverrideEnabled(${type}) is not supported by this Chromium: ${e.message}`,
        );
        console.log(`# skipped: sensor override ${type} unsupported: ${e.message}`);
        await page.context().close();
        return;
      }
    }
    const set = async (acc, gyroRad) => {
      await cdp.send("Emulation.setSensorOverrideReadings", {
        type: "accelerometer",
        reading: { xyz: { x: acc[0], y: acc[1], z: acc[2] } },
      });
      await cdp.send("Emulation.setSensorOverrideReadings", {
        type: "linear-acceleration",
        reading: { xyz: { x: acc[0], y: acc[1], z: acc[2] - 9.80665 } },
      });
      await cdp.send("Emulation.setSensorOverrideReadings", {
        type: "gyroscope",
        reading: { xyz: { x: gyroRad[0], y: gyroRad[1], z: gyroRad[2] } },
      });
    };
    const first = { acc: [0.5, 1.5, 9.5], gyro: [0.1, -0.2, 0.3] };
    // Both overrides are multiples of 0.1 m/s²: devicemotion rounds to that precision.
    const second = { acc: [-2.2, 0.7, 9.3], gyro: [-0.05, 0.4, 0.02] };
    await set(first.acc, first.gyro);
    await page.locator("#use-motion").check();
    await page.locator("#phone-start").click();
    await page.waitForFunction(() => window.veloframeLive.samples >= 40, null, { timeout: 15_000 });
    await set(second.acc, second.gyro);
    const mark = await page.evaluate(() => window.veloframeLive.samples);
    await page.waitForFunction((n) => window.veloframeLive.samples >= n + 40, mark, {
      timeout: 15_000,
    });
    await page.locator("#phone-stop").click();
    await page.waitForTimeout(200);

    const st = await page.evaluate(() => window.veloframeLive.status);
    const motion = st.sources.find((s) => s.source === "DeviceMotionEvent");
    assert.ok(motion, JSON.stringify(st.sources));
    assert.equal(st.row_source, "DeviceMotionEvent");
    assert.equal(motion.rejected, 0);
    // Chromium delivers devicemotion at its sensor cap (about 60 Hz); the page shows what it measures.
    assert.ok(motion.rate_hz > 20 && motion.rate_hz < 70, `devicemotion rate ${motion.rate_hz} Hz`);
    const shown = await page
      .locator('#rates tr[data-source="DeviceMotionEvent"] td')
      .nth(1)
      .textContent();
    assert.match(shown, /^\d+\.\d Hz$/);

    const [dl] = await Promise.all([
      page.waitForEvent("download"),
      page.locator("#download").click(),
    ]);
    const csv = parseCsv(readFileSync(await dl.path(), "utf8"));
    assert.equal(csv.header, CANONICAL_HEADER);
    assert.equal(csv.rows.length, motion.decoded, "one row per devicemotion event");
    const matches = (row, v) =>
      [0, 1, 2].every((k) => Math.abs(row[1 + k] - v.acc[k]) < 1e-9) &&
      [0, 1, 2].every((k) => Math.abs(row[4 + k] - toDps(v.gyro[k])) < 1e-9);
    const a = csv.rows.filter((r) => matches(r, first)).length;
    const b = csv.rows.filter((r) => matches(r, second)).length;
    assert.ok(a >= 30, `${a} rows carry the first override`);
    assert.ok(b >= 30, `${b} rows carry the second override`);
    // At most a couple of rows from the switch (an event may mix old and new sensor readings).
    assert.ok(
      a + b >= csv.rows.length - 3,
      `${csv.rows.length - a - b} rows match neither override`,
    );
    const firstIndex = csv.rows.findIndex((r) => matches(r, second));
    assert.ok(
      csv.rows.slice(0, firstIndex).every((r) => !matches(r, second)),
      "the override order is kept",
    );
    if (mode !== "missing") {
      const log = await page.locator("#log").textContent();
      assert.match(log, /Generic Sensor API not used \(\w+Error: stub: /);
    }
    assert.deepEqual(page.problems, []);
    await page.context().close();
  });
}

test("a geolocation override with a speed gives speed rows when no wheel sensor reports", async () => {
  const context = await env.browser.newContext({
    acceptDownloads: true,
    permissions: ["geolocation", "accelerometer", "gyroscope"],
  });
  const page = await newPage(env.browser, { context });
  await openLive(page, env.url);
  const cdp = await context.newCDPSession(page);
  for (const type of ["accelerometer", "linear-acceleration", "gyroscope"])
    await cdp.send("Emulation.setSensorOverrideEnabled", { enabled: true, type });
  await cdp.send("Emulation.setSensorOverrideReadings", {
    type: "accelerometer",
    reading: { xyz: { x: 0, y: 0, z: 9.8 } },
  });
  await cdp.send("Emulation.setSensorOverrideReadings", {
    type: "linear-acceleration",
    reading: { xyz: { x: 0, y: 0, z: 0 } },
  });
  await cdp.send("Emulation.setSensorOverrideReadings", {
    type: "gyroscope",
    reading: { xyz: { x: 0, y: 0, z: 0 } },
  });
  try {
    await cdp.send("Emulation.setGeolocationOverride", {
      latitude: 48.1,
      longitude: 11.5,
      accuracy: 5,
      speed: 6.25,
    });
  } catch (e) {
    console.log(`# skipped: Emulation.setGeolocationOverride has no speed here: ${e.message}`);
    test.skip(`geolocation speed override unsupported: ${e.message}`);
    await context.close();
    return;
  }
  await page.locator("#use-geo").check();
  await page.locator("#phone-start").click();
  await page.waitForFunction(
    () => window.veloframeLive.status?.sources.some((s) => s.source === "Geolocation"),
    null,
    { timeout: 15_000 },
  );
  await page.waitForFunction(() => window.veloframeLive.samples >= 30, null, { timeout: 15_000 });
  const [dl] = await Promise.all([
    page.waitForEvent("download"),
    page.locator("#download").click(),
  ]);
  const rows = parseCsv(readFileSync(await dl.path(), "utf8")).rows;
  const speeds = rows.map((r) => r[7]).filter(Number.isFinite);
  assert.ok(speeds.length >= 1, "no speed row");
  assert.ok(
    speeds.every((v) => v === 6.25),
    JSON.stringify(speeds),
  );
  await context.close();
});

test("a refused motion permission (DeviceMotionEvent.requestPermission) is explained", async () => {
  // A context that grants only geolocation: Chromium answers requestPermission() with "denied".
  const context = await env.browser.newContext({ permissions: ["geolocation"] });
  const page = await newPage(env.browser, { context });
  await openLive(page, env.url);
  const hasRequest = await page.evaluate(
    () => typeof DeviceMotionEvent.requestPermission === "function",
  );
  if (!hasRequest) {
    console.log("# skipped: this Chromium has no DeviceMotionEvent.requestPermission()");
    test.skip("no DeviceMotionEvent.requestPermission() in this Chromium");
    await context.close();
    return;
  }
  await page.locator("#phone-start").click();
  await page.waitForSelector("#error:not([hidden])");
  assert.match(await page.locator("#error").textContent(), /Motion sensor permission was denied/);
  assert.equal(await page.locator("#phone-start").isDisabled(), false, "the user can try again");
  assert.deepEqual(page.problems, []);
  await context.close();
});
