// @ts-check
// The page's wiring: the worker (which runs the wasm core), the file picker and drop zone, the
// result card, the plots, the 3D view, the event table and the exports. No estimation or parsing
// happens here: every number shown comes from the wasm core.
import { Plots } from "./plots.js";
import { AxesView } from "./view3d.js";
import { reportBlob } from "./report.js";
import { G_MPS2, fmtTime } from "./common.js";
import { WorkerRequests } from "./worker-requests.js";
import { groupRides, filesFromInput, filesFromDrop } from "./rides.js";
import { Batch } from "./batch.js";

/**
 * An element of index.html by id. Typed `any`: which kind of element each id is (input, select,
 * table, button) is fixed by the markup, not known to the type checker.
 * @param {string} id
 * @returns {any}
 */
const $ = (id) => document.getElementById(id);
const EXPORTS = ["export-json", "export-csv", "export-png", "export-ride"];
const DEMO = { scenario: "commute_hills", seed: 1, minutes: 15 };

const STATUS_WORDS = {
  uncalibrated: "Not calibrated yet: the ride has not shown enough to find the mounting.",
  orientation_found: "Mounting found, not yet fully calibrated.",
  calibrated: "Calibrated: mounting and biases found.",
  not_calibratable: "This ride cannot calibrate the sensor.",
};

const state = {
  worker: null,
  requests: new WorkerRequests(),
  result: null,
  busy: false,
  defaults: null,
  scenarios: [],
  version: "",
};
/** @type {any} */ (window).veloframe = state; // read by the browser tests

// ---------------------------------------------------------------- worker
function startWorker() {
  state.worker = new Worker(new URL("./worker.js", import.meta.url), { type: "module" });
  state.worker.onmessage = ({ data }) => onWorkerMessage(data);
  state.worker.onerror = (e) => {
    e.preventDefault?.();
    failAll(new Error(`the worker stopped: ${e.message ?? "unknown error"}`));
  };
}

function failAll(err) {
  state.requests.failAll(err);
}

function request(type, payload = {}, transfer = []) {
  return state.requests.send(state.worker, type, payload, transfer);
}

function onWorkerMessage(msg) {
  if (msg.type === "ready") {
    state.version = msg.version;
    state.scenarios = msg.scenarios;
    state.defaults = msg.settings;
    onReady();
    return;
  }
  if (msg.type === "progress") {
    showProgress(msg);
    return;
  }
  if (msg.type === "error" && msg.fatal && state.requests.pending.has(msg.id)) {
    // A trap in wasm: this worker's module may be broken; every request fails, a new one starts.
    state.worker.terminate();
    state.requests.settle(msg);
    failAll(new Error(msg.message));
    startWorker();
    state.result = null;
    return;
  }
  if (!state.requests.settle(msg) && msg.type === "error") showError(msg.message);
}

let readyOnce = false;
function onReady() {
  $("version").textContent = state.version ? `v${state.version}` : "";
  if (readyOnce) {
    warmUp(); // a restarted worker after Cancel: the next ride is likely on its way
    return;
  }
  readyOnce = true;
  const sel = $("scenario");
  sel.replaceChildren(...state.scenarios.map((n) => new Option(n.replaceAll("_", " "), n)));
  if (state.scenarios.includes(DEMO.scenario)) sel.value = DEMO.scenario;
  buildSettingsForm(state.defaults);
  const params = new URLSearchParams(location.search);
  if (params.get("demo") === "0") {
    setStatus("Ready. Choose a ride file, or simulate a demo ride.");
    document.body.dataset.state = "idle";
    warmUp();
  } else runDemo();
}

/** Without a demo ride, the worker runs its code once on a short ride while the page waits. */
function warmUp() {
  // Only an optimisation: a failure shows with the next ride. The reply is kept for the tests.
  request("warm-up").then(
    (reply) => (state.warmUp = reply),
    () => {},
  );
}

