// Shared by the live page's browser tests: the server, browser and wasm loading of ../harness.mjs
// (re-exported here), plus a page with init scripts, live.html loading, the veloframe IMU profile
// frames built with the Rust encoder, and a synthetic ride with a known mounting.
import { before, after } from "node:test";
import { launch, wasm } from "../harness.mjs";
import { revolutionTimes as replayRevolutionTimes } from "../../replay.js";

export {
  WWW,
  ROOT,
  ARTIFACTS,
  CHROMIUM,
  ARGS,
  launch,
  wasm,
  geodesicDeg,
  rotationEntriesApart,
} from "../harness.mjs";

export const G = 9.80665;
export const CANONICAL_HEADER =
  "time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps,speed_mps,cadence_rpm,pressure_pa";

/**
 * Registers the calling test file's hooks: `before` its tests the server, browser (`env`, from
 * `launch()`) and wasm module (`vf`) are started, `after` them closed. Returns `{ env, vf }`,
 * filled in once `before` has run.
 */
export function sharedBrowserAndWasm() {
  const shared = { env: null, vf: null };
  before(async () => {
    shared.env = await launch();
    shared.vf = await wasm();
  });
  after(async () => {
    await shared.env?.close();
  });
  return shared;
}

/** A new context and page (console errors and page errors collected in `page.problems`). */
export async function newPage(
  browser,
  { init = [], viewport = { width: 1280, height: 1000 }, context } = {},
) {
  const ctx = context ?? (await browser.newContext({ viewport, acceptDownloads: true }));
  const page = await ctx.newPage();
  page.problems = [];
  page.on("pageerror", (e) => page.problems.push(`pageerror: ${e.message}`));
  page.on("console", (m) => {
    if (m.type() === "error") page.problems.push(`console: ${m.text()}`);
  });
  page.on("dialog", (d) => d.accept());
  for (const [fn, arg] of init) await page.addInitScript(fn, arg);
  return page;
}

/** Opens live.html and waits until its worker has loaded the wasm module. */
export async function openLive(page, url, query = "") {
  await page.goto(`${url}live.html${query}`);
  await page.waitForFunction(() => document.body.dataset.state === "ready", null, {
    timeout: 30_000,
  });
}

// ------------------------------------------------------------------ a synthetic ride
function rotZ(a) {
  const c = Math.cos(a),
    s = Math.sin(a);
  return [
    [c, -s, 0],
    [s, c, 0],
    [0, 0, 1],
  ];
}
function rotY(a) {
  const c = Math.cos(a),
    s = Math.sin(a);
  return [
    [c, 0, s],
    [0, 1, 0],
    [-s, 0, c],
  ];
}
function rotX(a) {
  const c = Math.cos(a),
    s = Math.sin(a);
  return [
    [1, 0, 0],
    [0, c, -s],
    [0, s, c],
  ];
}
function mul(a, b) {
  return a.map((r, i) => [0, 1, 2].map((j) => r[0] * b[0][j] + r[1] * b[1][j] + r[2] * b[2][j]));
}
function tmulv(m, v) {
  return [0, 1, 2].map((j) => m[0][j] * v[0] + m[1][j] * v[1] + m[2][j] * v[2]);
}
const DEG = Math.PI / 180;

/** Rotation sensor → bike for ZYX roll, pitch, yaw (degrees): R = Rz(yaw)·Ry(pitch)·Rx(roll). */
export function rotationFromRpyDeg([roll, pitch, yaw]) {
  return mul(rotZ(yaw * DEG), mul(rotY(pitch * DEG), rotX(roll * DEG)));
}

/**
 * A ride at `rateHz`: standstill, accelerations, cruising with pedalling sway, braking, turns. The
 * bike-frame specific force and rates are turned into the sensor frame with the mounting
 * `rpyDeg` (m_SF = Rᵀ·m_BF). Returns {times_s, accelerometer_mps2, gyroscope_dps, speed_mps, rotation}.
 */
