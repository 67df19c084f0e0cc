// @ts-check
// The live page's wiring: sources (Bluetooth links, phone sensors) → records on one ride clock →
// IndexedDB recorder and the worker (wasm LiveSession) → columns in fixed sliding windows → plots
// redrawn at most once per animation frame. Nothing is decoded or estimated here.
import uPlot from "./vendor/uplot/uPlot.esm.js";
import { BLE_SOURCES, BleLink, bluetoothUnavailableReason, explainBluetoothError } from "./ble.js";
import { startMotion, startGeolocation, motionUnavailableReason } from "./phone.js";
import { Recorder } from "./recorder.js";
import { COLORS, RIDE_CHANNELS, fmtTime } from "./common.js";
import { ScreenAwake } from "./wake-lock.js";
import { renderReasons, renderBound } from "./reasons.js";
import { WorkerRequests } from "./worker-requests.js";

const $ = (id) => document.getElementById(id);
const COLUMN_NAMES = ["time_s", ...RIDE_CHANNELS];
/** Rows kept for the plots: the longest window at 250 Hz. */
const CAPACITY = 120 * 250 * 2;
const SEND_INTERVAL_MS = 50;
const SAVE_INTERVAL_MS = 1000;
/** No record for this long (wall time) settles the rows held for late wheel speeds. */
const IDLE_FLUSH_MS = 2000;
/** Records per message when a replay runs as fast as possible. */
const REPLAY_CHUNK = 5000;
const STATUS_WORDS = {
  uncalibrated: "Not calibrated yet: keep riding (brake, accelerate, ride straight).",
  orientation_found: "Mounting found; the accelerometer biases are not known yet.",
  calibrated: "Calibrated: mounting and biases found.",
  not_calibratable: "This ride cannot calibrate the sensor.",
};

const state = {
  worker: null,
  ready: false,
  kinds: [],
  thingyConfig: {},
  recorder: null,
  recording: false, // a recording is open (started or resumed)
  epochMs: null, // ride time 0, epoch ms
  zeroMs: null, // ride time 0 on the page clock (performance.now()), ms
  outbox: [], // records not yet sent to the worker
  links: [],
  phoneStops: [],
  motionApi: null, // "generic-sensor" or "devicemotion" once the phone's motion sensors run
  status: null,
  estimate: null,
  samples: 0,
  updates: 0,
  redraws: 0,
  dirty: false,
  history: { t: [], rpy: [[], [], []] },
  disconnects: [], // {start_s, end_s, device}
  stored: null, // meta of a recording found on open
  windowS: 30,
  requests: new WorkerRequests(), // requests to the worker awaiting their reply
  pushErrors: 0,
  lastErrors: [],
  lastRecordMs: 0, // wall time of the latest source record
  flushSent: true, // a flush record followed the latest source record
  replaying: false,
  wakeLocked: false,
  wakeLockRequests: 0,
  swVersion: null,
};
window.veloframeLive = state; // read by the browser tests

// -------------------------------------------------------------------- columns (sliding window)
const cols = COLUMN_NAMES.map(() => new Float64Array(CAPACITY));
let len = 0;

function appendColumns(columns) {
  const n = columns[0].length;
  if (!n) return;
  if (len + n > CAPACITY) {
    // Keep the newest half (or less, so the new rows fit).
    const keep = Math.max(0, Math.min(len, Math.floor(CAPACITY / 2) - n));
    for (const c of cols) c.copyWithin(0, len - keep, len);
    len = keep;
  }
  const start = Math.max(0, n - CAPACITY);
  for (let i = 0; i < cols.length; i++) cols[i].set(columns[i].subarray(start), len);
  len += n - start;
}