// ---------------------------------------------------------------- settings
function buildSettingsForm(defaults) {
  const form = $("settings");
  form.replaceChildren();
  const add = (path, value) => {
    if (value !== null && typeof value === "object" && !Array.isArray(value)) {
      for (const [k, v] of Object.entries(value)) add([...path, k], v);
      return;
    }
    const label = document.createElement("label");
    const input = document.createElement("input");
    input.name = path.join(".");
    input.dataset.kind = Array.isArray(value) ? "json" : typeof value;
    const choices = { method: ["robust", "paper"], mode: ["auto", "2d", "3d"] }[path.join(".")];
    if (choices) {
      const select = document.createElement("select");
      select.name = path.join(".");
      select.dataset.kind = "string";
      select.replaceChildren(...choices.map((c) => new Option(c, c, false, c === value)));
      label.append(document.createTextNode(path.join(".").replaceAll("_", " ")), select);
      form.append(label);
      return;
    }
    if (typeof value === "boolean") {
      input.type = "checkbox";
      input.checked = value;
    } else if (typeof value === "number") {
      input.type = "number";
      input.step = "any";
      input.value = String(value);
    } else {
      input.type = "text";
      input.value = Array.isArray(value) ? JSON.stringify(value) : String(value ?? "");
    }
    label.append(document.createTextNode(path.join(".").replaceAll("_", " ")), input);
    form.append(label);
  };
  add([], defaults ?? {});
  const reset = document.createElement("button");
  reset.type = "button";
  reset.textContent = "Defaults";
  reset.addEventListener("click", () => buildSettingsForm(state.defaults));
  form.append(reset);
}

function readSettings() {
  const out = structuredClone(state.defaults ?? {});
  /** @type {NodeListOf<HTMLInputElement>} */
  const inputs = $("settings").querySelectorAll("input, select");
  for (const input of inputs) {
    const path = input.name.split(".");
    let obj = out;
    for (const k of path.slice(0, -1)) obj = obj[k];
    const key = path.at(-1);
    const kind = input.dataset.kind;
    if (kind === "boolean") obj[key] = input.checked;
    else if (kind === "number") obj[key] = input.value === "" ? obj[key] : Number(input.value);
    else if (kind === "json") {
      try {
        obj[key] = JSON.parse(input.value);
      } catch {
        /* keep the default */
      }
    } else obj[key] = input.value;
  }
  return out;
}

// ---------------------------------------------------------------- status and progress
function setStatus(text) {
  $("status").textContent = text;
}

function showError(text) {
  const el = $("error");
  el.hidden = !text;
  el.textContent = text ?? "";
}

const PHASES = {
  simulating: "Simulating the demo ride",
  reading: "Reading the file",
  parsing: "Parsing the file",
  estimating: "Estimating the mounting",
};
function showProgress({ phase, done, total, unit }) {
  const bar = $("progress");
  if (total > 0) {
    bar.max = total;
    bar.value = done;
    const of =
      unit === "bytes" ? `${(total / 1e6).toFixed(1)} MB` : `${total.toLocaleString("en")} samples`;
    setStatus(`${PHASES[phase] ?? phase}: ${Math.round((100 * done) / total)} % of ${of}`);
  } else {
    bar.removeAttribute("value");
    setStatus(`${PHASES[phase] ?? phase}…`);
  }
}

function setBusy(busy) {
  state.busy = busy;
  document.body.dataset.state = busy ? "busy" : document.body.dataset.state;
  $("cancel").disabled = !busy;
  $("demo").disabled = busy;
  for (const id of EXPORTS) $(id).disabled = busy || !state.result;
}

