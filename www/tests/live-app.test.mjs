// Browser tests of the live page as an app: a ride file replayed through the live path at full
// speed gives the file's result; the calibration exports from the live page; the service worker
// makes the page and its replay work offline; the manifest passes Chromium's installability check;
// the screen wake lock is held while recording and released after; a Cycling Power meter (mock
// device) feeds speed, cadence and power; structured reasons become progress bars.
import { test } from "node:test";
import assert from "node:assert/strict";
import { readFileSync, mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve } from "node:path";
import { chromium } from "playwright-core";
import {
  sharedBrowserAndWasm,
  newPage,
  openLive,
  geodesicDeg,
  rotationEntriesApart,
  ARTIFACTS,
  CHROMIUM,
  ARGS,
} from "./live/harness.mjs";
import { installMockBluetooth } from "./live/mock-bluetooth.mjs";

const shared = sharedBrowserAndWasm();
// Replay of a ride file against the same file through the dashboard binding: issue 11's goal,
// 0.3° and ±1 braking (measured 0.29° and the file's 8 brakings, docs/live-page.md).
const REPLAY_VS_FILE_DEG = 0.3;
const REPLAY_VS_FILE_BRAKINGS = 1;

function simulated(seed, durationS) {
  const sim = shared.vf.Session.simulate("commute_hills", BigInt(seed), durationS);
  const csv = sim.rideCsv();
  sim.start(undefined);
  while (sim.feed(100_000) < sim.sampleCount());
  const file = sim.estimate();
  sim.free();
  return { csv, file };
}

/** Stubs navigator.wakeLock, counting requests and releases in window.__wake. */
function stubWakeLock() {
  const wake = { requests: 0, releases: 0, held: 0 };
  window.__wake = wake;
  Object.defineProperty(Navigator.prototype, "wakeLock", {
    configurable: true,
    get: () => ({
      async request(type) {
        if (type !== "screen") throw new TypeError(type);
        wake.requests++;
        wake.held++;
        const sentinel = new EventTarget();
        sentinel.released = false;
        sentinel.release = async () => {
          if (sentinel.released) return;
          sentinel.released = true;
          wake.releases++;
          wake.held--;
          sentinel.dispatchEvent(new Event("release"));
        };
        return sentinel;
      },
    }),
  });
}

async function replay(page, name, csv, speed = "max") {
  await page
    .locator("#replay-file")
    .setInputFiles({ name, mimeType: "text/csv", buffer: Buffer.from(csv) });
  const options = await page
    .locator("#replay-speed option")
    .evaluateAll((os) => os.map((o) => o.value));
  assert.equal(options[options.length - 1], "max", "the last speed is the fastest");
  await page.locator("#replay-speed").selectOption(speed);
  await page.locator("#replay-start").click();
  await page
    .waitForFunction(() => document.querySelector("#replay-start").disabled, null, {
      timeout: 5_000,
    })
    .catch(() => {});
  const wasDisabled = await page.evaluate(
    () => window.veloframeLive.replaying || document.querySelector("#replay-start").disabled,
  );
  await page.waitForFunction(
    () => !document.querySelector("#replay-start").disabled && !window.veloframeLive.replaying,
    null,
    { timeout: 120_000 },
  );
  await page.waitForFunction(() => window.veloframeLive.status?.samples_held === 0, null, {
    timeout: 20_000,
  });
  return wasDisabled;
}