function windowStart() {
  if (!len) return 0;
  const t1 = cols[0][len - 1];
  const t0 = t1 - state.windowS;
  // Binary search for the first time ≥ t0.
  let lo = 0;
  let hi = len;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (cols[0][mid] < t0) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

// -------------------------------------------------------------------- ride clock and records
/** Seconds since ride time 0 of an event stamped `tMs` on the page clock. The difference is taken
 * on the page clock: adding the epoch (~1.7e12 ms, where a double's step is 0.24 µs) first would
 * round every time to that step. */
function rideTime(tMs) {
  return (tMs - state.zeroMs) / 1000;
}

/** Ride time 0 at `epochMs`, or now. */
function setRideEpoch(epochMs = null) {
  state.zeroMs = epochMs == null ? performance.now() : epochMs - performance.timeOrigin;
  state.epochMs = epochMs ?? performance.timeOrigin + state.zeroMs;
}

async function ensureRecording() {
  if (state.recording) return;
  if (state.stored) await resumeStored(); // never overwrite a stored recording silently
  if (state.recording) return;
  setRideEpoch();
  applyWheelCircumference(); // before any record can reach the worker
  state.recording = true;
  await state.recorder
    ?.begin(state.epochMs)
    .catch((e) => showError(`The recording cannot be saved: ${e.message}`));
  if (state.recorder?.meta)
    state.recorder.meta.wheel_circumference_m = Number($("wheel-circumference").value);
  enableRecordingButtons();
}

function onRecord(rec) {
  if (!state.recording) return;
  const t_s = rideTime(rec.t_ms);
  const { t_ms, ...rest } = rec;
  addRecord({ ...rest, t_s });
}

/** A record on the ride clock: to the worker (next batch) and the recording. */
function addRecord(stored) {
  state.outbox.push(stored);
  state.recorder?.append(stored);
  if (stored.k !== "flush") {
    state.lastRecordMs = performance.now();
    state.flushSent = false;
  }
}

/** When the sources went quiet, settle the rows held for late speeds (recorded, so a resumed
 * recording replays the same rows). */
function idleFlush() {
  if (!state.recording || state.flushSent || state.replaying) return;
  if (performance.now() - state.lastRecordMs < IDLE_FLUSH_MS) return;
  if (!state.status?.samples_held) return;
  state.flushSent = true;
  addRecord({ k: "flush", t_s: rideTime(performance.now()) });
}

function note(text, level = "info") {
  const li = document.createElement("li");
  const t = state.epochMs == null ? null : rideTime(performance.now());
  li.textContent = `${t == null ? "" : `${fmtTime(t)} `}${text}`;
  li.className = level;
  $("log").prepend(li);
  if (t != null) state.recorder?.note(t, text);
}

function flushOutbox() {
  if (!state.ready || !state.outbox.length) return;
  const records = state.outbox;
  state.outbox = [];
  state.worker.postMessage({ type: "batch", records });
}

// -------------------------------------------------------------------- worker
function startWorker() {
  state.worker = new Worker(new URL("./live-worker.js", import.meta.url), { type: "module" });
  state.worker.onmessage = ({ data }) => onWorkerMessage(data);
  state.worker.onerror = (e) => {
    const error = new Error(`The live worker stopped: ${e.message ?? "unknown error"}`);
    showError(error.message);
    // Nothing will answer the requests in flight: fail them rather than wait forever.
    state.requests.failAll(error);
  };
}

function onWorkerMessage(msg) {
  switch (msg.type) {
    case "ready":
      state.ready = true;
      state.kinds = msg.kinds;
      state.thingyConfig = msg.thingyConfig;
      $("version").textContent = `v${msg.version}`;
      state.defaultSettings = msg.settings;
      state.version = msg.version;
      setStatus("Ready: choose sources and connect.");
      document.body.dataset.state = "ready";
      flushOutbox();
      break;
    case "update":
      appendColumns(msg.columns);
      state.status = msg.status;
      state.samples = msg.samples;
      state.pushErrors = msg.errors;
      state.lastErrors = msg.lastErrors;
      if (msg.estimate) {
        state.estimate = msg.estimate;
        const rpy = msg.estimate.roll_pitch_yaw_deg;
        // At most one history point per 0.5 s of ride time, so a long ride stays cheap to plot.
        const t = len ? cols[0][len - 1] : null;
        const lastT = state.history.t[state.history.t.length - 1];
        if (rpy && t != null && (lastT == null || t - lastT >= 0.5)) {
          state.history.t.push(t);
          for (let k = 0; k < 3; k++) state.history.rpy[k].push(rpy[k]);
        }
      }
      state.updates++;
      state.dirty = true;
      if (msg.replay) state.replayDone?.();
      break;
    default:
      // A reply to a request (csv, count, calibration, replay-file) settles it; an error reply
      // rejects it (a failed download must not wait forever) and is shown either way.
      if (msg.type === "error") showError(msg.message);
      state.requests.settle(msg);
      break;
  }
}

function requestCsv() {
  return ask({ type: "csv" });
}

/** Sends a request to the worker (after the pending records) and waits for its answer. */
function ask({ type, ...payload }, transfer = []) {
  flushOutbox();
  return state.requests.send(state.worker, type, payload, transfer);
}

// -------------------------------------------------------------------- UI helpers
function setStatus(text) {
  $("status").textContent = text;
}

function showError(text) {
  const el = $("error");
  el.hidden = !text;
  el.textContent = text ?? "";
}

function enableRecordingButtons() {
  $("download").disabled = !state.recording;
  $("discard").disabled = !state.recording;
  $("export-calibration").disabled = !state.recording;
}

// -------------------------------------------------------------------- wake lock
const awake = new ScreenAwake((on, problem) => {
  state.wakeLocked = on;
  document.body.dataset.awake = on ? "on" : "off";
  if (problem) note(problem, "warn");
});

/** Keeps the screen on while any source records; lets it sleep when none does. */
function updateWakeLock() {
  const active =
    state.replaying || state.phoneStops.length > 0 || state.links.some((l) => !l.closed);
  if (active && state.recording && !awake.wanted) {
    state.wakeLockRequests++;
    awake.request();
  } else if (!active && awake.wanted) awake.release();
}

function dl(name, value) {
  const dt = document.createElement("dt");
  dt.textContent = name;
  const dd = document.createElement("dd");
  dd.textContent = value;
  return [dt, dd];
}

let devicesShown = "";
function renderDevices() {
  // Rebuilt only when something changed, so a button is not replaced under the pointer.
  const signature = JSON.stringify([
    state.links.map((l) => [l.name, l.uiState, l.services, l.closed]),
    state.phoneStops.length,
  ]);
  if (signature === devicesShown) return;
  devicesShown = signature;
  const items = [];
  for (const l of state.links) {
    const li = document.createElement("li");
    li.dataset.state = l.uiState ?? "";
    li.textContent = `${l.name}: ${l.uiState ?? "?"}${l.services?.length ? ` (${l.services.join(", ")})` : ""} `;
    const b = document.createElement("button");
    b.type = "button";
    b.textContent = "Disconnect";
    b.disabled = l.closed;
    b.onclick = async () => {
      await l.close();
      l.closed = true;
      updateWakeLock();
      state.dirty = true;
    };
    li.append(b);
    items.push(li);
  }
  if (state.phoneStops.length) {
    const li = document.createElement("li");
    li.textContent = "Phone sensors: on";
    items.push(li);
  }
  $("devices").replaceChildren(...items);
}

function renderTables() {
  const s = state.status;
  if (!s) return;
  const rows = s.sources.map((src) => {
    const tr = document.createElement("tr");
    const rejected = Object.entries(src.rejected_reasons)
      .map(([k, v]) => `${k} ${v}`)
      .join(", ");
    const flags = Object.entries(src.flagged)
      .map(([k, v]) => `${k} ${v}`)
      .join(", ");
    const cells = [
      src.source,
      src.rate_hz == null ? "–" : `${src.rate_hz.toFixed(1)} Hz`,
      src.received,
      src.decoded,
      `${src.rejected}${rejected ? ` (${rejected})` : ""}`,
      flags || "–",
    ];
    for (const c of cells) {
      const td = document.createElement("td");
      td.textContent = String(c);
      tr.append(td);
    }
    tr.dataset.source = src.source;
    return tr;
  });
  $("rates").tBodies[0].replaceChildren(...rows);
  $("summary").replaceChildren(
    ...dl("rows recorded", String(state.samples)),
    ...dl("rows from", s.row_source ?? "–"),
    ...dl("row rate", s.imu_sample_rate_hz == null ? "–" : `${s.imu_sample_rate_hz.toFixed(1)} Hz`),
    ...dl("samples lost", String(s.lost_samples)),
    ...dl("gaps", String(s.gap_count)),
    ...dl("clock adjustments", String(s.clock_adjustments)),
    ...(s.last_power_w == null ? [] : dl("power", `${s.last_power_w} W`)),
  );
  const gaps = [
    ...s.gaps.map((g) => ({
      start_s: g.start_s,
      end_s: g.end_s,
      text: `${g.source}: ${g.reason}${g.missing_samples == null ? "" : `, ${g.missing_samples} samples missing`}`,
    })),
    ...state.disconnects.map((d) => ({
      start_s: d.start_s,
      end_s: d.end_s,
      text: `${d.device} disconnected${d.end_s == null ? " (reconnecting…)" : ""}`,
    })),
  ].sort((a, b) => a.start_s - b.start_s);
  $("gaps").replaceChildren(
    ...gaps.map((g) => {
      const li = document.createElement("li");
      li.textContent = `${fmtTime(g.start_s)}–${fmtTime(g.end_s)} ${g.text}`;
      return li;
    }),
  );
  if (!gaps.length)
    $("gaps").replaceChildren(Object.assign(document.createElement("li"), { textContent: "none" }));
}

function renderEstimate() {
  const el = $("estimate-status");
  const e = state.estimate;
  if (!e) return;
  el.textContent = STATUS_WORDS[e.status] ?? e.status;
  el.className = `status-text ${e.status}`;
  el.dataset.status = e.status;
  document.body.dataset.status = e.status;
  renderReasons($("estimate-reasons"), e);
  renderBound($("estimate-bound"), e);
  const facts = [];
  if (e.roll_pitch_yaw_deg)
    facts.push(
      ...dl("roll, pitch, yaw", e.roll_pitch_yaw_deg.map((v) => `${v.toFixed(1)}°`).join(", ")),
    );
  if (e.orientation_uncertainty_deg != null)
    facts.push(...dl("uncertainty", `±${e.orientation_uncertainty_deg.toFixed(1)}°`));
  if (e.acc_bias_sf_mps2) {
    const known = e.acc_bias_known ?? [true, true, true];
    facts.push(
      ...dl(
        "accelerometer bias x, y, z",
        e.acc_bias_sf_mps2
          .map((v, k) => (known[k] ? `${((v / 9.80665) * 1000).toFixed(0)} mg` : "not yet known"))
          .join(", "),
      ),
    );
  }
  if (e.time_to_orientation_s != null)
    facts.push(...dl("mounting found after", fmtTime(e.time_to_orientation_s)));
  if (e.events)
    facts.push(
      ...dl(
        "events",
        Object.entries(e.events)
          .map(([k, v]) => `${k} ${typeof v === "object" ? JSON.stringify(v) : v}`)
          .join(", "),
      ),
    );
  $("estimate-facts").replaceChildren(...facts);
}

// -------------------------------------------------------------------- plots
const PLOTS = [
  {
    id: "acc",
    title: "Accelerometer, sensor frame",
    unit: "m/s²",
    series: ["acc x", "acc y", "acc z"],
    cols: [1, 2, 3],
  },
  {
    id: "gyro",
    title: "Gyroscope, sensor frame",
    unit: "°/s",
    series: ["gyro x", "gyro y", "gyro z"],
    cols: [4, 5, 6],
  },
  {
    id: "speed",
    title: "Speed and cadence",
    unit: "km/h · rpm",
    series: ["speed km/h", "cadence rpm"],
    cols: [7, 8],
    sparse: true,
  },
  {
    id: "mounting",
    title: "Mounting estimate (roll, pitch, yaw)",
    unit: "°",
    series: ["roll", "pitch", "yaw"],
    history: true,
  },
];
const plots = new Map();

function gapBands() {
  const bands = (state.status?.gaps ?? []).map((g) => [g.start_s, g.end_s]);
  const now = len ? cols[0][len - 1] : 0;
  for (const d of state.disconnects) bands.push([d.start_s, d.end_s ?? now]);
  return bands;
}

const gapPlugin = {
  hooks: {
    drawClear: [
      (u) => {
        const { ctx } = u;
        const { top, height, left, width } = u.bbox;
        ctx.save();
        ctx.fillStyle = "rgba(179,38,30,0.18)";
        for (const [a, b] of gapBands()) {
          const x0 = Math.max(left, u.valToPos(a, "x", true));
          const x1 = Math.min(left + width, u.valToPos(b, "x", true));
          if (x1 >= x0) ctx.fillRect(x0, top, Math.max(2, x1 - x0), height);
        }
        ctx.restore();
      },
    ],
  },
};

function buildPlots() {
  const root = $("live-plots");
  for (const p of PLOTS) {
    const fig = document.createElement("figure");
    fig.className = "plot";
    fig.id = `live-plot-${p.id}`;
    const cap = document.createElement("figcaption");
    cap.textContent = `${p.title} (${p.unit})`;
    const holder = document.createElement("div");
    fig.append(cap, holder);
    root.append(fig);
    const series = [{ label: "time", value: (u, v) => fmtTime(v) }];
    p.series.forEach((label, i) =>
      series.push({
        label,
        stroke: p.id === "speed" ? ["#1f77b4", "#ff7f0e"][i] : COLORS[i],
        width: 1.2,
        spanGaps: !!p.sparse,
        ...(p.id === "speed" && i === 1 ? { scale: "rpm" } : {}),
      }),
    );
    const axes = [{ values: (u, vals) => vals.map(fmtTime) }, { size: 54 }];
    if (p.id === "speed") axes.push({ side: 1, scale: "rpm", size: 44, grid: { show: false } });
    const width = Math.max(280, Math.floor(holder.getBoundingClientRect().width) || 600);
    const u = new uPlot(
      {
        width,
        height: 170,
        scales: { x: { time: false } },
        series,
        axes,
        legend: { live: false },
        plugins: [gapPlugin],
        cursor: { drag: { x: false, y: false } },
      },
      [[], ...p.series.map(() => [])],
      holder,
    );
    u.root.setAttribute("role", "img");
    u.root.setAttribute("aria-label", p.title);
    plots.set(p.id, { u, spec: p, holder });
  }
  new ResizeObserver(() => {
    for (const { u, holder } of plots.values()) {
      const w = Math.max(280, Math.floor(holder.getBoundingClientRect().width));
      if (Math.abs(u.width - w) > 2) u.setSize({ width: w, height: u.height });
    }
  }).observe(root);
}

function sparse(i0, colIndexes, scale) {
  const t = [];
  const out = colIndexes.map(() => []);
  for (let i = i0; i < len; i++) {
    let any = false;
    for (const c of colIndexes) if (Number.isFinite(cols[c][i])) any = true;
    if (!any) continue;
    t.push(cols[0][i]);
    colIndexes.forEach((c, k) => {
      const v = cols[c][i];
      out[k].push(Number.isFinite(v) ? v * (k === 0 ? scale : 1) : null);
    });
  }
  return [t, ...out];
}

function redraw() {
  state.redraws++;
  const i0 = windowStart();
  const t1 = len ? cols[0][len - 1] : state.windowS;
  const x = { min: Math.max(t1 - state.windowS, len ? cols[0][0] : 0), max: t1 };
  if (x.max <= x.min) x.max = x.min + 1;
  for (const { u, spec } of plots.values()) {
    let data;
    if (spec.history) {
      const h = state.history;
      data = [h.t, ...h.rpy];
    } else if (spec.sparse) {
      data = sparse(i0, spec.cols, 3.6);
    } else {
      data = [cols[0].subarray(i0, len), ...spec.cols.map((c) => cols[c].subarray(i0, len))];
    }
    u.batch(() => {
      u.setData(data, false);
      u.setScale("x", x);
    });
  }
  renderTables();
  renderEstimate();
  renderDevices();
  const s = state.status;
  if (state.recording && s)
    setStatus(
      `Recording: ${state.samples} rows${s.row_source ? ` from ${s.row_source}` : ""}${s.imu_sample_rate_hz ? ` at ${s.imu_sample_rate_hz.toFixed(0)} Hz` : ""}.`,
    );
}

function frame() {
  if (state.dirty) {
    state.dirty = false;
    redraw();
  }
  requestAnimationFrame(frame);
}

// -------------------------------------------------------------------- sources
function chosenBleSources() {
  return [...document.querySelectorAll("#ble-source-list input:checked")].map((i) => i.value);
}

async function connectBluetooth() {
  showError(null);
  const reason = bluetoothUnavailableReason();
  if (reason) {
    showError(reason);
    return;
  }
  const sources = chosenBleSources();
  let link;
  try {
    link = await BleLink.request(sources, {
      thingyRateHz: Number($("thingy-rate").value),
      thingyConfigBytes: (hz) => state.thingyConfig[hz],
      onRecord,
      onLog: (text, level) => note(text, level),
    });
  } catch (e) {
    showError(explainBluetoothError(e));
    return;
  }
  await ensureRecording();
  link.onState = ({ state: s, detail }) => {
    link.uiState = s;
    if (s === "disconnected") {
      state.disconnects.push({
        device: link.name,
        start_s: rideTime(performance.now()),
        end_s: null,
      });
      note(`${link.name} disconnected; reconnecting.`, "warn");
    }
    if (s === "connected") {
      const open = state.disconnects.findLast((d) => d.device === link.name && d.end_s == null);
      if (open) open.end_s = rideTime(performance.now());
      note(`${link.name} connected: ${detail.join(", ")}.`);
    }
    state.dirty = true;
  };
  state.links.push(link);
  try {
    setStatus(`Connecting to ${link.name}…`);
    await link.connect();
    setStatus(`Connected to ${link.name}.`);
    updateWakeLock();
  } catch (e) {
    link.closed = true;
    link.uiState = "failed";
    showError(e.name === "MissingServiceError" ? e.message : explainBluetoothError(e));
  }
  state.dirty = true;
}

async function startPhone() {
  showError(null);
  const useMotion = $("use-motion").checked;
  const useGeo = $("use-geo").checked;
  if (!useMotion && !useGeo) {
    showError("Choose motion sensors, GNSS speed, or both.");
    return;
  }
  // requestPermission must run inside the click: ask before any await.
  const motion = useMotion ? startMotion(onRecord) : null;
  motion?.catch(() => {}); // handled below, after the recording is open
  await ensureRecording();
  const problems = [];
  const started = [];
  if (motion) {
    try {
      const m = await motion;
      state.phoneStops.push(m.stop);
      state.motionApi = m.api;
      if (m.note) note(m.note, "warn");
      started.push(
        m.api === "generic-sensor"
          ? `motion sensors (Generic Sensor API, ${m.frequencyHz} Hz asked; the rate delivered is in the table)`
          : "motion sensors (devicemotion)",
      );
    } catch (e) {
      problems.push(e.message);
    }
  }
  if (useGeo) {
    try {
      state.phoneStops.push(startGeolocation(onRecord, (text) => note(text, "warn")));
      started.push("GNSS speed");
    } catch (e) {
      problems.push(e.message);
    }
  }
  if (problems.length) showError(problems.join(" "));
  if (started.length) {
    updateWakeLock();
    $("phone-start").disabled = true;
    $("phone-stop").disabled = false;
    note(`Phone sensors started: ${started.join(", ")}.`);
  }
  state.dirty = true;
}

function stopPhone() {
  for (const stop of state.phoneStops) stop();
  state.phoneStops = [];
  $("phone-start").disabled = false;
  $("phone-stop").disabled = true;
  note("Phone sensors stopped.");
  updateWakeLock();
  state.dirty = true;
}

/** A new, empty session with the wheel circumference from the page (before any record). */
function applyWheelCircumference(circumferenceM = Number($("wheel-circumference").value)) {
  if (!state.defaultSettings || !(circumferenceM > 0)) return;
  const settings = structuredClone(state.defaultSettings);
  settings.speed_cadence.wheel_circumference_m = circumferenceM;
  state.worker.postMessage({ type: "reset", settings });
  // Kept with the recording, so resuming it decodes the same speeds.
  if (state.recorder?.meta) state.recorder.meta.wheel_circumference_m = circumferenceM;
}

// -------------------------------------------------------------------- replay a ride file as live
async function replayFile() {
  const file = $("replay-file").files?.[0];
  if (!file) {
    showError("Choose a ride file to replay first.");
    return;
  }
  showError(null);
  $("replay-start").disabled = true;
  state.replaying = true;
  try {
    setStatus(`Reading ${file.name}…`);
    const bytes = await file.arrayBuffer();
    const got = await ask({ type: "replay-file", name: file.name, bytes }, [bytes]);
    if (got.error) throw new Error(`${file.name}: ${got.error}`);
    if (state.recording && state.samples > 0) {
      if (!confirm("Replaying starts a new recording: discard the current one?")) return;
      await discard({ ask: false });
    }
    await ensureRecording();
    // The file's own wheel circumference (from its speeds), so its speeds come back as they are.
    $("wheel-circumference").value = got.circumference_m.toFixed(3);
    applyWheelCircumference(got.circumference_m);
    note(
      `Replaying ${file.name}: ${got.records.length} notifications, ${fmtTime(got.duration_s)}, wheel ${got.circumference_m.toFixed(3)} m.`,
    );
    updateWakeLock();
    await playRecords(got.records, $("replay-speed").value);
    addRecord({ k: "flush", t_s: got.records[got.records.length - 1]?.t_s ?? 0 });
    state.flushSent = true;
    await requestCsv(); // the worker has taken every record (and the flush)
    note(`Replay of ${file.name} ended.`);
    setStatus(`Replay ended: ${state.samples} rows.`);
  } catch (e) {
    showError(e.message);
  } finally {
    state.replaying = false;
    $("replay-start").disabled = false;
    updateWakeLock();
    state.dirty = true;
  }
}

/** Feeds records (file times from 0) at `speed` × real time ("max": as fast as possible). */
async function playRecords(records, speed) {
  const t0 = rideTime(performance.now());
  if (speed === "max") {
    for (let i = 0; i < records.length; i += REPLAY_CHUNK) {
      for (const r of records.slice(i, i + REPLAY_CHUNK)) addRecord({ ...r, t_s: r.t_s + t0 });
      await requestCsvCount();
    }
    return;
  }
  const factor = Number(speed);
  const wall0 = performance.now();
  let i = 0;
  while (i < records.length) {
    const due = ((performance.now() - wall0) / 1000) * factor;
    while (i < records.length && records[i].t_s <= due)
      addRecord({ ...records[i], t_s: records[i++].t_s + t0 });
    await new Promise((ok) => setTimeout(ok, SEND_INTERVAL_MS));
  }
}

/** Waits until the worker has taken the records sent so far (back-pressure for "max"). */
function requestCsvCount() {
  return ask({ type: "count" });
}

// -------------------------------------------------------------------- calibration export
async function exportCalibration() {
  let got;
  try {
    got = await ask({ type: "calibration", name: `veloframe-live-${startedStamp()}` });
  } catch (e) {
    showError(`The calibration could not be exported: ${e.message}`);
    return;
  }
  if (got.error) {
    showError(`No calibration yet: ${got.error}`);
    return;
  }
  showError(null);
  save(
    new Blob([got.text], { type: "application/json" }),
    `veloframe-live-${startedStamp()}.calibration.json`,
  );
  note("Exported the calibration (veloframe.calibration/1).");
}

function startedStamp() {
  return new Date(state.epochMs ?? Date.now()).toISOString().replace(/[:]/g, "-").slice(0, 19);
}

function save(blob, name) {
  const a = document.createElement("a");
  a.download = name;
  a.href = URL.createObjectURL(blob);
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10_000);
}

