// @ts-check
// The package's entry for Node: the same API as index.js, the wasm module read from its file and
// instantiated when this module is imported (`init()` is there for code shared with browsers).
import { readFileSync } from "node:fs";
import { initSync, readRideBytes } from "./wasm/veloframe.js";
import { makeReadRide } from "./read-ride.js";

initSync({ module: readFileSync(new URL("./wasm/veloframe_bg.wasm", import.meta.url)) });

export {
  Estimator,
  applyCalibration,
  checkSettings,
  defaultSettings,
  version,
} from "./wasm/veloframe.js";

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
