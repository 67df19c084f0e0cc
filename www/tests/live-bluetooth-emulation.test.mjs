// The live page's real Web Bluetooth path (chooser → connect → discovery → read format → subscribe
// → reconnect) against Chromium's DevTools BluetoothEmulation domain: a fake central with one
// simulated peripheral, whose GATT operations the test answers. BluetoothEmulation cannot push
// notifications, so the 100 Hz stream is tested with a page-level mock (live.test.mjs).
// Where this Chromium lacks a command, the test prints why and skips. Run: node --test.
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { launch, newPage, openLive, wasm } from "./live/harness.mjs";

const IMU_SERVICE = "7e1a0001-3c5d-4f6b-9a2e-5b8c0d4f6a71";
const IMU_FRAMES = "7e1a0002-3c5d-4f6b-9a2e-5b8c0d4f6a71";
const IMU_FORMAT = "7e1a0003-3c5d-4f6b-9a2e-5b8c0d4f6a71";
const CSC_SERVICE = "00001816-0000-1000-8000-00805f9b34fb";
const CSC_MEASUREMENT = "00002a5b-0000-1000-8000-00805f9b34fb";
const CCCD = "00002902-0000-1000-8000-00805f9b34fb";
const ADDRESS = "09:09:09:09:09:09";
const HCI_SUCCESS = 0;

let env;
let skipReason = null;
before(async () => {
  // Web Bluetooth on Linux is behind this flag (chrome://flags/#enable-experimental-web-platform-features).
  env = await launch(["--enable-experimental-web-platform-features"]);
});
after(async () => {
  await env?.close();
});

/** Sends a CDP command; a missing command or domain becomes a skip reason instead of a failure. */
async function send(session, method, params) {
  try {
    return await session.send(method, params);
  } catch (e) {
    if (/wasn't found|not found|not supported|Unknown|unknown/i.test(e.message)) {
      skipReason = `${method} is not available in this Chromium: ${e.message}`;
      return null;
    }
    throw e;
  }
}

