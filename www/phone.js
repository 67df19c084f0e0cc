// @ts-check
// The phone's own sensors for the live page: DeviceMotionEvent (accelerometer including gravity,
// rotation rate) and Geolocation speed. Records handed on:
//   {k: "motion", t_ms, acc: [x, y, z] m/s², rot: [alpha, beta, gamma] °/s, interval_ms}
//   {k: "geo", t_ms, speed_mps}
// Missing values (a phone without a gyroscope gives rotationRate null) travel as NaN; the wasm core
// counts them as rejected (`not_finite`).

/** Why the phone's motion sensors cannot be used here, or null. */
export function motionUnavailableReason() {
  if (typeof DeviceMotionEvent === "undefined")
    return "This browser has no DeviceMotionEvent (no motion sensors).";
  if (!globalThis.isSecureContext)
    return "Motion sensors need a secure context (https:// or http://localhost).";
  return null;
}

/**
 * Starts listening to `devicemotion`. Must be called from a user gesture (a click): iOS Safari
 * asks for permission through `DeviceMotionEvent.requestPermission()` and refuses outside one.
 * Resolves to a stop function; rejects with a readable Error when permission is refused.
 */
export async function startMotion(onRecord) {
  const reason = motionUnavailableReason();
  if (reason) throw new Error(reason);
  if (typeof DeviceMotionEvent.requestPermission === "function") {
    let answer;
    try {
      answer = await DeviceMotionEvent.requestPermission();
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
  const num = (v) => (typeof v === "number" && Number.isFinite(v) ? v : NaN);
  const handler = (e) => {
    const g = e.accelerationIncludingGravity;
    const r = e.rotationRate;
    onRecord({
      k: "motion",
      t_ms: e.timeStamp > 0 ? e.timeStamp : performance.now(),
      acc: [num(g?.x), num(g?.y), num(g?.z)],
      rot: [num(r?.alpha), num(r?.beta), num(r?.gamma)],
      interval_ms: num(e.interval),
    });
  };
  window.addEventListener("devicemotion", handler);
  return () => window.removeEventListener("devicemotion", handler);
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