// -------------------------------------------------------------------- recording: resume, download, discard
async function replay(records) {
  if (!records.length) return;
  const done = new Promise((ok) => (state.replayDone = ok));
  const CHUNK = 20000;
  for (let i = 0; i < records.length; i += CHUNK) {
    const last = i + CHUNK >= records.length;
    state.worker.postMessage({ type: "batch", records: records.slice(i, i + CHUNK), replay: last });
  }
  await done;
  state.replayDone = null;
}

async function resumeStored() {
  const meta = state.stored;
  if (!meta) return;
  state.stored = null;
  $("resume").hidden = true;
  setStatus("Restoring the stored recording…");
  const records = await state.recorder.loadAll();
  setRideEpoch(meta.started_epoch_ms);
  state.recorder.resume(meta);
  state.recording = true;
  if (meta.wheel_circumference_m) applyWheelCircumference(meta.wheel_circumference_m);
  await replay(records);
  note(`Resumed the stored recording (${records.length} records).`);
  enableRecordingButtons();
  setStatus(`Resumed: ${state.samples} rows.`);
}

async function download() {
  let msg;
  try {
    msg = await requestCsv();
  } catch (e) {
    showError(`The ride CSV could not be made: ${e.message}`);
    return;
  }
  save(new Blob([msg.text], { type: "text/csv" }), `veloframe-live-${startedStamp()}.csv`);
  note(`Downloaded ${msg.samples} rows as ride CSV.`);
}

