// @ts-check
// Web Bluetooth for the live page: request a device with the services veloframe decodes, connect,
// discover, (read the veloframe IMU format / write the Thingy:52 motion rate), subscribe, and
// reconnect after a drop. Every notification is handed on as a record
//   {k: "ble", uuid, t_ms, bytes}
// (t_ms: the event's time on the page clock, ms). Nothing is decoded here: the wasm core does it.

/** The 128-bit UUIDs of the services and characteristics used (lowercase, as Chrome reports). */
export const UUID = {
  csc_service: "00001816-0000-1000-8000-00805f9b34fb",
  csc_measurement: "00002a5b-0000-1000-8000-00805f9b34fb",
  cp_service: "00001818-0000-1000-8000-00805f9b34fb",
  cp_measurement: "00002a63-0000-1000-8000-00805f9b34fb",
  ess_service: "0000181a-0000-1000-8000-00805f9b34fb",
  ess_pressure: "00002a6d-0000-1000-8000-00805f9b34fb",
  thingy_motion_service: "ef680400-9b35-4933-9b10-52ffa9740042",
  thingy_motion_config: "ef680401-9b35-4933-9b10-52ffa9740042",
  thingy_raw: "ef680406-9b35-4933-9b10-52ffa9740042",
  thingy_env_service: "ef680200-9b35-4933-9b10-52ffa9740042",
  thingy_pressure: "ef680202-9b35-4933-9b10-52ffa9740042",
  imu_service: "7e1a0001-3c5d-4f6b-9a2e-5b8c0d4f6a71",
  imu_frames: "7e1a0002-3c5d-4f6b-9a2e-5b8c0d4f6a71",
  imu_format: "7e1a0003-3c5d-4f6b-9a2e-5b8c0d4f6a71",
};

/**
 * The Bluetooth sources the page offers: which service to ask the chooser for, and what to do
 * once connected. `filter` is what finds such a device in the chooser.
 */
export const BLE_SOURCES = [
  {
    id: "imu",
    name: "veloframe IMU (custom firmware, 100–200 Hz)",
    service: UUID.imu_service,
    filter: { services: [UUID.imu_service] },
  },
  {
    id: "thingy",
    name: "Nordic Thingy:52 motion",
    service: UUID.thingy_motion_service,
    filter: { namePrefix: "Thingy" },
  },
  {
    id: "csc",
    name: "Speed and cadence sensor (CSC)",
    service: UUID.csc_service,
    filter: { services: [UUID.csc_service] },
  },
  {
    id: "cp",
    name: "Cycling power meter",
    service: UUID.cp_service,
    filter: { services: [UUID.cp_service] },
  },
  {
    id: "ess",
    name: "Pressure sensor (Environmental Sensing)",
    service: UUID.ess_service,
    filter: { services: [UUID.ess_service] },
  },
  {
    id: "thingy_pressure",
    name: "Thingy:52 pressure",
    service: UUID.thingy_env_service,
    filter: { namePrefix: "Thingy" },
  },
];

/** Every service any source may use: all must be listed, or getPrimaryService throws later. */
export const ALL_SERVICES = [...new Set(BLE_SOURCES.map((s) => s.service))];

/** The requestDevice options for the chosen source ids (all of them when none is chosen). */
export function requestOptions(sourceIds) {
  const chosen = BLE_SOURCES.filter((s) => sourceIds.includes(s.id));
  const filters = [];
  const seen = new Set();
  for (const s of chosen.length ? chosen : BLE_SOURCES) {
    const key = JSON.stringify(s.filter);
    if (!seen.has(key)) (filters.push(s.filter), seen.add(key));
  }
  return { filters, optionalServices: ALL_SERVICES };
}

/** Why Web Bluetooth cannot be used here, or null when it can. */
export function bluetoothUnavailableReason() {
  if (!globalThis.isSecureContext) {
    return "Web Bluetooth needs a secure context: open this page over https:// or from http://localhost.";
  }
  if (!navigator.bluetooth || typeof navigator.bluetooth.requestDevice !== "function") {
    return "This browser has no Web Bluetooth (navigator.bluetooth is missing). Use Chrome or Edge on Android, ChromeOS, macOS or Windows (on Linux enable chrome://flags/#enable-experimental-web-platform-features); Firefox and Safari do not support it. Phone sensors still work.";
  }
  return null;
}

