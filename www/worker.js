// @ts-check
// The Web Worker that runs the wasm core: reads or simulates a ride, feeds the estimator in
// chunks (posting progress), and answers the page's requests for decimated plot data, spectra and
// exports. The page never blocks; cancelling terminates this worker and starts a new one.
//
// Protocol (page → worker): {id, type, ...}
//   "demo"     {scenario, seed, duration_s, settings}  simulate a ride in wasm and analyse it
//   "files"    {files: [{name, bytes: ArrayBuffer|Blob}], settings, summary?, plots?}  read ride
//              files and analyse them. A Blob (a File) is read here, with "reading" progress in
//              bytes ({unit: "bytes"}), then one file's "parsing" progress in bytes. summary: true
//              (the batch table) answers with only {info, estimate} and keeps no ride;
//              plots: false leaves the plot columns, events, history and convergence to a later
//              "plots" request with details: true, so the page can show the result card first
//              ("demo" too).
//   "plots"    {x0, x1, buckets, details?} decimated columns for every time plot in [x0, x1];
//              details: true adds {events, history, convergence}
//   "spectrum" {window_start_s, window_s} gyroscope spectrum of one window
//   "export"   {what: "calibration"|"csv"|"ride"} calibration JSON, bike-frame CSV, or the ride
//              as read (sensor frame) as canonical CSV
//   "warm-up"  {} while the page waits for a file: runs the reader and the estimator once on a
//              short simulated ride so the browser optimises them before the first real ride
//              (answers {ran: false} once a ride has been analysed)
// Worker → page: {id, type: "ready"|"progress"|"result"|"plots"|"spectrum"|"export"|"warm-up"|
//   "error", ...}
import {
  init,
  Session,
  SessionReader,
  defaultSettings,
  scenarioNames,
  version,
} from "./pkg/full.js";

const ready = init();
let session = null;
/** Whether the module has run a ride (a real one, or the warm-up's): see `warmUp`. */
let warmed = false;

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

/** Feeds the whole ride to a fresh estimator in chunks, posting progress. */
function estimate(id, settings, timings) {
  warmed = true; // a real ride warms the module itself
  const total = session.sampleCount();
  const t = performance.now();
  session.start(settings ?? defaultSettings());
  postMessage({ id, type: "progress", phase: "estimating", done: 0, total });
  let done = 0;
  while (done < total) {
    done = session.feed(CHUNK_SAMPLES);
    postMessage({ id, type: "progress", phase: "estimating", done, total });
  }
  timings.estimate_ms = performance.now() - t;
}

/** The bike-frame columns, computed once per ride, when plots or exports first need them. */
let finished = false;
function finishOnce(timings = {}) {
  if (finished) return;
  const t = performance.now();
  session.finish();
  finished = true;
  timings.bike_frame_ms = performance.now() - t;
}

/** The batch table's answer: what was read and the estimate; the ride is not kept. */
function summarise(id, settings, started, timings) {
  estimate(id, settings, timings);
  const info = session.info();
  const result = session.estimate();
  session.free();
  session = null;
  postMessage({
    id,
    type: "result",
    info,
    estimate: result,
    elapsed_ms: performance.now() - started,
    timings,
  });
}

/** What the plots and the event table need beyond the estimate (large for a long ride). */
function details() {
  return {
    events: session.events(),
    history: session.history(),
    convergence: session.convergence(),
  };
}