// ---------------------------------------------------------------- loading
async function analyse(type, payload, transfer, label) {
  if (state.busy) cancel(false);
  showError("");
  setBusy(true);
  const started = performance.now();
  try {
    // The result card first (plots: false), then the plot columns, so the card shows sooner.
    const result = await request(
      type,
      { ...payload, settings: readSettings(), plots: false },
      transfer,
    );
    state.result = result;
    const t0 = state.dropT0 ?? started;
    renderCard(result);
    await nextFrames();
    // Time from the drop (or button) to the result card on screen.
    state.resultMs = performance.now() - t0;
    const renderStart = performance.now();
    await renderData(result);
    result.timings.render_ms = performance.now() - renderStart;
    // Time from the drop (or button) to every plot drawn on screen: after the next two frames.
    await nextFrames();
    state.drawnMs = performance.now() - t0;
    state.dropT0 = null;
    const ms = performance.now() - started;
    state.lastMs = ms;
    setStatus(
      `Analysed ${label}: ${result.info.samples.toLocaleString("en")} samples in ${(ms / 1000).toFixed(2)} s. ${STATUS_WORDS[result.estimate.status] ?? result.estimate.status}`,
    );
    document.body.dataset.state = "ready";
  } catch (e) {
    if (e.cancelled) return;
    showError(`Could not analyse ${label}: ${e.message}`);
    setStatus(
      state.result
        ? `The previous result (${state.result.info.source_name}) is still shown.`
        : "No result.",
    );
    document.body.dataset.state = "error";
  } finally {
    setBusy(false);
    $("progress").value = $("progress").max;
  }
}

function runDemo() {
  const scenario = $("scenario").value || state.scenarios[0];
  const seed = Math.max(0, Math.floor(Number($("seed").value) || 0));
  const minutes = Math.min(120, Math.max(1, Number($("minutes").value) || DEMO.minutes));
  return analyse(
    "demo",
    { scenario, seed, duration_s: minutes * 60 },
    [],
    `the simulated ride “${scenario}” (seed ${seed}, ${minutes} min)`,
  );
}

// ---------------------------------------------------------------- files and folders
/** Dropped or chosen files: one ride opens its full view, several fill the batch table. */
function loadDropped(rideFiles, t0 = performance.now()) {
  const rides = groupRides(rideFiles);
  if (rides.length === 1) return openRide(rides[0], t0);
  if (rides.length > 1) return batch.run(rides, t0);
}

/** One ride's full view; the worker reads the File objects itself (progress in bytes). */
function openRide(ride, t0 = performance.now()) {
  state.dropT0 = t0;
  const files = ride.files.map((f) => ({ name: f.path, bytes: f.file }));
  const names = ride.files.map((f) => f.path);
  const label =
    names.length === 1 ? `“${names[0]}”` : `${names.length} files (${names.join(", ")})`;
  return analyse("files", { files }, [], label);
}

const batch = new Batch({
  section: $("batch"),
  settings: () => readSettings(),
  download: (blob, name) => download(blob, name),
  onOpen: (ride) => {
    $("result").scrollIntoView({ block: "start" });
    openRide(ride);
  },
});
state.batch = batch;

function cancel(announce = true) {
  state.worker.terminate();
  const err = Object.assign(new Error("cancelled"), { cancelled: true });
  failAll(err);
  startWorker();
  setBusy(false);
  if (announce) {
    setStatus(
      state.result
        ? `Cancelled. The previous result (${state.result.info.source_name}) is still shown.`
        : "Cancelled.",
    );
    document.body.dataset.state = "cancelled";
  }
  state.result = null; // the new worker holds no ride: exports and zoom need a new analysis
  for (const id of EXPORTS) $(id).disabled = true;
}

// ---------------------------------------------------------------- rendering
const fmt = (v, digits = 2) => (v == null || !Number.isFinite(v) ? "–" : v.toFixed(digits));
const vec = (v, digits = 2, scale = 1) =>
  v ? `(${v.map((x) => fmt(x * scale, digits)).join(", ")})` : "–";

