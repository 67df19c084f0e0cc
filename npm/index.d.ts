// Types of the `veloframe` entry (index.js in browsers and bundlers, node.js in Node). The classes
// and functions are typed by wasm-bindgen's generated wasm/veloframe.d.ts.
export {
  Estimator,
  applyCalibration,
  checkSettings,
  defaultSettings,
  version,
} from "./wasm/veloframe.js";
export type { Calibration, Columns, Estimate, RideData, Settings } from "./wasm/veloframe.js";
import type { InitInput, RideData } from "./wasm/veloframe.js";

/** A ride file: a browser `File` (or any `Blob` with a name), or its bytes with a name. */
export type RideFile =
  (Blob & { name?: string }) | { name: string; bytes: ArrayBuffer | ArrayBufferView };

/** Loads the wasm module once (browsers: fetched next to the JS unless given; Node: already loaded). */
export function init(wasm?: InitInput | Promise<InitInput>): Promise<void>;

/** Reads one ride from one or more files (a phone export may be several CSVs or a ZIP). */
export function readRide(
  files: RideFile | Iterable<RideFile> | ArrayLike<RideFile>,
): Promise<RideData>;