async function downloadStored() {
  // Replay into the worker without keeping it open as the current recording would also work;
  // resuming is the simplest honest path: the CSV comes from the same rows.
  await resumeStored();
  await download();
}

async function discard({ ask: asking = true } = {}) {
  if (
    asking &&
    !confirm("Discard the recording? The rows received so far will be deleted from this device.")
  )
    return;
  for (const l of state.links) await l.close();
  state.links = [];
  if (state.phoneStops.length) stopPhone();
  await state.recorder?.discard();
  state.stored = null;
  state.recording = false;
  state.epochMs = null;
  state.zeroMs = null;
  state.outbox = [];
  state.history = { t: [], rpy: [[], [], []] };
  state.disconnects = [];
  state.estimate = null;
  len = 0;
  $("resume").hidden = true;
  state.worker.postMessage({ type: "reset" });
  enableRecordingButtons();
  updateWakeLock();
  setStatus("Recording discarded.");
}

// -------------------------------------------------------------------- start
function buildSourceChoices() {
  const list = $("ble-source-list");
  for (const s of BLE_SOURCES) {
    const label = document.createElement("label");
    const input = document.createElement("input");
    input.type = "checkbox";
    input.value = s.id;
    input.checked = ["imu", "csc"].includes(s.id);
    label.append(input, ` ${s.name}`);
    list.append(label);
  }
}