test("a ride file replayed as live at full speed gives the file's result, and its calibration exports", async (t) => {
  const { csv, file } = simulated(7, 600);
  const page = await newPage(shared.env.browser, { init: [[stubWakeLock]] });
  await openLive(page, shared.env.url);
  const started = Date.now();
  const disabled = await replay(page, "commute_hills-7.csv", csv);
  const wallS = (Date.now() - started) / 1000;
  assert.ok(disabled, "#replay-start is disabled while the replay runs");
  const e = await page.evaluate(() => window.veloframeLive.estimate);
  assert.ok(e?.rotation_sf_to_bf, `no mounting after the replay: ${e?.reasons?.join("; ")}`);
  const apart = geodesicDeg(e.rotation_sf_to_bf, file.rotation_sf_to_bf);
  t.diagnostic(
    `replay of a 600 s ride at full speed: ${wallS.toFixed(1)} s wall time; ${apart.toFixed(3)}° from the file's result (live ${e.status}, ${e.events.braking_accepted} brakings; file ${file.status}, ${file.events.braking_accepted} brakings)`,
  );
  assert.ok(apart < REPLAY_VS_FILE_DEG, `replay ${apart.toFixed(3)}° from the file's result`);
  assert.ok(
    Math.abs(e.events.braking_accepted - file.events.braking_accepted) <= REPLAY_VS_FILE_BRAKINGS,
    `brakings: replay ${e.events.braking_accepted}, file ${file.events.braking_accepted}`,
  );
  const rows = await page.evaluate(() => window.veloframeLive.samples);
  assert.equal(rows, csv.trim().split("\n").length - 1, "one row per file row");
  // The wake lock was held during the replay and let go after it.
  const wake = await page.evaluate(() => window.__wake);
  assert.ok(wake.requests >= 1, JSON.stringify(wake));
  assert.equal(wake.held, 0, `wake lock still held after the replay: ${JSON.stringify(wake)}`);
  // Export calibration: the dashboard's veloframe.calibration/1 JSON.
  const [dl] = await Promise.all([
    page.waitForEvent("download"),
    page.locator("#export-calibration").click(),
  ]);
  const calibration = JSON.parse(readFileSync(await dl.path(), "utf8"));
  assert.equal(calibration.schema, "veloframe.calibration/1");
  const apartEntries = rotationEntriesApart(calibration.rotation_sf_to_bf, e.rotation_sf_to_bf);
  assert.ok(apartEntries < 1e-12, `exported rotation off by ${apartEntries}`);
  assert.deepEqual(page.problems, []);
  await page.context().close();
});

test("the wake lock is requested while a Bluetooth source records and released when it disconnects", async () => {
  const CSC_SERVICE = "00001816-0000-1000-8000-00805f9b34fb";
  const page = await newPage(shared.env.browser, {
    init: [[stubWakeLock], [installMockBluetooth, { name: "CSC", services: [CSC_SERVICE] }]],
  });
  await openLive(page, shared.env.url);
  for (const box of await page.locator("#ble-source-list input").all()) {
    await ((await box.getAttribute("value")) === "csc" ? box.check() : box.uncheck());
  }
  await page.locator("#connect").click();
  await page.waitForFunction(() => window.__wake.held === 1, null, { timeout: 10_000 });
  await page.locator("#devices button").click();
  await page.waitForFunction(() => window.__wake.held === 0 && window.__wake.releases === 1, null, {
    timeout: 10_000,
  });
  assert.deepEqual(page.problems, []);
  await page.context().close();
});

/**
 * Makes the live worker fail requests of type `mode.type`: the page's `Worker` is wrapped so such
 * a request gets `{type: "error", id, message}` back ("reply") or the worker fires an `error`
 * event and never answers ("die"). Other requests go to the real worker.
 */
function failWorkerRequests(mode) {
  const Real = window.Worker;
  window.Worker = class extends Real {
    postMessage(msg, transfer) {
      if (msg?.type !== mode.type) return super.postMessage(msg, transfer);
      setTimeout(() => {
        if (mode.how === "reply")
          this.dispatchEvent(
            new MessageEvent("message", {
              data: { type: "error", id: msg.id, message: `stub: no ${msg.type}` },
            }),
          );
        else this.dispatchEvent(new ErrorEvent("error", { message: "stub: worker died" }));
      }, 50);
    }
  };
}