function summaryRows(r) {
  const e = r.estimate;
  const rows = [];
  rows.push([
    "Ride",
    `${r.info.source_name} · ${r.info.format} · ${fmtTime(r.info.duration_s)} · ${r.info.samples.toLocaleString("en")} samples`,
  ]);
  rows.push(["Mode / method", `${e.mode} · ${e.method}`]);
  rows.push([
    "Roll, pitch, yaw",
    e.roll_pitch_yaw_deg ? `${vec(e.roll_pitch_yaw_deg, 1)} °` : "not known yet",
  ]);
  if (e.mode === "2d")
    rows.push([
      "2D mounting angle",
      e.mounting_angle_2d_deg != null ? `${fmt(e.mounting_angle_2d_deg, 1)} °` : "not known yet",
    ]);
  rows.push([
    "Confidence",
    e.orientation_bound_95_deg != null
      ? `within ${fmt(e.orientation_bound_95_deg, 1)} ° (95 %; about bike x, y, z: ` +
        `${vec(e.orientation_bound_95_axes_deg ?? [NaN, NaN, NaN], 1)} °)`
      : e.orientation_uncertainty_deg != null
        ? `± ${fmt(e.orientation_uncertainty_deg, 1)} ° (orientation uncertainty)`
        : "–",
  ]);
  const known = Array.isArray(e.acc_bias_known)
    ? e.acc_bias_known
    : [e.acc_bias_known, e.acc_bias_known, e.acc_bias_known];
  rows.push([
    "Accelerometer bias",
    known.every(Boolean)
      ? `${vec(e.acc_bias_sf_mps2, 0, 1000 / G_MPS2)} mg (sensor x, y, z)`
      : known.some(Boolean)
        ? `${vec(e.acc_bias_sf_mps2, 0, 1000 / G_MPS2)} mg (sensor x, y, z); known so far along bike ${["x", "y", "z"].filter((_, k) => known[k]).join(", ")} only`
        : "not known yet",
  ]);
  rows.push(["Gyroscope bias", `${vec(e.gyro_bias_sf_dps, 2)} °/s (sensor x, y, z)`]);
  rows.push([
    "Orientation known after",
    e.time_to_orientation_s != null
      ? `${fmtTime(e.time_to_orientation_s)} min:s of riding`
      : "not yet",
  ]);
  rows.push([
    "Biases known after",
    e.time_to_bias_s != null ? `${fmtTime(e.time_to_bias_s)} min:s of riding` : "not yet",
  ]);
  const ev = e.events ?? {};
  rows.push([
    "Events",
    `braking ${ev.braking_accepted ?? 0} accepted / ${ev.braking_rejected ?? 0} rejected, sway windows ${ev.tip_steer_windows ?? 0}, constant speed ${ev.constant_speed_events ?? 0}, standstills ${ev.standstills ?? 0}`,
  ]);
  rows.push([
    "Samples used",
    `${(e.samples_seen ?? 0).toLocaleString("en")} (rejected ${(e.samples_rejected ?? 0).toLocaleString("en")})`,
  ]);
  const warnings = [...(r.info.warnings ?? []), ...(e.warnings ?? [])];
  if (warnings.length)
    rows.push([
      "Warnings",
      warnings
        .map((w) =>
          typeof w === "string" ? w : `${w.message}${w.count > 1 ? ` (×${w.count})` : ""}`,
        )
        .join("; "),
    ]);
  return rows;
}

/** After the next two animation frames: what was rendered is on screen. */
const nextFrames = () =>
  new Promise((ok) => requestAnimationFrame(() => requestAnimationFrame(ok)));