test("chooser, connect, discovery, format read, subscribe and reconnect through BluetoothEmulation", async (t) => {
  const vf = await wasm();
  const format = vf.LiveSession.encodeImuFormat(10_000, 16384, 16.4);
  const page = await newPage(env.browser);
  await openLive(page, env.url);
  if (!(await page.evaluate(() => !!navigator.bluetooth))) {
    console.log(
      "# skipped: navigator.bluetooth is missing even with --enable-experimental-web-platform-features",
    );
    t.skip("no navigator.bluetooth in this Chromium build");
    return;
  }
  const bp = await env.browser.newBrowserCDPSession();
  const dp = await page.context().newCDPSession(page);
  const log = [];
  const ops = [];
  const ok = async (method, params) => {
    const r = await send(bp, method, params);
    if (r === null) throw new Error(`skip: ${skipReason}`);
    return r;
  };
  try {
    await ok("BluetoothEmulation.enable", { state: "powered-on", leSupported: true });
    await ok("BluetoothEmulation.simulatePreconnectedPeripheral", {
      address: ADDRESS,
      name: "veloframe IMU",
      manufacturerData: [],
      knownServiceUuids: [IMU_SERVICE, CSC_SERVICE],
    });
    bp.on("BluetoothEmulation.gattOperationReceived", ({ address, type }) => {
      ops.push(`gatt:${type}`);
      bp.send("BluetoothEmulation.simulateGATTOperationResponse", {
        address,
        type,
        code: HCI_SUCCESS,
      }).catch((e) => log.push(e.message));
    });
    const ids = {};
    bp.on("BluetoothEmulation.characteristicOperationReceived", ({ characteristicId, type }) => {
      ops.push(`${ids[characteristicId] ?? characteristicId}:${type}`);
      const data =
        type === "read" && ids[characteristicId] === "format"
          ? Buffer.from(format).toString("base64")
          : undefined;
      bp.send("BluetoothEmulation.simulateCharacteristicOperationResponse", {
        characteristicId,
        type,
        code: HCI_SUCCESS,
        ...(data ? { data } : {}),
      }).catch((e) => log.push(e.message));
    });
    bp.on("BluetoothEmulation.descriptorOperationReceived", ({ descriptorId, type }) => {
      ops.push(`descriptor:${type}`);
      bp.send("BluetoothEmulation.simulateDescriptorOperationResponse", {
        descriptorId,
        type,
        code: HCI_SUCCESS,
      }).catch((e) => log.push(e.message));
    });
    // The chooser: pick the simulated device when the page's requestDevice prompts.
    const prompted = new Promise((resolve) => {
      let chosen = false;
      dp.on("DeviceAccess.deviceRequestPrompted", ({ id, devices }) => {
        ops.push(`prompt:${JSON.stringify(devices)}`);
        if (chosen || !devices.length) return; // the prompt repeats as the device list fills
        chosen = true;
        resolve(devices);
        dp.send("DeviceAccess.selectPrompt", { id, deviceId: devices[0].id }).catch((e) =>
          log.push(e.message),
        );
      });
    });
    if ((await send(dp, "DeviceAccess.enable", {})) === null)
      throw new Error(`skip: ${skipReason}`);
    // The peripheral's GATT database: the veloframe IMU service (format, frames) and CSC.
    const addServices = async () => {
      const { serviceId: imuService } = await ok("BluetoothEmulation.addService", {
        address: ADDRESS,
        serviceUuid: IMU_SERVICE,
      });
      const { characteristicId: formatId } = await ok("BluetoothEmulation.addCharacteristic", {
        serviceId: imuService,
        characteristicUuid: IMU_FORMAT,
        properties: { read: true },
      });
      ids[formatId] = "format"; // at once: the page may already be reconnecting and read it
      const { characteristicId: framesId } = await ok("BluetoothEmulation.addCharacteristic", {
        serviceId: imuService,
        characteristicUuid: IMU_FRAMES,
        properties: { notify: true },
      });
      await ok("BluetoothEmulation.addDescriptor", {
        characteristicId: framesId,
        descriptorUuid: CCCD,
      });
      const { serviceId: cscService } = await ok("BluetoothEmulation.addService", {
        address: ADDRESS,
        serviceUuid: CSC_SERVICE,
      });
      const { characteristicId: cscId } = await ok("BluetoothEmulation.addCharacteristic", {
        serviceId: cscService,
        characteristicUuid: CSC_MEASUREMENT,
        properties: { notify: true },
      });
      await ok("BluetoothEmulation.addDescriptor", {
        characteristicId: cscId,
        descriptorUuid: CCCD,
      });
      Object.assign(ids, { [formatId]: "format", [framesId]: "frames", [cscId]: "csc" });
      return [imuService, cscService];
    };
    const services = await addServices();

    await page.locator("#connect").click();
    const devices = await Promise.race([
      prompted,
      new Promise((_, no) => setTimeout(() => no(new Error("the chooser never prompted")), 20_000)),
    ]);
    assert.equal(devices.length, 1, JSON.stringify(devices));
    await page.waitForFunction(
      () => ["connected", "failed"].includes(window.veloframeLive.links[0]?.uiState),
      null,
      { timeout: 30_000 },
    );
    const err = await page.locator("#error").textContent();
    assert.equal(
      await page.evaluate(() => window.veloframeLive.links[0].uiState),
      "connected",
      `${err} ops: ${ops.join(" ")} ${log.join(" ")}`,
    );
    assert.deepEqual(await page.evaluate(() => window.veloframeLive.links[0].services), [
      "imu",
      "csc",
    ]);
    // The format was read before the frames were subscribed to.
    const readAt = ops.indexOf("format:read");
    const subscribeAt = ops.findIndex((o) => o.startsWith("frames:") && o !== "frames:read");
    assert.ok(readAt >= 0, ops.join(" "));
    assert.ok(subscribeAt < 0 || readAt < subscribeAt, ops.join(" "));
    // The format bytes from the emulated characteristic reached the wasm decoder.
    await page.waitForFunction(
      () =>
        window.veloframeLive.status?.sources.some(
          (s) => s.source === "veloframe IMU format" && s.decoded === 1,
        ),
      null,
      { timeout: 5000 },
    );

    // A dropped link: the page reconnects and subscribes again, without a new session.
    const disconnect = await send(bp, "BluetoothEmulation.simulateGATTDisconnection", {
      address: ADDRESS,
    });
    if (disconnect !== null) {
      // The fake peripheral forgets its GATT database on disconnection (removing the old ids then
      // fails; under load it may not have happened yet, so remove them either way), and the test
      // offers the services again; the page re-discovers them on reconnect.
      for (const serviceId of services)
        await bp.send("BluetoothEmulation.removeService", { serviceId }).catch(() => {});
      await addServices();
    }
    if (disconnect === null) {
      console.log(`# reconnect part skipped: ${skipReason}`);
    } else {
      await page
        .waitForFunction(
          () =>
            window.veloframeLive.disconnects.length === 1 &&
            window.veloframeLive.disconnects[0].end_s != null,
          null,
          { timeout: 15_000 },
        )
        .catch(async (e) => {
          const seen = await page.evaluate(() => ({
            d: window.veloframeLive.disconnects,
            s: window.veloframeLive.links[0].uiState,
            log: document.querySelector("#log").textContent,
          }));
          throw new Error(
            `${e.message}: ${JSON.stringify(seen)} ops: ${ops.join(" ")} ${log.join(" ")}`,
          );
        });
      await page.waitForFunction(
        () =>
          window.veloframeLive.status?.sources.some(
            (s) => s.source === "veloframe IMU format" && s.decoded >= 2,
          ),
        null,
        { timeout: 5000 },
      );
      assert.equal(await page.evaluate(() => window.veloframeLive.links[0].connections), 2);
      assert.deepEqual(await page.evaluate(() => window.veloframeLive.links[0].services), [
        "imu",
        "csc",
      ]);
    }
    assert.deepEqual(page.problems, []);
  } catch (e) {
    if (String(e.message).startsWith("skip:")) {
      console.log(`# skipped: ${skipReason}`);
      t.skip(skipReason);
      return;
    }
    throw e;
  } finally {
    await page.context().close();
  }
});