for (const how of ["reply", "die"]) {
  test(`a CSV request whose worker ${how === "reply" ? "replies with an error" : "dies"} shows an error instead of waiting`, async () => {
    const { csv } = simulated(3, 20);
    const page = await newPage(shared.env.browser, {
      init: [[failWorkerRequests, { type: "csv", how }]],
    });
    await openLive(page, shared.env.url);
    const message = how === "reply" ? "stub: no csv" : "stub: worker died";
    // The replay ends with a CSV request (to know the worker took every record): it must end.
    await page
      .locator("#replay-file")
      .setInputFiles({ name: "short.csv", mimeType: "text/csv", buffer: Buffer.from(csv) });
    await page.locator("#replay-start").click();
    await page.waitForFunction(
      () => !document.querySelector("#replay-start").disabled && !window.veloframeLive.replaying,
      null,
      { timeout: 30_000 },
    );
    const error = page.locator("#error");
    assert.ok(await error.isVisible(), "the error is shown");
    assert.match(await error.textContent(), new RegExp(message));
    // The download button: a clear error, no file, no unhandled rejection.
    await page.evaluate(() => (document.getElementById("error").textContent = ""));
    let downloaded = false;
    page.on("download", () => (downloaded = true));
    await page.locator("#download").click();
    await page.waitForFunction(
      () => document.getElementById("error").textContent.includes("could not be made"),
      null,
      { timeout: 5_000 },
    );
    assert.match(
      await error.textContent(),
      new RegExp(`^The ride CSV could not be made: .*${message}`),
    );
    assert.equal(downloaded, false);
    assert.deepEqual(page.problems, []);
    await page.context().close();
  });
}

test("offline: the service worker serves the page and the wasm module, and a replay still works", async () => {
  const { csv } = simulated(3, 60);
  const context = await shared.env.browser.newContext({
    viewport: { width: 400, height: 850 },
    acceptDownloads: true,
  });
  const page = await newPage(shared.env.browser, { context });
  await openLive(page, shared.env.url);
  await page.evaluate(async () => {
    const reg = await navigator.serviceWorker.ready;
    return reg.active?.scriptURL;
  });
  const cached = await page.evaluate(async () => {
    const keys = await caches.keys();
    const c = await caches.open(keys.find((k) => k.startsWith("veloframe-live-")));
    return { keys, files: (await c.keys()).map((r) => new URL(r.url).pathname) };
  });
  const version = await page.evaluate(() => window.veloframeLive.version);
  assert.ok(
    cached.keys.includes(`veloframe-live-${version}`),
    `cache named by the wasm version: ${cached.keys}`,
  );
  for (const f of [
    "/live.html",
    "/live.js",
    "/worker-requests.js",
    "/pkg/wasm-full/veloframe_bg.wasm",
    "/manifest.webmanifest",
  ])
    assert.ok(cached.files.includes(f), `${f} not cached`);
  await context.setOffline(true);
  await page.reload();
  await page.waitForFunction(() => document.body.dataset.state === "ready", null, {
    timeout: 30_000,
  });
  assert.ok(
    await page.evaluate(() => !!navigator.serviceWorker.controller),
    "the reloaded page is served by the worker",
  );
  await replay(page, "short.csv", csv);
  const rows = await page.evaluate(() => window.veloframeLive.samples);
  assert.equal(rows, csv.trim().split("\n").length - 1);
  // The phone layout (docs/img/live-phone.png is copied from here).
  await page.evaluate(() => scrollTo(0, 0));
  const width = await page.evaluate(() => document.documentElement.scrollWidth);
  assert.ok(width <= 400, `the phone layout is ${width} px wide in a 400 px viewport`);
  await page.screenshot({ path: resolve(ARTIFACTS, "live-phone.png"), fullPage: false });
  assert.deepEqual(
    page.problems.filter((p) => !p.includes("ERR_INTERNET_DISCONNECTED")),
    [],
  );
  await context.close();
});

