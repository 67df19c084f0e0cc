// The live page's Web Worker: runs the wasm LiveSession (assembler + recording + estimator, once
// the estimator is in the build) off the main thread.
//
// page → worker: {type: "batch", records, replay}  records as stored by recorder.js (t_s ride time)
//                {type: "csv", id}                  the whole recording as canonical ride CSV
//                {type: "reset", settings}          a new, empty session
// worker → page: {type: "ready", version, kinds, settings}
//                {type: "update", columns, status, estimate, samples, pushed, errors, replay}
//                {type: "csv", id, text, samples}
//                {type: "error", message}
import * as vf from "./pkg/full.js";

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
    else if (r.k === "motion") session.pushDeviceMotion(r.t_s, Float64Array.from(r.acc), Float64Array.from(r.rot), r.interval_ms);
    else if (r.k === "geo") session.pushGeolocationSpeed(r.t_s, r.speed_mps);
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
    { type: "update", columns, status: session.status(), estimate, samples: session.sampleCount(), pushed, errors: pushErrors, lastErrors, replay },
    columns.map((c) => c.buffer),
  );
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
      case "csv":
        postMessage({ type: "csv", id: msg.id, text: session.rideCsv(), samples: session.sampleCount() });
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
      thingyConfig: Object.fromEntries([25, 50, 100, 200].map((hz) => [hz, vf.LiveSession.thingyMotionConfig(hz)])),
    }),
  (e) => postMessage({ type: "error", message: `the wasm module did not load: ${e?.message ?? e}` }),
);
