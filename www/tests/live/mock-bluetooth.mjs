// A page-level mock of navigator.bluetooth (installed with page.addInitScript before the page's
// scripts run). Web Bluetooth has no way to push a 100 Hz stream in a test — DevTools'
// BluetoothEmulation has no notification command — so this mock plays the role of the device:
// requestDevice → a device with GATT services and characteristics; notifications are dispatched
// as `characteristicvaluechanged` events whose `timeStamp` is the time the test gives, so a ride
// can be replayed faster than real time with its own clock.
//
// Control from the test: window.__mockBle
//   .requests            the options of every requestDevice call
//   .writes              [{uuid, bytes}] written characteristics
//   .reads               [uuid] read characteristics
//   .deny                "NotFoundError" | "NotAllowedError" to make requestDevice fail
//   .services            service UUIDs the device offers
//   .values[uuid]        value returned by readValue
//   .play(items, {t0_ms, perTick})   dispatch [{uuid, bytes, t_ms}] (t_ms relative to t0_ms)
//   .drop()              the device disconnects (gattserverdisconnected)
//   .failConnects        number of connect attempts that fail before one succeeds
export function installMockBluetooth({ name = "veloframe IMU", services = [], values = {} } = {}) {
  const notFound = (what) =>
    new DOMException(`No ${what} matching UUID found on device.`, "NotFoundError");
  const mock = {
    requests: [],
    writes: [],
    reads: [],
    deny: null,
    services,
    values,
    failConnects: 0,
    connects: 0,
    subscribed: new Set(),
    played: 0,
    chars: new Map(),
  };
  class MockCharacteristic extends EventTarget {
    constructor(service, uuid) {
      super();
      this.service = service;
      this.uuid = uuid;
      this.value = null;
      this.properties = { read: true, write: true, notify: true };
    }
    async readValue() {
      mock.reads.push(this.uuid);
      const v = mock.values[this.uuid];
      if (!v) throw new DOMException("GATT operation not permitted.", "NotSupportedError");
      this.value = new DataView(new Uint8Array(v).buffer);
      return this.value;
    }
    async writeValue(bytes) {
      mock.writes.push({
        uuid: this.uuid,
        bytes: [...new Uint8Array(bytes.buffer ?? bytes, bytes.byteOffset ?? 0, bytes.byteLength)],
      });
    }
    async writeValueWithResponse(bytes) {
      return this.writeValue(bytes);
    }
    async startNotifications() {
      mock.subscribed.add(this.uuid);
      return this;
    }
    async stopNotifications() {
      mock.subscribed.delete(this.uuid);
      return this;
    }
  }
  class MockService {
    constructor(uuid) {
      this.uuid = uuid;
      this.isPrimary = true;
    }
    async getCharacteristic(uuid) {
      const prefix = this.uuid.startsWith("0000") ? null : this.uuid.slice(8);
      // Characteristics of the same family as the service (same 128-bit base, or SIG ones).
      if (!mock.chars.has(uuid)) mock.chars.set(uuid, new MockCharacteristic(this, uuid));
      if (prefix && !uuid.endsWith(prefix)) throw notFound("Characteristic");
      return mock.chars.get(uuid);
    }
  }
  const device = new EventTarget();
  device.id = "mock-device-1";
  device.name = name;
  device.gatt = {
    connected: false,
    device,
    async connect() {
      mock.connects++;
      if (mock.failConnects > 0) {
        mock.failConnects--;
        throw new DOMException("Connection failed for unknown reason.", "NetworkError");
      }
      this.connected = true;
      return this;
    },
    disconnect() {
      if (!this.connected) return;
      this.connected = false;
      mock.subscribed.clear();
      device.dispatchEvent(new Event("gattserverdisconnected"));
    },
    async getPrimaryService(uuid) {
      if (!this.connected) throw new DOMException("GATT Server is disconnected.", "NetworkError");
      if (!mock.services.includes(uuid)) throw notFound("Services");
      return new MockService(uuid);
    },
  };
  mock.device = device;
  mock.emit = (uuid, bytes, tMs) => {
    const ch = mock.chars.get(uuid);
    if (!ch || !mock.subscribed.has(uuid) || !device.gatt.connected) return false;
    ch.value = new DataView(new Uint8Array(bytes).buffer);
    const event = new Event("characteristicvaluechanged");
    Object.defineProperty(event, "timeStamp", { value: tMs });
    ch.dispatchEvent(event);
    mock.played++;
    return true;
  };
  mock.play = async (
    items,
    { t0_ms = performance.now(), perTick = 200, realtime = false } = {},
  ) => {
    let i = 0;
    let delivered = 0;
    while (i < items.length) {
      const now = performance.now();
      const end = realtime
        ? items.findIndex((it, k) => k >= i && t0_ms + it.t_ms > now)
        : i + perTick;
      const stop = end < 0 ? items.length : Math.min(items.length, Math.max(end, i));
      for (; i < stop; i++)
        if (mock.emit(items[i].uuid, items[i].bytes, t0_ms + items[i].t_ms)) delivered++;
      await new Promise((ok) => setTimeout(ok, realtime ? 5 : 0));
    }
    return delivered;
  };
  mock.drop = () => device.gatt.disconnect();
  const bluetooth = {
    async requestDevice(options) {
      mock.requests.push(JSON.parse(JSON.stringify(options)));
      if (mock.deny === "NotFoundError")
        throw new DOMException("User cancelled the requestDevice() chooser.", "NotFoundError");
      if (mock.deny === "NotAllowedError")
        throw new DOMException("Permission denied.", "NotAllowedError");
      return device;
    },
    async getAvailability() {
      return true;
    },
  };
  Object.defineProperty(Navigator.prototype, "bluetooth", {
    get: () => bluetooth,
    configurable: true,
  });
  window.__mockBle = mock;
}

/** Makes navigator.bluetooth absent (as in Firefox or Safari). */
export function removeBluetooth() {
  Object.defineProperty(Navigator.prototype, "bluetooth", {
    get: () => undefined,
    configurable: true,
  });
}
