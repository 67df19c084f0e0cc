// @ts-check
// A ride file replayed as live: its rows become the notifications the sensors would have sent —
// veloframe IMU profile frames (5 samples per frame, ±8 g, ±2000 °/s, encoded by the Rust
// encoder), CSC measurements once a second whose revolutions are the file's speed and cadence
// pulses (a one-pulse-per-revolution file holds one value per revolution, at its end), and
// Environmental Sensing pressure once a second — so the replay goes through exactly the live path
// (assembler, worker, estimator, recording). Records: {k: "ble", uuid, t_s, bytes} (t_s: the
// file's time).

export const IMU_FORMAT_UUID = "7e1a0003-3c5d-4f6b-9a2e-5b8c0d4f6a71";
export const IMU_FRAMES_UUID = "7e1a0002-3c5d-4f6b-9a2e-5b8c0d4f6a71";
export const CSC_UUID = "00002a5b-0000-1000-8000-00805f9b34fb";
export const PRESSURE_UUID = "00002a6d-0000-1000-8000-00805f9b34fb";
const G = 9.80665;
const LSB_PER_G = 4096;
const LSB_PER_DPS = 16.4;
const SAMPLES_PER_FRAME = 5;

/**
 * The wheel circumference behind a file's speeds: the median of speed × time since the previous
 * pulse over consecutive moving pulses (2.13 m when the file has too few).
 * @param {Float64Array} time
 * @param {Float64Array} speed
 */
export function circumferenceM(time, speed) {
  const c = [];
  let last = -1;
  for (let i = 0; i < time.length; i++) {
    if (!Number.isFinite(speed[i])) continue;
    if (last >= 0 && speed[i] > 0 && speed[last] > 0) c.push(speed[i] * (time[i] - time[last]));
    last = i;
  }
  if (c.length < 5) return 2.13;
  c.sort((a, b) => a - b);
  return c[c.length >> 1];
}

/**
 * @param {{LiveSession: any}} vf the wasm module
 * @param {Float64Array} time ride time, s
 * @param {Record<string, Float64Array>} col the canonical columns (NaN = no value)
 * @returns {{records: object[], circumference_m: number, duration_s: number}}
 */
export function replayRecords(vf, time, col) {
  const n = time.length;
  if (n < 2) throw new Error("the ride file has fewer than 2 rows");
  const t0 = time[0];
  const intervalUs = Math.max(1, Math.min(65535, Math.round(((time[n - 1] - t0) / (n - 1)) * 1e6)));
  const format = vf.LiveSession.encodeImuFormat(intervalUs, LSB_PER_G, LSB_PER_DPS);
  const records = [{ k: "ble", uuid: IMU_FORMAT_UUID, t_s: 0, bytes: [...format] }];
  const accScale = Math.fround(LSB_PER_G) / G;
  const gyroScale = Math.fround(LSB_PER_DPS);
  const clamp = (/** @type {number} */ x) => Math.max(-32768, Math.min(32767, Math.round(x)));
  const imu = ["acc_x_mps2", "acc_y_mps2", "acc_z_mps2", "gyro_x_dps", "gyro_y_dps", "gyro_z_dps"];
  const circumference = circumferenceM(time, col.speed_mps);
  const sensors = csc(time, col, circumference);
  let s = 0;
  for (let i = 0; i < n; i += SAMPLES_PER_FRAME) {
    const end = Math.min(n, i + SAMPLES_PER_FRAME);
    const counts = new Int16Array((end - i) * 6);
    for (let r = i; r < end; r++) {
      for (let k = 0; k < 6; k++)
        counts[(r - i) * 6 + k] = clamp(col[imu[k]][r] * (k < 3 ? accScale : gyroScale));
    }
    const stamp = Math.round((time[i] - t0) * 1e6) >>> 0;
    const bytes = vf.LiveSession.encodeImuFrame(i % 65536, stamp, counts);
    const t_s = time[end - 1] - t0;
    while (s < sensors.length && sensors[s].t_s <= t_s) records.push(sensors[s++]);
    records.push({ k: "ble", uuid: IMU_FRAMES_UUID, t_s, bytes: [...bytes] });
  }
  while (s < sensors.length) records.push(sensors[s++]);
  return {
    records,
    circumference_m: circumference,
    duration_s: time[n - 1] - t0,
  };
}

/**
 * The revolution times (s from `t0`) behind a pulse channel's values: one revolution per non-zero
 * value, ending at its row. After rest (the file's start, a 0) a pulse sensor's first pulse only
 * re-arms it and the file holds no value for it, but a CSC sensor counts that revolution too: it
 * ended one revolution (at the first value's rate) before the first value.
 * @param {Float64Array} time
 * @param {Float64Array} values speed (m/s) or cadence (rpm), NaN = no value
 * @param {number} unitsPerRevolution the wheel circumference (m), or 60 for cadence
 */
export function revolutionTimes(time, values, unitsPerRevolution) {
  const out = [];
  let moving = false;
  for (let i = 0; i < time.length; i++) {
    const v = values[i];
    if (!Number.isFinite(v)) continue;
    if (v > 0) {
      const t = time[i] - time[0];
      if (!moving) out.push(t - unitsPerRevolution / v);
      out.push(t);
    }
    moving = v > 0;
  }
  return out.sort((a, b) => a - b);
}

/**
 * CSC (wheel and crank) and pressure notifications once a second, carrying the file's pulses
 * (see revolutionTimes).
 * @param {Float64Array} time
 * @param {Record<string, Float64Array>} col
 * @param {number} circumference wheel circumference, m
 */
function csc(time, col, circumference) {
  const out = [];
  const t0 = time[0];
  const wheel = revolutionTimes(time, col.speed_mps, circumference);
  const crankTimes = revolutionTimes(time, col.cadence_rpm, 60);
  let revolutions = 0;
  let crank = 0;
  let pressure = NaN;
  let next = 1;
  const ticks = (/** @type {number} */ t) => ((Math.round(t * 1024) % 65536) + 65536) % 65536;
  for (let i = 0; i < time.length; i++) {
    const t = time[i] - t0;
    while (revolutions < wheel.length && wheel[revolutions] <= t) revolutions++;
    while (crank < crankTimes.length && crankTimes[crank] <= t) crank++;
    if (Number.isFinite(col.pressure_pa[i])) pressure = col.pressure_pa[i];
    if (t < next) continue;
    next += 1;
    const wheelEvent = revolutions > 0 ? wheel[revolutions - 1] : 0;
    const crankEvent = crank > 0 ? crankTimes[crank - 1] : 0;
    const b = new DataView(new ArrayBuffer(11));
    b.setUint8(0, 0x03);
    b.setUint32(1, revolutions >>> 0, true);
    b.setUint16(5, ticks(wheelEvent), true);
    b.setUint16(7, crank % 65536, true);
    b.setUint16(9, ticks(crankEvent), true);
    out.push({ k: "ble", uuid: CSC_UUID, t_s: t + 0.0005, bytes: [...new Uint8Array(b.buffer)] });
    if (Number.isFinite(pressure)) {
      const p = new DataView(new ArrayBuffer(4));
      p.setUint32(0, Math.round(pressure * 10), true);
      out.push({
        k: "ble",
        uuid: PRESSURE_UUID,
        t_s: t + 0.0007,
        bytes: [...new Uint8Array(p.buffer)],
      });
    }
  }
  return out;
}