export function syntheticRide({
  durationS = 60,
  rateHz = 100,
  rpyDeg = [8, -12, 35],
  seed = 1,
} = {}) {
  const R = rotationFromRpyDeg(rpyDeg);
  let state = seed >>> 0;
  const noise = () => {
    state = (Math.imul(state, 1664525) + 1013904223) >>> 0;
    return state / 2 ** 32 - 0.5;
  };
  const n = Math.round(durationS * rateHz);
  const dt = 1 / rateHz;
  const out = {
    times_s: [],
    accelerometer_mps2: [],
    gyroscope_dps: [],
    speed_mps: [],
    cadence_rpm: [],
    rotation: R,
    rpyDeg,
  };
  let v = 0;
  for (let i = 0; i < n; i++) {
    const t = i * dt;
    const phase = t % 30; // 30 s cycle: 4 s rest, 6 s accelerate, 14 s cruise, 4 s brake, 2 s rest
    let a = 0;
    if (phase >= 4 && phase < 10) a = 1.2;
    else if (phase >= 24 && phase < 28) a = -Math.min(1.8, v / dt);
    v = Math.max(0, v + a * dt);
    const cruising = v > 0.5;
    const cadence = cruising ? 75 : 0;
    const yawRate =
      cruising && phase > 14 && phase < 20 ? 10 * Math.sin(((phase - 14) / 6) * Math.PI) : 0; // °/s
    const sway = cruising ? 2.5 * Math.sin(2 * Math.PI * (cadence / 60) * t) : 0; // °/s roll rate
    const lateral = v * yawRate * DEG;
    const fBf = [a + 0.05 * noise(), lateral + 0.05 * noise(), G + 0.05 * noise()];
    const wBf = [sway + 0.1 * noise(), 0.1 * noise(), yawRate + 0.1 * noise()];
    out.times_s.push(t);
    out.accelerometer_mps2.push(tmulv(R, fBf));
    out.gyroscope_dps.push(tmulv(R, wBf));
    out.speed_mps.push(v);
    out.cadence_rpm.push(cadence);
  }
  return out;
}

/**
 * The revolution times behind a pulse channel's values, on the ride's own clock: the page's
 * replay's (www/replay.js) `revolutionTimes`, which counts from the first row.
 * @param {number[]} times
 * @param {number[]} values NaN = no value
 * @param {number} unitsPerRevolution wheel circumference (m) or 60 (cadence, rpm)
 */
export function revolutionTimes(times, values, unitsPerRevolution) {
  return replayRevolutionTimes(times, values, unitsPerRevolution).map((t) => t + times[0]);
}

/**
 * A ride from canonical ride CSV text (`pulses`: the speed and cadence cells as they are, NaN
 * where empty) (e.g. a simulated ride from the dashboard binding's
 * `Session.simulate(...).rideCsv()`): the sparse speed, cadence and pressure columns are held
 * between their updates, as the sensors' state would be.
 */
export function rideFromCsv(text) {
  const { rows } = parseCsv(text);
  const ride = {
    times_s: [],
    accelerometer_mps2: [],
    gyroscope_dps: [],
    speed_mps: [],
    cadence_rpm: [],
    pressure_pa: [],
    pulses: { speed_mps: [], cadence_rpm: [] },
  };
  let speed = 0;
  let cadence = 0;
  let pressure = NaN;
  for (const r of rows) {
    if (Number.isFinite(r[7])) speed = r[7];
    if (Number.isFinite(r[8])) cadence = r[8];
    if (Number.isFinite(r[9])) pressure = r[9];
    ride.times_s.push(r[0]);
    ride.accelerometer_mps2.push([r[1], r[2], r[3]]);
    ride.gyroscope_dps.push([r[4], r[5], r[6]]);
    ride.speed_mps.push(speed);
    ride.cadence_rpm.push(cadence);
    ride.pressure_pa.push(pressure);
    ride.pulses.speed_mps.push(r[7]);
    ride.pulses.cadence_rpm.push(r[8]);
  }
  return ride;
}

/**
 * The notification stream a veloframe IMU + CSC sensor would send for `ride`: frames built with
 * the Rust encoder (`LiveSession.encodeImuFrame`), `samplesPerFrame` per notification, CSC
 * measurements once a second: revolutions from the speed integrated over a `circumferenceM`
 * wheel, or, given `pulses` (a ride file's speed and cadence cells), one per non-empty value. Each item: {uuid, bytes: number[], t_ms} with t_ms relative to the
 * stream start (the receive time of the frame's last sample).
 */