test("the manifest passes Chromium's installability check", async () => {
  // Not in an incognito context (Chromium does not install from one): a persistent profile.
  const profile = mkdtempSync(join(tmpdir(), "veloframe-install-"));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    args: ARGS,
  });
  const page = context.pages()[0] ?? (await context.newPage());
  await openLive(page, shared.env.url);
  await page.evaluate(() => navigator.serviceWorker.ready);
  const cdp = await page.context().newCDPSession(page);
  let errors = null;
  for (let i = 0; i < 20; i++) {
    ({ installabilityErrors: errors } = await cdp.send("Page.getInstallabilityErrors"));
    if (!errors.length) break;
    await new Promise((ok) => setTimeout(ok, 250));
  }
  assert.deepEqual(errors, []);
  const manifest = await cdp.send("Page.getAppManifest");
  assert.deepEqual(manifest.errors, []);
  const parsed = JSON.parse(manifest.data);
  assert.equal(parsed.display, "standalone");
  assert.deepEqual(parsed.icons.map((i) => i.sizes).sort(), ["192x192", "512x512", "512x512"]);
  await context.close();
  rmSync(profile, { recursive: true, force: true });
});

test("a Cycling Power meter (mock device) gives power, speed from 1/2048 s wheel times, and cadence", async () => {
  const CP_SERVICE = "00001818-0000-1000-8000-00805f9b34fb";
  const CP_MEASUREMENT = "00002a63-0000-1000-8000-00805f9b34fb";
  const IMU_SERVICE = "7e1a0001-3c5d-4f6b-9a2e-5b8c0d4f6a71";
  const IMU_FORMAT = "7e1a0003-3c5d-4f6b-9a2e-5b8c0d4f6a71";
  const IMU_FRAMES = "7e1a0002-3c5d-4f6b-9a2e-5b8c0d4f6a71";
  const vf = shared.vf;
  const format = [...vf.LiveSession.encodeImuFormat(10_000, 16384, 16.4)];
  const page = await newPage(shared.env.browser, {
    init: [
      [
        installMockBluetooth,
        {
          name: "Power + IMU",
          services: [IMU_SERVICE, CP_SERVICE],
          values: { [IMU_FORMAT]: format },
        },
      ],
    ],
  });
  await openLive(page, shared.env.url);
  for (const box of await page.locator("#ble-source-list input").all()) {
    await (["cp", "imu"].includes(await box.getAttribute("value")) ? box.check() : box.uncheck());
  }
  await page.locator("#connect").click();
  await page.waitForFunction(() => window.veloframeLive.links[0]?.uiState === "connected", null, {
    timeout: 10_000,
  });
  const mock = await page.evaluate(() => ({
    requests: window.__mockBle.requests,
    subscribed: [...window.__mockBle.subscribed],
  }));
  assert.deepEqual(mock.requests[0].filters, [
    { services: [IMU_SERVICE] },
    { services: [CP_SERVICE] },
  ]);
  assert.deepEqual(mock.subscribed.sort(), [CP_MEASUREMENT, IMU_FRAMES].sort());
  // 20 s of 100 Hz resting IMU frames; the power meter notifies once a second: 200 W, a wheel
  // revolution every 0.47 s (2.13 m → 4.53 m/s; times in 1/2048 s), a crank one every 0.8 s (75 rpm).
  const items = [];
  for (let i = 0; i < 2000; i++) {
    const bytes = vf.LiveSession.encodeImuFrame(
      i,
      i * 10_000,
      Int16Array.from([0, 0, 16384, 0, 0, 0]),
    );
    items.push({ uuid: IMU_FRAMES, bytes: [...bytes], t_ms: i * 10 + 5 });
  }
  for (let s = 1; s <= 20; s++) {
    const b = new DataView(new ArrayBuffer(14));
    b.setUint16(0, 0x30, true); // wheel and crank revolution data
    b.setInt16(2, 200, true);
    const wheel = Math.floor(s / 0.47);
    b.setUint32(4, wheel, true);
    b.setUint16(8, Math.round(wheel * 0.47 * 2048) % 65536, true);
    const crank = Math.floor(s / 0.8);
    b.setUint16(10, crank, true);
    b.setUint16(12, Math.round(crank * 0.8 * 1024) % 65536, true);
    items.push({ uuid: CP_MEASUREMENT, bytes: [...new Uint8Array(b.buffer)], t_ms: s * 1000 + 20 });
  }
  items.sort((a, b) => a.t_ms - b.t_ms);
  await page.evaluate((items) => window.__mockBle.play(items, { perTick: 200 }), items);
  await page.waitForFunction(() => window.veloframeLive.samples >= 2000, null, { timeout: 20_000 });
  await page.waitForFunction(() => window.veloframeLive.status?.samples_held === 0, null, {
    timeout: 20_000,
  });
  const st = await page.evaluate(() => window.veloframeLive.status);
  const cp = st.sources.find((s) => s.source === "CP Measurement");
  assert.equal(cp.decoded, 20);
  assert.equal(cp.rejected, 0);
  assert.equal(st.last_power_w, 200);
  await page.waitForFunction(() => /200 W/.test(document.querySelector("#summary").textContent));
  const [dl] = await Promise.all([
    page.waitForEvent("download"),
    page.locator("#download").click(),
  ]);
  const rows = readFileSync(await dl.path(), "utf8")
    .trim()
    .split("\n")
    .slice(1)
    .map((l) => l.split(","));
  const speeds = rows.filter((r) => r[7] !== "").map((r) => Number(r[7]));
  const cadences = rows.filter((r) => r[8] !== "").map((r) => Number(r[8]));
  assert.ok(speeds.length >= 30, `${speeds.length} speed cells (one per wheel revolution)`);
  for (const v of speeds) assert.ok(Math.abs(v - 2.13 / 0.47) < 0.05, `speed ${v}`);
  assert.ok(cadences.length >= 15, `${cadences.length} cadence cells`);
  for (const c of cadences) assert.ok(Math.abs(c - 75) < 1, `cadence ${c}`);
  assert.deepEqual(page.problems, []);
  await page.context().close();
});