/** A user-facing sentence for an error from requestDevice / connect / discovery. */
export function explainBluetoothError(e) {
  const name = e?.name ?? "";
  const msg = e?.message ?? String(e);
  if (name === "NotFoundError") {
    if (/cancel/i.test(msg)) return "No device chosen (the chooser was cancelled).";
    return `No matching device was found or chosen (${msg}). Is it switched on, in range, and not connected to another app?`;
  }
  if (name === "NotAllowedError" || name === "SecurityError") {
    return `Bluetooth permission was denied (${msg}). Allow Bluetooth for this site in the browser's site settings and try again.`;
  }
  if (name === "NetworkError")
    return `The device could not be connected (${msg}). Move closer or switch it off and on.`;
  if (name === "NotSupportedError") return `The device refused an operation (${msg}).`;
  return `Bluetooth error: ${name ? `${name}: ` : ""}${msg}`;
}

const sleep = (ms) => new Promise((ok) => setTimeout(ok, ms));
/** A reconnect attempt (connect, discovery, reads, subscriptions) taking longer is abandoned. */
const CONNECT_TIMEOUT_MS = 10_000;
/**
 * A reconnect that finds fewer of the chosen services than the connection before it is retried
 * this many times (a peripheral or the browser may not have offered its GATT database again yet);
 * after that, the services that are there are taken, with a warning.
 */
const RECONNECT_FULL_ATTEMPTS = 3;

/**
 * One connected Bluetooth device. `onRecord(record)` receives every notification and read value;
 * `onState({state, detail})` the connection state ("connecting", "connected", "disconnected",
 * "reconnecting", "failed", "closed"); `onLog(text, level)` messages for the page.
 */
export class BleLink {
  constructor(
    device,
    { sources, thingyRateHz = 100, thingyConfigBytes, onRecord, onState, onLog },
  ) {
    this.device = device;
    this.sources = sources; // chosen source ids
    this.thingyRateHz = thingyRateHz;
    this.thingyConfigBytes = thingyConfigBytes; // (rateHz) => Uint8Array, from the wasm core
    this.onRecord = onRecord;
    this.onState = onState ?? (() => {});
    this.onLog = onLog ?? (() => {});
    this.closed = false;
    this.subscribed = []; // characteristics with a listener
    this.services = []; // source ids found on the device
    this.connections = 0;
    this.disconnects = [];
    this.reconnecting = false;
    this.listener = (event) => this.notification(event);
    this.onDisconnected = () => this.disconnected();
    device.addEventListener("gattserverdisconnected", this.onDisconnected);
  }

  get name() {
    return this.device.name || this.device.id || "device";
  }

  /** Asks the browser's chooser for a device; resolves to a BleLink (not yet connected). */
  static async request(sourceIds, options) {
    const device = await navigator.bluetooth.requestDevice(requestOptions(sourceIds));
    return new BleLink(device, { ...options, sources: sourceIds });
  }

  notification(event) {
    const ch = event.target;
    const dv = ch.value;
    // Copy: the DataView may point into a buffer the browser reuses.
    const bytes = new Uint8Array(dv.buffer.slice(dv.byteOffset, dv.byteOffset + dv.byteLength));
    const t = event.timeStamp > 0 ? event.timeStamp : performance.now();
    this.onRecord({ k: "ble", uuid: ch.uuid, t_ms: t, bytes });
  }

  async service(server, uuid) {
    try {
      return await server.getPrimaryService(uuid);
    } catch (e) {
      if (e?.name === "NotFoundError") return null;
      throw e;
    }
  }

  async subscribe(service, uuid) {
    const ch = await service.getCharacteristic(uuid);
    ch.addEventListener("characteristicvaluechanged", this.listener);
    await ch.startNotifications();
    this.subscribed.push(ch);
    return ch;
  }

