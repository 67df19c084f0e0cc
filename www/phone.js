// @ts-check
// The phone's own sensors for the live page: motion (accelerometer including gravity, rotation
// rate) through the Generic Sensor API (`Accelerometer` + `Gyroscope`, at a chosen frequency) where
// the browser has it and allows it, else through `devicemotion`; and Geolocation speed. Records
// handed on:
//   {k: "motion", api, t_ms, acc: [x, y, z] m/s², rot: [x, y, z] °/s, interval_ms}
//   {k: "geo", t_ms, speed_mps}
// `api` is "generic-sensor" or "devicemotion" (records without it are devicemotion). Both give the
// same units and frame (docs/live.md, "Phone axes"): device x right, y up the screen, z out of the
// screen; `acc` is specific force (a phone face-up at rest reads about +9.8 on z); `rot` is the
// rate about x, y, z in °/s (devicemotion's rotationRate alpha, beta, gamma; the Gyroscope's x, y,
// z in rad/s × 180/π). Missing values (a phone without a gyroscope gives rotationRate null) travel
// as NaN; the wasm core counts them as rejected (`not_finite`).

/** The Generic Sensor frequency asked for, Hz (Chromium caps it at 60). */
export const MOTION_FREQUENCY_HZ = 100;
/** How long to wait for the Generic Sensor API's first readings before falling back, ms. */
const FIRST_READING_TIMEOUT_MS = 2000;
const DEG_PER_RAD = 180 / Math.PI;

/** Why the phone's motion sensors cannot be used here, or null. */
export function motionUnavailableReason() {
  if (typeof DeviceMotionEvent === "undefined")
    return "This browser has no DeviceMotionEvent (no motion sensors).";
  if (!globalThis.isSecureContext)
    return "Motion sensors need a secure context (https:// or http://localhost).";
  return null;
}

/**
 * Starts the phone's motion sensors. Must be called from a user gesture (a click): iOS Safari asks
 * for permission through `DeviceMotionEvent.requestPermission()` and refuses outside one, so that
 * is asked first, before any await. Then the Generic Sensor API is tried (`Accelerometer` and
 * `Gyroscope` at `frequencyHz`, device frame); when the browser has no such classes, refuses the
 * permission, throws, or reports an error before both have delivered a reading, `devicemotion` is
 * used instead. Resolves to `{stop, api, frequencyHz, note}` (`api` "generic-sensor" or
 * "devicemotion", `note` why the fallback was taken, or null); rejects with a readable Error when
 * the motion permission is refused.
 * @param {(record: object) => void} onRecord
 * @param {{frequencyHz?: number}} [options]
 */
export async function startMotion(onRecord, { frequencyHz = MOTION_FREQUENCY_HZ } = {}) {
  const reason = motionUnavailableReason();
  if (reason) throw new Error(reason);
  // @ts-ignore: requestPermission is Safari's (iOS 13+)
  const requestPermission = DeviceMotionEvent.requestPermission;
  if (typeof requestPermission === "function") {
    let answer;
    try {
      answer = await requestPermission.call(DeviceMotionEvent);
    } catch (e) {
      throw new Error(
        `Motion sensor permission could not be asked (${e?.message ?? e}); tap the button again.`,
      );
    }
    if (answer !== "granted")
      throw new Error(
        `Motion sensor permission was ${answer}: allow Motion & Orientation access for this site.`,
      );
  }
  let note = null;
  try {
    const stop = await startGenericSensors(onRecord, frequencyHz);
    return { stop, api: "generic-sensor", frequencyHz, note };
  } catch (e) {
    const why = e?.name && e.name !== "Error" ? `${e.name}: ${e.message}` : (e?.message ?? e);
    note = `Generic Sensor API not used (${why}); using devicemotion.`;
  }
  return { stop: startDeviceMotion(onRecord), api: "devicemotion", frequencyHz: null, note };
}

/** `devicemotion` events as motion records; returns the stop function. */
function startDeviceMotion(onRecord) {
  const num = (v) => (typeof v === "number" && Number.isFinite(v) ? v : NaN);
  const handler = (/** @type {DeviceMotionEvent} */ e) => {
    const g = e.accelerationIncludingGravity;
    const r = e.rotationRate;
    onRecord({
      k: "motion",
      api: "devicemotion",
      t_ms: e.timeStamp > 0 ? e.timeStamp : performance.now(),
      acc: [num(g?.x), num(g?.y), num(g?.z)],
      // rotationRate alpha, beta, gamma are the rates about device x, y, z (docs/live.md).
      rot: [num(r?.alpha), num(r?.beta), num(r?.gamma)],
      interval_ms: num(e.interval),
    });
  };
  window.addEventListener("devicemotion", handler);
  return () => window.removeEventListener("devicemotion", handler);
}

