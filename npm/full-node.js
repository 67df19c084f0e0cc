// @ts-check
// The package's entry for Node: the same API as full.js (with the simulator and the pages' classes), the wasm module read from its file and
// instantiated when this module is imported (`init()` is there for code shared with browsers).
import { readFileSync } from "node:fs";
import { initSync, readRideBytes } from "./wasm-full/veloframe.js";
import { makeReadRide } from "./read-ride.js";

initSync({ module: readFileSync(new URL("./wasm-full/veloframe_bg.wasm", import.meta.url)) });

export {
  Estimator,
  Session,
  LiveSession,
  applyCalibration,
  checkSettings,
  scenarioNames,
  simulateRide,
  defaultSettings,
  version,
} from "./wasm-full/veloframe.js";

/**
 * Resolves at once: in Node the wasm module is loaded on import.
 * @param {unknown} [_wasm] ignored
 * @returns {Promise<void>}
 */
export function init(_wasm) {
  return Promise.resolve();
}

/** Reads one ride from one or more files: `[{ name, bytes }]` (see README). */
export const readRide = makeReadRide(readRideBytes);