  /**
   * Connects, discovers the chosen services, and subscribes. Throws when none is there, or when
   * one of `expected` (source ids, those of the connection before a reconnect) is missing.
   */
  async connect({ expected = [] } = {}) {
    this.onState({ state: "connecting" });
    const server = await this.device.gatt.connect();
    this.subscribed = [];
    this.services = [];
    const wanted = new Set(this.sources.length ? this.sources : BLE_SOURCES.map((s) => s.id));
    const missing = [];
    for (const src of BLE_SOURCES) {
      if (!wanted.has(src.id)) continue;
      const service = await this.service(server, src.service);
      if (!service) {
        missing.push(src.name);
        continue;
      }
      if (src.id === "imu") {
        // The format first: frames before it are rejected (format_not_read).
        const format = await service.getCharacteristic(UUID.imu_format);
        const dv = await format.readValue();
        const bytes = new Uint8Array(dv.buffer.slice(dv.byteOffset, dv.byteOffset + dv.byteLength));
        this.onRecord({ k: "ble", uuid: UUID.imu_format, t_ms: performance.now(), bytes });
        await this.subscribe(service, UUID.imu_frames);
      } else if (src.id === "thingy") {
        const config = await service.getCharacteristic(UUID.thingy_motion_config);
        const bytes = this.thingyConfigBytes(this.thingyRateHz);
        await (config.writeValueWithResponse
          ? config.writeValueWithResponse(bytes)
          : config.writeValue(bytes));
        await this.subscribe(service, UUID.thingy_raw);
      } else if (src.id === "csc") {
        await this.subscribe(service, UUID.csc_measurement);
      } else if (src.id === "cp") {
        await this.subscribe(service, UUID.cp_measurement);
      } else if (src.id === "ess") {
        const ch = await service.getCharacteristic(UUID.ess_pressure);
        if (ch.properties?.notify) {
          ch.addEventListener("characteristicvaluechanged", this.listener);
          await ch.startNotifications();
          this.subscribed.push(ch);
        } else {
          this.pollPressure(ch);
        }
      } else if (src.id === "thingy_pressure") {
        await this.subscribe(service, UUID.thingy_pressure);
      }
      this.services.push(src.id);
    }
    if (!this.services.length) {
      const text = `${this.name} has none of the chosen services (${missing.join("; ")}).`;
      this.device.gatt.disconnect();
      const err = new Error(text);
      err.name = "MissingServiceError";
      throw err;
    }
    const lost = expected.filter((id) => !this.services.includes(id));
    if (lost.length) {
      this.device.gatt.disconnect();
      const err = new Error(`${this.name} no longer offers ${lost.join(", ")}.`);
      err.name = "LostServiceError";
      throw err;
    }
    if (missing.length && this.sources.length)
      this.onLog(`${this.name} lacks: ${missing.join("; ")}.`, "warn");
    this.connections++;
    this.onState({ state: "connected", detail: this.services });
  }

  /** Pressure characteristics that only support reading: read once a second. */
  async pollPressure(ch) {
    const generation = this.connections;
    while (!this.closed && this.device.gatt.connected && this.connections <= generation + 1) {
      try {
        const dv = await ch.readValue();
        const bytes = new Uint8Array(dv.buffer.slice(dv.byteOffset, dv.byteOffset + dv.byteLength));
        this.onRecord({ k: "ble", uuid: UUID.ess_pressure, t_ms: performance.now(), bytes });
      } catch {
        return;
      }
      await sleep(1000);
    }
  }

  /** A drop the user did not ask for: keep trying with back-off (1, 2, 4 … 10 s). */
  async disconnected() {
    for (const ch of this.subscribed)
      ch.removeEventListener("characteristicvaluechanged", this.listener);
    this.subscribed = [];
    if (this.closed) {
      this.onState({ state: "closed" });
      return;
    }
    // One reconnect loop at a time: a failed or cancelled attempt fires this event again.
    if (this.reconnecting) return;
    this.reconnecting = true;
    try {
      await this.reconnect();
    } finally {
      this.reconnecting = false;
    }
  }

  async reconnect() {
    const since = performance.now();
    this.disconnects.push({ start_ms: since, end_ms: null });
    this.onState({ state: "disconnected" });
    const before = this.services.slice();
    let wait = 1000;
    for (let attempt = 1; !this.closed; attempt++) {
      this.onState({ state: "reconnecting", detail: attempt });
      try {
        // A GATT operation that never answers must not stall the loop.
        let timer;
        const timeout = new Promise((_, fail) => {
          timer = setTimeout(
            () => fail(new Error(`no answer within ${CONNECT_TIMEOUT_MS / 1000} s`)),
            CONNECT_TIMEOUT_MS,
          );
        });
        try {
          const expected = attempt <= RECONNECT_FULL_ATTEMPTS ? before : [];
          await Promise.race([this.connect({ expected }), timeout]);
        } catch (e) {
          if (this.device.gatt.connected) this.device.gatt.disconnect();
          throw e;
        } finally {
          clearTimeout(timer);
        }
        this.disconnects[this.disconnects.length - 1].end_ms = performance.now();
        this.onLog(
          `${this.name} reconnected after ${((performance.now() - since) / 1000).toFixed(1)} s.`,
          "info",
        );
        return;
      } catch (e) {
        this.onLog(
          `Reconnecting to ${this.name} (attempt ${attempt}) failed: ${e?.message ?? e}`,
          "warn",
        );
      }
      await sleep(wait);
      wait = Math.min(10_000, wait * 2);
    }
  }

  /** Stops notifications and disconnects; no reconnect. */
  async close() {
    this.closed = true;
    for (const ch of this.subscribed) {
      ch.removeEventListener("characteristicvaluechanged", this.listener);
      try {
        await ch.stopNotifications();
      } catch {
        /* already gone */
      }
    }
    this.subscribed = [];
    if (this.device.gatt.connected) this.device.gatt.disconnect();
    this.onState({ state: "closed" });
  }
}