/** The result card, the truth and the 3D view: everything the estimate alone gives. */
function renderCard(r) {
  const e = r.estimate;
  const st = $("status-text");
  st.textContent = STATUS_WORDS[e.status] ?? e.status;
  st.className = `status-text ${e.status}`;
  st.dataset.status = e.status;
  $("reasons").replaceChildren(
    ...(e.reasons ?? []).map((t) =>
      Object.assign(document.createElement("li"), { textContent: t }),
    ),
  );
  const dl = $("facts");
  dl.replaceChildren();
  for (const [k, v] of summaryRows(r)) {
    dl.append(
      Object.assign(document.createElement("dt"), { textContent: k }),
      Object.assign(document.createElement("dd"), { textContent: v }),
    );
  }
  const table = $("matrix");
  table.hidden = !e.rotation_sf_to_bf;
  if (e.rotation_sf_to_bf) {
    table.tBodies[0].replaceChildren(
      ...e.rotation_sf_to_bf.map((row) => {
        const tr = document.createElement("tr");
        for (const v of row)
          tr.append(Object.assign(document.createElement("td"), { textContent: v.toFixed(4) }));
        return tr;
      }),
    );
  }
  const hb = $("handlebar");
  hb.hidden = e.turns_with_handlebar !== true;
  hb.textContent =
    "The sensor turns with the handlebar: the mounting holds for straight-ahead steering; in curves the sensor frame turns relative to the bike.";
  renderTruth(r);
  view.set(e.rotation_sf_to_bf ?? null, r.comparison?.truth_rotation_sf_to_bf ?? null);
}

/** The plots (their columns, events and history fetched from the worker now), the event table
 * and the spectrum. */
async function renderData(r) {
  const t = performance.now();
  const msg = await request("plots", {
    x0: r.range[0],
    x1: r.range[1],
    buckets: PLOT_BUCKETS,
    details: true,
  });
  Object.assign(r, {
    plots: msg.plots,
    events: msg.events,
    history: msg.history,
    convergence: msg.convergence,
  });
  r.timings.plots_ms = performance.now() - t;
  plots.show({
    plots: r.plots,
    range: r.range,
    events: r.events,
    history: r.history,
    convergence: r.convergence,
    convergenceLabel: r.comparison ? "to truth °" : "to final °",
    truth: r.comparison
      ? {
          roll_pitch_yaw_deg: r.comparison.truth_roll_pitch_yaw_deg,
          acc_bias_sf_mps2: r.comparison.truth_acc_bias_sf_mps2,
        }
      : null,
  });
  renderEvents(r.events);
  fillWindowPicker(r);
  for (const id of EXPORTS) $(id).disabled = false;
  return showSpectrum();
}

function renderTruth(r) {
  const box = $("truth");
  const c = r.comparison;
  box.hidden = !c;
  if (!c) return;
  const rows = [
    ["Truth roll, pitch, yaw", `${vec(c.truth_roll_pitch_yaw_deg, 1)} °`],
    [
      "Mounting error",
      c.mounting_error_deg != null
        ? `${fmt(c.mounting_error_deg, 2)} ° (geodesic angle between estimate and truth)`
        : "no estimate yet",
    ],
    ["Truth accelerometer bias", `${vec(c.truth_acc_bias_sf_mps2, 0, 1000 / G_MPS2)} mg`],
    [
      "Bias error",
      c.acc_bias_error_mg != null ? `${fmt(c.acc_bias_error_mg, 1)} mg` : "no estimate yet",
    ],
  ];
  const h = Object.assign(document.createElement("h3"), {
    textContent: "Simulated ride: the truth",
  });
  const dl = document.createElement("dl");
  for (const [k, v] of rows)
    dl.append(
      Object.assign(document.createElement("dt"), { textContent: k }),
      Object.assign(document.createElement("dd"), { textContent: v }),
    );
  box.replaceChildren(h, dl);
  box.dataset.mountingErrorDeg = c.mounting_error_deg ?? "";
}

/** Buckets of the first plot columns (the worker's min/max decimation). */
const PLOT_BUCKETS = 1400;

