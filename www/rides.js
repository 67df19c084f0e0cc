// @ts-check
// Which dropped or chosen files form which ride. The rule (docs/dashboard.md, "A folder of rides"):
// - files are grouped by the folder they sit in (files chosen or dropped without a folder are one
//   group; a `meta/` folder, as in a phyphox export, belongs to the folder above it);
// - in each folder, the files named like the parts of a phone export (phyphox, Sensor Logger:
//   Accelerometer.csv, Gyroscope.csv, Pressure.csv, Location.csv, Metadata.csv, …) are one ride
//   together, named after the folder;
// - every other file is a ride of its own (a ride CSV, a FIT file, the ZIP of a phone export);
// - hidden files (a name starting with ".", e.g. .DS_Store) are skipped.
// No file is opened here: rides hold the File objects, which the workers read. Not even a size is
// read until asked for (`Ride.bytes`): a File's first size read asks the browser for the file's
// metadata, 55–87 ms for the 101 files of a folder on an idle page in Chromium, so the batch
// reads them a few at a time (batch.js) instead of in the task the folder arrives in.

import { NATURAL_ORDER } from "./common.js";

/**
 * @typedef {{ file: File, path: string }} RideFile  one file and its path inside the drop
 * @typedef {{ name: string, files: RideFile[], bytes: number }} Ride  one ride: its files, their size
 */

/** Base names (lowercase, without extension) of the files a phone export is made of. */
export const EXPORT_PARTS = new Set([
  // phyphox
  "accelerometer",
  "gyroscope",
  "linear accelerometer",
  "linear acceleration",
  "pressure",
  "location",
  "magnetometer",
  "light",
  "proximity",
  "device",
  "time",
  // Sensor Logger
  "accelerometeruncalibrated",
  "gyroscopeuncalibrated",
  "gravity",
  "totalacceleration",
  "barometer",
  "metadata",
  "orientation",
  "magnetometeruncalibrated",
  "compass",
  "annotation",
  "battery",
  "brightness",
  "pedometer",
  "microphone",
  "wristmotion",
]);

/** The path of a file inside the drop: its relative path in a chosen folder, else its name. */
export function pathOf(file) {
  return file.webkitRelativePath || file.name;
}

const baseName = (path) => path.slice(path.lastIndexOf("/") + 1);
const stem = (name) => name.replace(/\.[^.]*$/, "").toLowerCase();

/** The folder a file belongs to for grouping: its directory, with a trailing `meta` folded up. */
function groupFolder(path) {
  const parts = path.split("/").slice(0, -1);
  if (parts.length && parts.at(-1)?.toLowerCase() === "meta") parts.pop();
  return parts.join("/");
}

/**
 * Groups files into rides by the rule above; rides come in the order of their first file, files sorted
 * by path (numbers by value: ride2 before ride10), so a folder gives the same order every time.
 * @param {RideFile[]} files
 * @returns {Ride[]}
 */
export function groupRides(files) {
  const sorted = files
    .filter((f) => !baseName(f.path).startsWith("."))
    .sort((a, b) => NATURAL_ORDER.compare(a.path, b.path));
  /** @type {Map<string, Ride>} */
  const exports = new Map();
  /** @type {Ride[]} */
  const rides = [];
  for (const f of sorted) {
    const isPart = /\.csv$/i.test(f.path) && EXPORT_PARTS.has(stem(baseName(f.path)));
    if (!isPart) {
      rides.push(newRide(f.path, [f]));
      continue;
    }
    const folder = groupFolder(f.path);
    let ride = exports.get(folder);
    if (!ride) {
      ride = newRide(folder ? `${folder}/` : "phone export", []);
      exports.set(folder, ride);
      rides.push(ride);
    }
    ride.files.push(f);
  }
  return rides;
}

/**
 * A ride of `files` (which may still grow while grouping); `bytes`, their total size, is read
 * from the files when first asked for, then kept.
 * @param {string} name @param {RideFile[]} files
 * @returns {Ride}
 */
function newRide(name, files) {
  let bytes = -1;
  return {
    name,
    files,
    get bytes() {
      if (bytes < 0) bytes = files.reduce((n, f) => n + f.file.size, 0);
      return bytes;
    },
  };
}

/** Files from a file input (with or without `webkitdirectory`). */
export function filesFromInput(list) {
  return [...list].map((file) => ({ file, path: pathOf(file) }));
}

/**
 * Files from a drop, walking dropped folders. Must be called inside the drop handler (the
 * DataTransfer's entries are only readable there); the walk itself is asynchronous.
 * @param {DataTransfer} dt
 * @returns {Promise<RideFile[]>}
 */
export async function filesFromDrop(dt) {
  const entries = [...(dt.items ?? [])].map((item) => item.webkitGetAsEntry?.() ?? null);
  if (!entries.length || entries.some((e) => e === null)) return filesFromInput(dt.files ?? []);
  const out = [];
  await Promise.all(entries.map((e) => walk(/** @type {FileSystemEntry} */ (e), out)));
  return out;
}

/** Collects the files under one entry, paths relative to the drop (no leading "/"). */
async function walk(entry, out) {
  if (entry.isFile) {
    const file = await new Promise((ok, fail) =>
      /** @type {FileSystemFileEntry} */ (entry).file(ok, fail),
    );
    out.push({ file, path: entry.fullPath.replace(/^\//, "") });
    return;
  }
  const reader = /** @type {FileSystemDirectoryEntry} */ (entry).createReader();
  // readEntries returns at most ~100 entries per call: read until it returns none.
  for (;;) {
    const batch = await new Promise((ok, fail) => reader.readEntries(ok, fail));
    if (!batch.length) break;
    await Promise.all(batch.map((e) => walk(e, out)));
  }
}
