// @ts-check
// The package's entry for browsers and bundlers: the estimator and readers (no simulator, no
// page classes: those are `veloframe/full`). Call `await init()` once before anything else: it fetches
// `wasm/veloframe_bg.wasm` next to this file (bundlers copy it as an asset).
import load, { readRideBytes } from "./wasm/veloframe.js";
import { makeReadRide } from "./read-ride.js";

export {
  Estimator,
  applyCalibration,
  checkSettings,
  defaultSettings,
  version,
} from "./wasm/veloframe.js";

/** @type {Promise<void> | undefined} */
let loading;

/**
 * Loads the wasm module (once; later calls return the same promise).
 * @param {import("./wasm/veloframe.js").InitInput | Promise<import("./wasm/veloframe.js").InitInput>} [wasm]
 *   where the `.wasm` is (URL, Response, bytes, `WebAssembly.Module`); default: next to this file.
 * @returns {Promise<void>}
 */
export function init(wasm) {
  loading ??= load(wasm === undefined ? undefined : { module_or_path: wasm }).then(() => {});
  return loading;
}

/** Reads one ride from one or more files (see README). */
export const readRide = makeReadRide(readRideBytes);