function analyse(id, settings, started, timings = {}, withPlots = true) {
  finished = false;
  estimate(id, settings, timings);
  const [t0, t1] = session.timeRange();
  let out = null;
  let transfer = [];
  let more = {};
  if (withPlots) {
    finishOnce(timings);
    const t = performance.now();
    ({ out, transfer } = plotData(t0, t1, 1400));
    timings.decimate_ms = performance.now() - t;
    more = details();
  }
  postMessage(
    {
      id,
      type: "result",
      info: session.info(),
      estimate: session.estimate(),
      ...more,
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

/**
 * Files up to this size are read in one piece, bigger ones in pieces of this size so the page can
 * show bytes read. One `arrayBuffer()` is the fastest (in a worker here: 54 ms for 46.5 MB against
 * 107 ms in 16 MB pieces, on a quiet moment of the shared machine); a 1-hour ride is one piece.
 */
const READ_PIECE_BYTES = 64 << 20;

/**
 * The bytes of each file: an ArrayBuffer as sent, or a Blob (a File) read here, posting "reading"
 * progress in bytes (all files together) after each piece.
 */
async function fileBytes(id, files) {
  const size = (b) => (b instanceof Blob ? b.size : b.byteLength);
  const total = files.reduce((n, f) => n + size(f.bytes), 0);
  let done = 0;
  const progress = (n) => {
    done += n;
    postMessage({ id, type: "progress", phase: "reading", done, total, unit: "bytes" });
  };
  const out = [];
  for (const { bytes } of files) {
    if (!(bytes instanceof Blob)) {
      out.push(new Uint8Array(bytes));
      progress(bytes.byteLength);
    } else if (bytes.size <= READ_PIECE_BYTES) {
      out.push(new Uint8Array(await bytes.arrayBuffer()));
      progress(bytes.size);
    } else {
      const buf = new Uint8Array(bytes.size);
      for (let at = 0; at < bytes.size; at += READ_PIECE_BYTES) {
        const piece = await bytes.slice(at, at + READ_PIECE_BYTES).arrayBuffer();
        buf.set(new Uint8Array(piece), at);
        progress(piece.byteLength);
      }
      out.push(buf);
    }
  }
  return out;
}

/**
 * One file is parsed in pieces of this size, with "parsing" progress after each (a 1-hour ride is
 * 12 pieces): the same session as one `Session.read`, which shows nothing while it parses.
 */
const PARSE_PIECE_BYTES = 4 << 20;

/** One file's bytes into a session, piece by piece, posting "parsing" progress in bytes. */
function parsePieces(id, name, bytes) {
  const reader = new SessionReader(name, bytes.length);
  const total = bytes.length;
  for (let at = 0; at < total; at += PARSE_PIECE_BYTES) {
    reader.push(bytes.subarray(at, at + PARSE_PIECE_BYTES));
    const done = Math.min(total, at + PARSE_PIECE_BYTES);
    postMessage({ id, type: "progress", phase: "parsing", done, total, unit: "bytes" });
  }
  return reader.session();
}

/**
 * The browser runs a wasm function with its quick first-tier code until the function has run
 * enough, then recompiles it, optimised, on background threads. The first ride read would pay for
 * that (slower code, and the compiler competing for the cores), so a page that has no demo ride to
 * run asks for a warm-up while it waits for a file: a ride of this length is simulated, written as
 * canonical CSV, read, estimated and dropped. Skipped once any ride has been analysed here.
 */
const WARM_UP_S = 60;

function warmUp() {
  if (warmed) return false;
  warmed = true;
  const ride = Session.simulate("commute_hills", 1n, WARM_UP_S);
  const csv = new TextEncoder().encode(ride.rideCsv());
  ride.free();
  const reader = new SessionReader("warm-up.csv", csv.length);
  reader.push(csv);
  const warm = reader.session();
  warm.start(defaultSettings());
  while (warm.feed(CHUNK_SAMPLES) < warm.sampleCount());
  warm.estimate();
  warm.free();
  return true;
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
        analyse(
          msg.id,
          msg.settings,
          started,
          { simulate_ms: performance.now() - t },
          msg.plots !== false,
        );
        break;
      }
      case "files": {
        postMessage({ id: msg.id, type: "progress", phase: "reading", done: 0, total: 0 });
        const names = msg.files.map((f) => f.name);
        let t = performance.now();
        const bytes = await fileBytes(msg.id, msg.files);
        const load_ms = performance.now() - t;
        t = performance.now();
        const next =
          bytes.length === 1 ? parsePieces(msg.id, names[0], bytes[0]) : Session.read(names, bytes);
        const timings = { load_ms, read_ms: performance.now() - t };
        session?.free();
        session = next;
        if (msg.summary) summarise(msg.id, msg.settings, started, timings);
        else analyse(msg.id, msg.settings, started, timings, msg.plots !== false);
        break;
      }
      case "warm-up": {
        const ran = warmUp();
        postMessage({ id: msg.id, type: "warm-up", ran, ms: performance.now() - started });
        break;
      }
      case "plots": {
        if (!session) throw new Error("no ride loaded yet");
        finishOnce();
        const { out, transfer } = plotData(msg.x0, msg.x1, msg.buckets);
        const more = msg.details ? details() : {};
        postMessage(
          { id: msg.id, type: "plots", plots: out, x0: msg.x0, x1: msg.x1, ...more },
          transfer,
        );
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
        finishOnce();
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
