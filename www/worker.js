// @ts-check
// The Web Worker that runs the wasm core: reads or simulates a ride, feeds the estimator in
// chunks (posting progress), and answers the page's requests for decimated plot data, spectra and
// exports. The page never blocks; cancelling terminates this worker and starts a new one.
//
// Protocol (page → worker): {id, type, ...}
//   "demo"     {scenario, seed, duration_s, settings}  simulate a ride in wasm and analyse it
//   "files"    {files: [{name, bytes: ArrayBuffer}], settings}  read ride files and analyse them
//   "plots"    {x0, x1, buckets}          decimated columns for every time plot in [x0, x1]
//   "spectrum" {window_start_s, window_s} gyroscope spectrum of one window
//   "export"   {what: "calibration"|"csv"|"ride"} calibration JSON, bike-frame CSV, or the ride
//              as read (sensor frame) as canonical CSV
// Worker → page: {id, type: "ready"|"progress"|"result"|"plots"|"spectrum"|"export"|"error", ...}
import { init, Session, defaultSettings, scenarioNames, version } from "./pkg/full.js";

const ready = init();
let session = null;

/** Dense plots share one time column; sparse plots are listed per channel. */
export const DENSE_PLOTS = {
  raw_acc: ["acc_x_mps2", "acc_y_mps2", "acc_z_mps2"],
  raw_gyro: ["gyro_x_dps", "gyro_y_dps", "gyro_z_dps"],
  bf_acc: ["bf_acc_x_mps2", "bf_acc_y_mps2", "bf_acc_z_mps2"],
};
export const SPARSE_CHANNELS = ["speed_mps", "cadence_rpm", "altitude_m", "slope_percent"];

const CHUNK_SAMPLES = 20000;

function plotData(x0, x1, buckets) {
  const out = {};
  const transfer = [];
  const hasBikeFrame = session.hasBikeFrame();
  for (const [plot, names] of Object.entries(DENSE_PLOTS)) {
    if (plot === "bf_acc" && !hasBikeFrame) continue;
    const cols = session.decimatedDense(names, x0, x1, buckets);
    out[plot] = cols;
    for (const c of cols) transfer.push(c.buffer);
  }
  for (const name of SPARSE_CHANNELS) {
    const cols = session.decimatedSparse(name, x0, x1, buckets);
    out[name] = cols;
    for (const c of cols) transfer.push(c.buffer);
  }
  return { out, transfer };
}

function analyse(id, settings, started, timings = {}) {
  const total = session.sampleCount();
  let t = performance.now();
  session.start(settings ?? defaultSettings());
  postMessage({ id, type: "progress", phase: "estimating", done: 0, total });
  let done = 0;
  while (done < total) {
    done = session.feed(CHUNK_SAMPLES);
    postMessage({ id, type: "progress", phase: "estimating", done, total });
  }
  timings.estimate_ms = performance.now() - t;
  t = performance.now();
  session.finish();
  timings.bike_frame_ms = performance.now() - t;
  t = performance.now();
  const [t0, t1] = session.timeRange();
  const { out, transfer } = plotData(t0, t1, 1400);
  timings.decimate_ms = performance.now() - t;
  postMessage(
    {
      id,
      type: "result",
      info: session.info(),
      estimate: session.estimate(),
      events: session.events(),
      history: session.history(),
      convergence: session.convergence(),
      truth: session.truth(),
      comparison: session.truthComparison(),
      range: [t0, t1],
      plots: out,
      elapsed_ms: performance.now() - started,
      timings,
    },
    transfer,
  );
}

onmessage = async ({ data: msg }) => {
  const started = performance.now();
  try {
    await ready;
    switch (msg.type) {
      case "demo": {
        postMessage({ id: msg.id, type: "progress", phase: "simulating", done: 0, total: 0 });
        session?.free();
        const t = performance.now();
        session = Session.simulate(msg.scenario, BigInt(msg.seed), msg.duration_s);
        analyse(msg.id, msg.settings, started, { simulate_ms: performance.now() - t });
        break;
      }
      case "files": {
        postMessage({ id: msg.id, type: "progress", phase: "reading", done: 0, total: 0 });
        const names = msg.files.map((f) => f.name);
        const bytes = msg.files.map((f) => new Uint8Array(f.bytes));
        const t = performance.now();
        const next = Session.read(names, bytes);
        const read_ms = performance.now() - t;
        session?.free();
        session = next;
        analyse(msg.id, msg.settings, started, { read_ms });
        break;
      }
      case "plots": {
        if (!session) throw new Error("no ride loaded yet");
        const { out, transfer } = plotData(msg.x0, msg.x1, msg.buckets);
        postMessage({ id: msg.id, type: "plots", plots: out, x0: msg.x0, x1: msg.x1 }, transfer);
        break;
      }
      case "spectrum": {
        if (!session) throw new Error("no ride loaded yet");
        const s = session.spectrum(msg.window_start_s, msg.window_s);
        postMessage({ id: msg.id, type: "spectrum", spectrum: s });
        break;
      }
      case "export": {
        if (!session) throw new Error("no ride loaded yet");
        const text =
          msg.what === "calibration"
            ? session.calibrationJson()
            : msg.what === "ride"
              ? session.rideCsv()
              : session.bikeFrameCsv();
        postMessage({
          id: msg.id,
          type: "export",
          what: msg.what,
          text,
          name: session.info().source_name,
        });
        break;
      }
      default:
        throw new Error(`unknown request ${msg.type}`);
    }
  } catch (e) {
    // A trap inside wasm (a bug, not bad input: bad input comes back as an Error value) may leave
    // the module in a bad state: tell the page to start a fresh worker.
    const fatal = e instanceof WebAssembly.RuntimeError;
    postMessage({
      id: msg.id,
      type: "error",
      request: msg.type,
      message: String(e?.message ?? e),
      fatal,
    });
  }
};

ready.then(
  () =>
    postMessage({
      type: "ready",
      version: version(),
      scenarios: scenarioNames(),
      settings: defaultSettings(),
    }),
  (e) =>
    postMessage({
      type: "error",
      request: "init",
      message: `the wasm module did not load: ${e?.message ?? e}`,
    }),
);