async function main() {
  buildSourceChoices();
  buildPlots();
  const reason = bluetoothUnavailableReason();
  if (reason) {
    $("ble-unavailable").hidden = false;
    $("ble-unavailable").textContent = reason;
    $("connect").disabled = true;
  } else {
    navigator.bluetooth.getAvailability?.().then(
      (ok) => {
        if (!ok)
          note("The Bluetooth adapter is off or missing (getAvailability() is false).", "warn");
      },
      () => {},
    );
  }
  const motionReason = motionUnavailableReason();
  if (motionReason) note(motionReason, "warn");
  startWorker();
  try {
    state.recorder = await Recorder.open();
    const meta = await state.recorder.stored();
    if (meta) {
      state.stored = meta;
      $("resume").hidden = false;
      $("resume-text").textContent =
        `Started ${new Date(meta.started_epoch_ms).toLocaleString()}, last saved ${new Date(meta.updated_epoch_ms).toLocaleString()}: ${meta.records} records. Resume it (new data are added to it), download it, or discard it.`;
    }
  } catch (e) {
    note(e.message, "warn");
  }
  $("connect").onclick = connectBluetooth;
  $("phone-start").onclick = startPhone;
  $("phone-stop").onclick = stopPhone;
  $("download").onclick = download;
  $("discard").onclick = () => discard();
  $("export-calibration").onclick = exportCalibration;
  $("replay-start").onclick = replayFile;
  $("resume-continue").onclick = resumeStored;
  $("resume-download").onclick = downloadStored;
  $("resume-discard").onclick = discard;
  $("window").onchange = () => {
    state.windowS = Number($("window").value);
    state.dirty = true;
  };
  setInterval(() => {
    idleFlush();
    flushOutbox();
  }, SEND_INTERVAL_MS);
  registerServiceWorker();
  setInterval(
    () => state.recorder?.flush().catch((e) => showError(`Saving failed: ${e.message}`)),
    SAVE_INTERVAL_MS,
  );
  const save = () => {
    flushOutbox();
    state.recorder?.flush().catch(() => {});
  };
  addEventListener("pagehide", save);
  document.addEventListener(
    "visibilitychange",
    () => document.visibilityState === "hidden" && save(),
  );
  requestAnimationFrame(frame);
  renderDevices();
}

// -------------------------------------------------------------------- offline (service worker)
/** Installs the service worker (sw.js, its cache named by the wasm build's version). A new
 * version installs in the background and takes over on the next start, never mid-ride. */
function registerServiceWorker() {
  if (!("serviceWorker" in navigator)) return;
  const waitForVersion = () =>
    state.version
      ? navigator.serviceWorker.register(`sw.js?v=${encodeURIComponent(state.version)}`).then(
          (reg) => {
            state.swVersion = state.version;
            if (reg.waiting)
              note("An update is ready: it takes effect the next time the page starts.");
          },
          (e) => note(`Offline use is not available: ${e.message}`, "warn"),
        )
      : setTimeout(waitForVersion, 200);
  waitForVersion();
}

main().catch((e) => showError(`The live page failed to start: ${e.message}`));
