// Types of the `veloframe/full` entry (full.js in browsers and bundlers, full-node.js in Node):
// the `veloframe` API plus the simulator and the pages' classes (wasm-full/veloframe.d.ts).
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
export type { Calibration, Columns, Estimate, RideData, Settings } from "./wasm-full/veloframe.js";
import type { InitInput, RideData } from "./wasm-full/veloframe.js";

/** A ride file: a browser `File` (or any `Blob` with a name), or its bytes with a name. */
export type RideFile =
  (Blob & { name?: string }) | { name: string; bytes: ArrayBuffer | ArrayBufferView };

/** Loads the wasm module once (browsers: fetched next to the JS unless given; Node: already loaded). */
export function init(wasm?: InitInput | Promise<InitInput>): Promise<void>;

/** Reads one ride from one or more files (a phone export may be several CSVs or a ZIP). */
export function readRide(
  files: RideFile | Iterable<RideFile> | ArrayLike<RideFile>,
): Promise<RideData>;
