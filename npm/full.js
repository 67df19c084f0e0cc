// @ts-check
// `veloframe/full` for browsers and bundlers: everything `veloframe` has, plus the ride simulator
// (`simulateRide`, `scenarioNames`) and the classes veloframe's own pages use (`Session` for the
// dashboard, `LiveSession` for the live page), in a larger wasm module
// (`wasm-full/veloframe_bg.wasm`). Call `await init()` once before anything else.
import load, { readRideBytes } from "./wasm-full/veloframe.js";
import { makeReadRide } from "./read-ride.js";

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

/** @type {Promise<void> | undefined} */
let loading;

/**
 * Loads the wasm module (once; later calls return the same promise).
 * @param {import("./wasm-full/veloframe.js").InitInput | Promise<import("./wasm-full/veloframe.js").InitInput>} [wasm]
 *   where the `.wasm` is (URL, Response, bytes, `WebAssembly.Module`); default: next to this file.
 * @returns {Promise<void>}
 */
export function init(wasm) {
  loading ??= load(wasm === undefined ? undefined : { module_or_path: wasm }).then(() => {});
  return loading;
}

/** Reads one ride from one or more files (see README). */
export const readRide = makeReadRide(readRideBytes);