/**
 * `Accelerometer` (specific force, gravity included — not `LinearAccelerationSensor`) and
 * `Gyroscope` at `frequencyHz` in the device frame: one record per accelerometer reading, with the
 * latest gyroscope reading. Resolves to the stop function once both have delivered; rejects (both
 * stopped) when the classes are missing, the permission is denied, a constructor throws, a sensor
 * reports an error first, or nothing arrives within 2 s.
 * @returns {Promise<() => void>}
 */
async function startGenericSensors(onRecord, frequencyHz) {
  const g = /** @type {any} */ (globalThis);
  if (typeof g.Accelerometer !== "function" || typeof g.Gyroscope !== "function")
    throw new Error("this browser has no Accelerometer and Gyroscope");
  for (const name of ["accelerometer", "gyroscope"]) {
    let state = "prompt";
    try {
      state = (await navigator.permissions.query(/** @type {any} */ ({ name }))).state;
    } catch {
      // A browser that does not know the permission name: try the sensor anyway.
    }
    if (state === "denied") throw new Error(`the ${name} permission is denied`);
  }
  const options = { frequency: frequencyHz, referenceFrame: "device" };
  const acc = new g.Accelerometer(options);
  let gyro;
  try {
    gyro = new g.Gyroscope(options);
  } catch (e) {
    acc.stop?.();
    throw e;
  }
  const stop = () => {
    acc.stop();
    gyro.stop();
  };
  const num = (v) => (typeof v === "number" && Number.isFinite(v) ? v : NaN);
  let rot = null;
  let lastMs = NaN;
  let delivered = false;
  gyro.addEventListener("reading", () => {
    rot = [num(gyro.x) * DEG_PER_RAD, num(gyro.y) * DEG_PER_RAD, num(gyro.z) * DEG_PER_RAD];
  });
  acc.addEventListener("reading", () => {
    if (!rot) return; // the first row waits for a gyroscope reading
    delivered = true;
    const t = typeof acc.timestamp === "number" ? acc.timestamp : performance.now();
    onRecord({
      k: "motion",
      api: "generic-sensor",
      t_ms: t,
      acc: [num(acc.x), num(acc.y), num(acc.z)],
      rot,
      interval_ms: t - lastMs, // NaN for the first
    });
    lastMs = t;
  });
  await new Promise((resolve, reject) => {
    const fail = (/** @type {any} */ e) => {
      if (delivered) return; // later errors: the rows stop, the status shows it
      clearInterval(poll);
      clearTimeout(timer);
      stop();
      reject(e?.error ?? e); // a SensorErrorEvent carries the DOMException in `error`
    };
    const poll = setInterval(() => {
      if (!delivered) return;
      clearInterval(poll);
      clearTimeout(timer);
      resolve(undefined);
    }, 20);
    const timer = setTimeout(
      () => fail(new Error(`no readings within ${FIRST_READING_TIMEOUT_MS} ms`)),
      FIRST_READING_TIMEOUT_MS,
    );
    acc.addEventListener("error", fail);
    gyro.addEventListener("error", fail);
    try {
      acc.start();
      gyro.start();
    } catch (e) {
      fail(e);
    }
  });
  return stop;
}

/** Why Geolocation cannot be used here, or null. */
export function geolocationUnavailableReason() {
  if (!navigator.geolocation) return "This browser has no Geolocation.";
  if (!globalThis.isSecureContext)
    return "Geolocation needs a secure context (https:// or http://localhost).";
  return null;
}

/**
 * Watches the GNSS position for its speed (m/s). The time is the page clock at the callback, not
 * `position.timestamp` (epoch ms, another clock). `onError(text)` gets a readable message.
 */
export function startGeolocation(onRecord, onError) {
  const reason = geolocationUnavailableReason();
  if (reason) throw new Error(reason);
  const id = navigator.geolocation.watchPosition(
    (pos) => {
      const speed = pos.coords.speed;
      if (speed == null || !Number.isFinite(speed)) return; // no speed fix yet
      onRecord({ k: "geo", t_ms: performance.now(), speed_mps: speed });
    },
    (err) => {
      const why =
        err.code === 1
          ? "permission was denied"
          : err.code === 2
            ? "the position is unavailable"
            : "it timed out";
      onError?.(`Geolocation: ${why} (${err.message}).`);
    },
    { enableHighAccuracy: true, maximumAge: 0, timeout: 30_000 },
  );
  return () => navigator.geolocation.clearWatch(id);
}