const EVENT_ROWS_FIRST = 150;
function renderEvents(events, all = false) {
  const filter = $("event-filter").value;
  const shown = events.filter((e) => filter === "all" || (filter === "accepted") === e.accepted);
  const limit = all ? shown.length : Math.min(shown.length, EVENT_ROWS_FIRST);
  $("event-count").textContent =
    `${limit} of ${shown.length} ${filter === "all" ? "" : `${filter} `}events shown; Enter on a row zooms the plots to it`;
  const more = $("events-more");
  more.hidden = limit >= shown.length;
  more.textContent = `Show all ${shown.length} events`;
  const rows = shown.slice(0, limit).map((e) => {
    const tr = document.createElement("tr");
    tr.className = e.accepted ? "accepted" : "rejected";
    tr.tabIndex = 0;
    const cells = [
      [`${fmtTime(e.start_s)}–${fmtTime(e.end_s)}`, "num"],
      [kindLabel(e.kind)],
      [e.accepted ? "accepted" : "rejected"],
      [e.reason ?? ""],
      [e.vector_sf ? vec(e.vector_sf, 2) : "–", "num"],
    ];
    for (const [text, cls] of cells) {
      const td = document.createElement("td");
      td.textContent = text;
      if (cls) td.className = cls;
      tr.append(td);
    }
    const zoomTo = () => {
      const pad = Math.max(5, (e.end_s - e.start_s) * 2);
      plots.setRange(e.start_s - pad, e.end_s + pad);
    };
    tr.addEventListener("keydown", (ev) => {
      if (ev.key === "Enter" || ev.key === " ") {
        ev.preventDefault();
        zoomTo();
      } else if (ev.key === "ArrowDown")
        /** @type {HTMLElement?} */ (tr.nextElementSibling)?.focus();
      else if (ev.key === "ArrowUp")
        /** @type {HTMLElement?} */ (tr.previousElementSibling)?.focus();
    });
    tr.addEventListener("click", zoomTo);
    return tr;
  });
  $("events").tBodies[0].replaceChildren(...rows);
}

/**
 * An event kind in words ("tip_steer_window", the JSON's name, is a sway window).
 * @param {string} kind
 * @returns {string}
 */
function kindLabel(kind) {
  return kind === "tip_steer_window" ? "sway window" : kind.replaceAll("_", " ");
}

function fillWindowPicker(r) {
  const pick = $("window-pick");
  // A sway window's kind is "tip_steer_window" (the JSON keeps the paper's word for the sway).
  const windows = r.events.filter((e) => e.kind === "tip_steer_window");
  pick.replaceChildren(
    new Option("start time below", ""),
    ...windows
      .slice(0, 500)
      .map(
        (e) =>
          new Option(
            `${kindLabel(e.kind)} ${fmtTime(e.start_s)}${e.accepted ? "" : " (rejected)"}`,
            String(e.start_s),
          ),
      ),
  );
  const first = windows.find((e) => e.accepted) ?? windows[0];
  const [t0, t1] = r.range;
  const start = first ? first.start_s : t0 + (t1 - t0) / 3;
  if (first) pick.value = String(first.start_s);
  $("window-start").value = start.toFixed(2);
  if (first)
    $("window-length").value = Math.min(20, Math.max(8, first.end_s - first.start_s)).toFixed(1);
}

async function showSpectrum() {
  const window_start_s = Number($("window-start").value);
  const window_s = Number($("window-length").value);
  try {
    const { spectrum } = await request("spectrum", { window_start_s, window_s });
    plots.showSpectrum(spectrum);
  } catch (e) {
    if (!e.cancelled) plots.spectrumError(`No spectrum: ${e.message}`);
  }
}

// ---------------------------------------------------------------- export
function download(blob, name) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}

const baseName = () =>
  (state.result?.info.source_name ?? "ride").replace(/\.[^.]*$/, "").replace(/[^\w.-]+/g, "_");

async function exportText(what) {
  try {
    const { text } = await request("export", { what });
    if (what === "calibration")
      download(new Blob([text], { type: "application/json" }), `${baseName()}.calibration.json`);
    else
      download(
        new Blob([text], { type: "text/csv" }),
        `${baseName()}.${what === "ride" ? "ride" : "bike-frame"}.csv`,
      );
    setStatus(
      {
        calibration: "Calibration JSON saved.",
        csv: "Bike-frame CSV saved.",
        ride: "Ride CSV (sensor frame) saved.",
      }[what],
    );
  } catch (e) {
    if (!e.cancelled) showError(`Export failed: ${e.message}`);
  }
}

