// @ts-check
// The live page's Web Worker: runs the wasm LiveSession (assembler + recording + estimator, once
// the estimator is in the build) off the main thread.
//
// page → worker: {type: "batch", records, replay}  records as stored by recorder.js (t_s ride time);
//                                                   {k: "flush"} settles the rows held for late speeds
//                {type: "csv", id}                  the whole recording as canonical ride CSV
//                {type: "count", id}                answered (as "csv" without text) once the
//                                                   records sent before it are taken
//                {type: "calibration", id, name}    the veloframe.calibration/1 JSON (or an error)
//                {type: "replay-file", id, name, bytes}  a ride file read and turned into records
//                {type: "reset", settings}          a new, empty session
// worker → page: {type: "ready", version, kinds, settings}
//                {type: "update", columns, status, estimate, samples, pushed, errors, replay}
//                {type: "csv", id, text, samples}
//                {type: "calibration", id, text} | {type: "calibration", id, error}
//                {type: "replay-file", id, records, circumference_m, duration_s} | {…, error}
//                {type: "error", message}
import * as vf from "./pkg/full.js";
import { replayRecords } from "./replay.js";
import { RIDE_CHANNELS } from "./common.js";

const COLUMN_NAMES = RIDE_CHANNELS;

const ready = vf.init();
let session = null;
let pushErrors = 0;
let lastErrors = [];

function newSession(settings, estimatorSettings) {
  session?.free();
  session = new vf.LiveSession(settings ?? undefined, estimatorSettings ?? undefined);
  pushErrors = 0;
  lastErrors = [];
}

function push(r) {
  try {
    if (r.k === "ble") session.push(r.uuid, r.bytes, r.t_s);
    else if (r.k === "motion" && r.api === "generic-sensor")
      session.pushGenericSensorMotion(
        r.t_s,
        Float64Array.from(r.acc),
        Float64Array.from(r.rot),
        r.interval_ms,
      );
    else if (r.k === "motion")
      session.pushDeviceMotion(
        r.t_s,
        Float64Array.from(r.acc),
        Float64Array.from(r.rot),
        r.interval_ms,
      );
    else if (r.k === "geo") session.pushGeolocationSpeed(r.t_s, r.speed_mps);
    else if (r.k === "flush") session.flush();
    else throw new Error(`unknown record kind ${r.k}`);
  } catch (e) {
    // Counted in the status too; keep the latest few messages for the page.
    pushErrors++;
    lastErrors.push(String(e?.message ?? e));
    if (lastErrors.length > 5) lastErrors.shift();
  }
}

function update(pushed, replay) {
  const columns = session.takeColumns();
  const estimate = session.estimate();
  postMessage(
    {
      type: "update",
      columns,
      status: session.status(),
      estimate,
      samples: session.sampleCount(),
      pushed,
      errors: pushErrors,
      lastErrors,
      replay,
    },
    columns.map((c) => c.buffer),
  );
}

/** A ride file (any format the dashboard reads) as live records, or {error}. */
function readReplay(name, bytes) {
  let file;
  try {
    file = vf.Session.read([name], [new Uint8Array(bytes)]);
    // The canonical CSV carries the sparse columns (speed, cadence, pressure) with empty cells.
    const lines = file.rideCsv().trim().split("\n");
    const n = lines.length - 1;
    const time = new Float64Array(n);
    const col = Object.fromEntries(COLUMN_NAMES.map((c) => [c, new Float64Array(n)]));
    for (let i = 0; i < n; i++) {
      const cells = lines[i + 1].split(",");
      time[i] = Number(cells[0]);
      COLUMN_NAMES.forEach(
        (c, k) => (col[c][i] = cells[k + 1] === "" ? NaN : Number(cells[k + 1])),
      );
    }
    return replayRecords(vf, time, col);
  } catch (e) {
    return { error: String(e?.message ?? e) };
  } finally {
    file?.free();
  }
}

onmessage = async ({ data: msg }) => {
  try {
    await ready;
    if (!session) newSession();
    switch (msg.type) {
      case "batch":
        for (const r of msg.records) push(r);
        update(msg.records.length, !!msg.replay);
        break;
      case "count":
        postMessage({ type: "csv", id: msg.id, samples: session.sampleCount() });
        break;
      case "csv":
        postMessage({
          type: "csv",
          id: msg.id,
          text: session.rideCsv(),
          samples: session.sampleCount(),
        });
        break;
      case "calibration":
        try {
          postMessage({
            type: "calibration",
            id: msg.id,
            text: session.calibrationJson(msg.name ?? "live"),
          });
        } catch (e) {
          postMessage({ type: "calibration", id: msg.id, error: String(e?.message ?? e) });
        }
        break;
      case "replay-file":
        postMessage({ type: "replay-file", id: msg.id, ...readReplay(msg.name, msg.bytes) });
        break;
      case "reset":
        newSession(msg.settings, msg.estimatorSettings);
        update(0, false);
        break;
      default:
        throw new Error(`unknown request ${msg.type}`);
    }
  } catch (e) {
    postMessage({ type: "error", id: msg.id, message: String(e?.message ?? e) });
  }
};

ready.then(
  () =>
    postMessage({
      type: "ready",
      version: vf.version(),
      kinds: vf.LiveSession.sourceKinds(),
      settings: vf.LiveSession.defaultSettings(),
      thingyConfig: Object.fromEntries(
        [25, 50, 100, 200].map((hz) => [hz, vf.LiveSession.thingyMotionConfig(hz)]),
      ),
    }),
  (e) =>
    postMessage({ type: "error", message: `the wasm module did not load: ${e?.message ?? e}` }),
);
