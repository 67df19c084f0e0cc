// The live page's Bluetooth link (www/ble.js) against a fake device in Node: what a reconnect does
// when the peripheral offers fewer services than before.
import { test } from "node:test";
import assert from "node:assert/strict";
import { BleLink, UUID } from "../ble.js";

/** A device whose GATT server offers the services in `offered` (a Set of UUIDs, changeable). */
function fakeDevice(offered) {
  const device = new EventTarget();
  device.name = "fake IMU";
  const characteristic = (uuid) => ({
    uuid,
    addEventListener() {},
    removeEventListener() {},
    startNotifications: async () => {},
    stopNotifications: async () => {},
    readValue: async () => new DataView(new Uint8Array([1, 2, 3]).buffer),
  });
  const server = {
    getPrimaryService: async (uuid) => {
      if (!offered.has(uuid)) {
        const e = new Error(`no ${uuid}`);
        e.name = "NotFoundError";
        throw e;
      }
      return { getCharacteristic: async (c) => characteristic(c) };
    },
  };
  device.gatt = {
    connected: false,
    connects: 0,
    connect: async () => {
      device.gatt.connected = true;
      device.gatt.connects++;
      return server;
    },
    disconnect: () => {
      if (!device.gatt.connected) return;
      device.gatt.connected = false;
      device.dispatchEvent(new Event("gattserverdisconnected"));
    },
  };
  return device;
}

/** A link to `device` choosing the IMU and speed sensor, with its states and records kept. */
function link(device) {
  const seen = { states: [], formats: 0, logs: [] };
  const l = new BleLink(device, {
    sources: ["imu", "csc"],
    onRecord: (r) => r.uuid === UUID.imu_format && seen.formats++,
    onState: ({ state }) => seen.states.push(state),
    onLog: (text, level) => seen.logs.push(`${level}: ${text}`),
  });
  return { l, seen };
}

const until = async (what, ok, ms = 15_000) => {
  const start = Date.now();
  while (!ok()) {
    if (Date.now() - start > ms) throw new Error(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 20));
  }
};

/** A drop the page did not ask for: the link notices and reconnects by itself. */
function drop(device) {
  device.gatt.connected = false;
  device.dispatchEvent(new Event("gattserverdisconnected"));
}

test("a reconnect that finds fewer services than before is retried until all are back", async () => {
  const offered = new Set([UUID.imu_service, UUID.csc_service]);
  const device = fakeDevice(offered);
  const { l, seen } = link(device);
  await l.connect();
  assert.deepEqual(l.services, ["imu", "csc"]);
  // The peripheral comes back with the speed sensor's service first, the IMU's a moment later.
  offered.delete(UUID.imu_service);
  drop(device);
  await until("the first reconnect attempt", () => device.gatt.connects >= 2);
  offered.add(UUID.imu_service);
  await until("connected again", () => seen.states.at(-1) === "connected");
  assert.deepEqual(l.services, ["imu", "csc"]);
  assert.equal(l.connections, 2);
  assert.ok(l.disconnects[0].end_ms != null);
  assert.ok(
    seen.logs.some((t) => t.startsWith("warn: ") && t.includes("no longer offers imu")),
    seen.logs.join("\n"),
  );
  await l.close();
});

test("a service gone for good: after three tries the rest is taken, with a warning", async () => {
  const offered = new Set([UUID.imu_service, UUID.csc_service]);
  const device = fakeDevice(offered);
  const { l, seen } = link(device);
  await l.connect();
  offered.delete(UUID.csc_service);
  drop(device);
  await until("connected without the speed sensor", () => seen.states.at(-1) === "connected");
  assert.deepEqual(l.services, ["imu"]);
  assert.equal(device.gatt.connects, 5, "one connection and four reconnect attempts");
  assert.ok(
    seen.logs.some((t) => t.includes("lacks")),
    seen.logs.join("\n"),
  );
  await l.close();
});