async function exportPng() {
  const r = state.result;
  if (!r) return;
  const summary = {
    source: r.info.source_name,
    generated:
      new Date().toISOString().slice(0, 16).replace("T", " ") + " UTC · veloframe " + state.version,
    statusText: STATUS_WORDS[r.estimate.status] ?? r.estimate.status,
    statusColor: {
      calibrated: "#1c7c2c",
      orientation_found: "#a45a00",
      not_calibratable: "#b3261e",
    }[r.estimate.status],
    reasons: r.estimate.reasons ?? [],
    rows: summaryRows(r).filter(([k]) => k !== "Warnings"),
    matrix: r.estimate.rotation_sf_to_bf,
  };
  if (r.comparison?.mounting_error_deg != null)
    summary.rows.push([
      "Error vs truth",
      `${fmt(r.comparison.mounting_error_deg, 2)} ° (simulated ride)`,
    ]);
  const blob = await reportBlob(
    summary,
    $("axes"),
    plots.canvases(["bf_acc", "speed", "mounting", "bias"]),
  );
  state.lastReportBytes = blob.size;
  download(blob, `${baseName()}.report.png`);
  setStatus("PNG report saved.");
}

// ---------------------------------------------------------------- events
const view = new AxesView($("axes"));
let zoomSeq = 0;
const plots = new Plots($("plots"), {
  onRangeChange: async (x0, x1) => {
    if (!state.result || state.busy) return;
    const seq = ++zoomSeq;
    const buckets = Math.max(200, Math.round($("plots").clientWidth));
    try {
      const msg = await request("plots", { x0, x1, buckets });
      if (seq === zoomSeq) plots.update(msg.plots);
    } catch {
      /* a newer ride replaced this one */
    }
  },
});
state.plots = plots;

for (const id of ["file", "folder"]) {
  $(id).addEventListener("change", (e) => {
    loadDropped(filesFromInput(e.target.files));
    e.target.value = "";
  });
}
const drop = $("drop");
for (const t of ["dragenter", "dragover"]) {
  document.addEventListener(t, (e) => {
    e.preventDefault();
    drop.classList.add("over");
  });
}
for (const t of ["dragleave", "drop"])
  document.addEventListener(t, (e) => {
    e.preventDefault();
    if (t === "drop" || e.target === document.documentElement) drop.classList.remove("over");
  });
document.addEventListener("drop", (e) => {
  const t0 = performance.now();
  if (e.dataTransfer?.files?.length)
    filesFromDrop(e.dataTransfer).then((files) => loadDropped(files, t0));
});
$("demo-form").addEventListener("submit", (e) => {
  e.preventDefault();
  runDemo();
});
$("cancel").addEventListener("click", () => cancel(true));
$("event-filter").addEventListener(
  "change",
  () => state.result && renderEvents(state.result.events),
);
$("events-more").addEventListener(
  "click",
  () => state.result && renderEvents(state.result.events, true),
);
$("window-pick").addEventListener(
  "change",
  (/** @type {Event & { target: HTMLSelectElement }} */ e) => {
    if (e.target.value !== "") {
      $("window-start").value = Number(e.target.value).toFixed(2);
      showSpectrum();
    }
  },
);
$("spectrum-form").addEventListener("submit", (e) => {
  e.preventDefault();
  if (state.result) showSpectrum();
});
$("pan-left").addEventListener("click", () => plots.pan(-0.5));
$("pan-right").addEventListener("click", () => plots.pan(0.5));
$("zoom-in").addEventListener("click", () => plots.zoom(0.5));
$("zoom-out").addEventListener("click", () => plots.zoom(2));
$("zoom-reset").addEventListener("click", () => plots.resetZoom());
$("export-json").addEventListener("click", () => exportText("calibration"));
$("export-csv").addEventListener("click", () => exportText("csv"));
$("export-png").addEventListener("click", () => exportPng());
$("export-ride").addEventListener("click", () => exportText("ride"));

document.body.dataset.state = "loading";
startWorker();