test("structured reasons show their message and a progress bar; unknown codes and old estimates still show", async () => {
  const page = await newPage(shared.env.browser);
  await openLive(page, shared.env.url);
  const got = await page.evaluate(async () => {
    const { renderReasons } = await import("./reasons.js");
    const ul = document.createElement("ul");
    renderReasons(ul, {
      reasons: [
        "2 more brakings from above 15 km/h",
        "orientation bound 2.4° > 1.5°",
        "a new thing",
      ],
      reason_details: [
        {
          code: "more_brakings",
          message: "2 more brakings from above 15 km/h",
          have: 3,
          need: 5,
          unit: "brakings",
        },
        {
          code: "orientation_bound",
          message: "orientation bound 2.4° > 1.5°",
          have: 2.4,
          need: 1.5,
          unit: "deg",
        },
        { code: "some_future_code", message: "a new thing", have: null, need: null, unit: null },
      ],
    });
    const items = [...ul.children].map((li) => ({
      code: li.dataset.code,
      text: li.querySelector("span").textContent,
      bar: li.querySelector("progress")?.value ?? null,
    }));
    const old = document.createElement("ul");
    renderReasons(old, { reasons: ["no braking seen yet"] });
    return { items, old: [...old.children].map((li) => li.textContent) };
  });
  assert.deepEqual(
    got.items.map((i) => i.code),
    ["more_brakings", "orientation_bound", "some_future_code"],
  );
  assert.equal(got.items[0].text, "2 more brakings from above 15 km/h");
  assert.ok(Math.abs(got.items[0].bar - 0.6) < 1e-9);
  assert.ok(Math.abs(got.items[1].bar - 1.5 / 2.4) < 1e-9);
  assert.equal(got.items[2].bar, null);
  assert.equal(got.items[2].text, "a new thing");
  assert.deepEqual(got.old, ["no braking seen yet"]);
  await page.context().close();
});