export function notificationStream(
  vf,
  ride,
  {
    samplesPerFrame = 1,
    circumferenceM = 2.13,
    lsbPerG = 16384,
    lsbPerDps = 16.4,
    dropFrames = [],
    pulses = null,
  } = {},
) {
  const intervalUs = Math.round(1e6 / (1 / (ride.times_s[1] - ride.times_s[0])));
  const format = vf.LiveSession.encodeImuFormat(intervalUs, lsbPerG, lsbPerDps);
  const accScale = Math.fround(lsbPerG) / G;
  const gyroScale = Math.fround(lsbPerDps);
  const clamp = (x) => Math.max(-32768, Math.min(32767, Math.round(x)));
  const counts = ride.times_s.map((_, i) => [
    ...ride.accelerometer_mps2[i].map((x) => clamp(x * accScale)),
    ...ride.gyroscope_dps[i].map((x) => clamp(x * gyroScale)),
  ]);
  const items = [];
  const sent = []; // indexes of samples actually sent
  let frameIndex = 0;
  for (let i = 0; i < counts.length; i += samplesPerFrame, frameIndex++) {
    const chunk = counts.slice(i, i + samplesPerFrame);
    if (dropFrames.includes(frameIndex)) continue;
    const bytes = vf.LiveSession.encodeImuFrame(
      i % 65536,
      Math.round(ride.times_s[i] * 1e6) >>> 0,
      Int16Array.from(chunk.flat()),
    );
    items.push({
      uuid: "7e1a0002-3c5d-4f6b-9a2e-5b8c0d4f6a71",
      bytes: [...bytes],
      t_ms: ride.times_s[i + chunk.length - 1] * 1000,
    });
    for (let k = 0; k < chunk.length; k++) sent.push(i + k);
  }
  // CSC once a second: cumulative wheel and crank revolutions with their last event times.
  const csc = [];
  const pressure = [];
  let dist = 0;
  let revs = 0;
  let lastWheelEvent = 0;
  let crankRevs = 0;
  let crankPhase = 0;
  let lastCrankEvent = 0;
  const dt = ride.times_s[1] - ride.times_s[0];
  const wheelTimes = pulses ? revolutionTimes(ride.times_s, pulses.speed_mps, circumferenceM) : [];
  const crankTimes = pulses ? revolutionTimes(ride.times_s, pulses.cadence_rpm, 60) : [];
  for (let i = 0; i < ride.times_s.length; i++) {
    const t = ride.times_s[i];
    if (pulses) {
      // The ride file's own pulses: one speed (cadence) value per revolution, at its end, and the
      // revolution a CSC sensor counts before the first value after rest (see revolutionTimes).
      while (revs < wheelTimes.length && wheelTimes[revs] <= t) lastWheelEvent = wheelTimes[revs++];
      while (crankRevs < crankTimes.length && crankTimes[crankRevs] <= t)
        lastCrankEvent = crankTimes[crankRevs++];
    } else {
      dist += ride.speed_mps[i] * dt;
      while (dist >= (revs + 1) * circumferenceM) {
        revs++;
        lastWheelEvent = t;
      }
      crankPhase += (ride.cadence_rpm[i] / 60) * dt;
      while (crankPhase >= crankRevs + 1) {
        crankRevs++;
        lastCrankEvent = t;
      }
    }
    if (i > 0 && Math.round(t * 1000) % 1000 === 0) {
      const b = new Uint8Array(11);
      const dv = new DataView(b.buffer);
      dv.setUint8(0, 0x03);
      dv.setUint32(1, revs, true);
      dv.setUint16(5, ((Math.round(lastWheelEvent * 1024) % 65536) + 65536) % 65536, true);
      dv.setUint16(7, crankRevs % 65536, true);
      dv.setUint16(9, ((Math.round(lastCrankEvent * 1024) % 65536) + 65536) % 65536, true);
      csc.push({
        uuid: "00002a5b-0000-1000-8000-00805f9b34fb",
        bytes: [...b],
        t_ms: t * 1000 + 0.5,
        speed_mps: ride.speed_mps[i],
      });
      // Environmental Sensing pressure (u32, 0.1 Pa) at the same 1 Hz, when the ride has it.
      const p = ride.pressure_pa?.[i];
      if (Number.isFinite(p)) {
        const pb = new Uint8Array(4);
        new DataView(pb.buffer).setUint32(0, Math.round(p * 10), true);
        pressure.push({
          uuid: "00002a6d-0000-1000-8000-00805f9b34fb",
          bytes: [...pb],
          t_ms: t * 1000 + 0.7,
        });
      }
    }
  }
  const merged = [...items, ...csc, ...pressure].sort((a, b) => a.t_ms - b.t_ms);
  return {
    format: [...format],
    items: merged,
    frames: items.length,
    csc,
    pressure,
    counts,
    sent,
    accScale: G / Math.fround(lsbPerG),
    gyroScale: 1 / Math.fround(lsbPerDps),
  };
}

/** Parses canonical CSV text into {header, rows: number[][] (NaN for empty cells)}. */
export function parseCsv(text) {
  const lines = text.trim().split("\n");
  return {
    header: lines[0],
    rows: lines.slice(1).map((l) => l.split(",").map((c) => (c === "" ? NaN : Number(c)))),
  };
}
