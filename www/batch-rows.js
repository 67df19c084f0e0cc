// @ts-check
// One row of the batch table: what a ride's result shows in each column, how rows sort, and the
// CSV and JSON exports of the table. Every number comes from the wasm core's estimate; nothing is
// computed here beyond unit changes for display (m/s² → mg).
import { G_MPS2, NATURAL_ORDER } from "./common.js";

/**
 * @typedef {"queued"|"reading"|"estimating"|"done"|"error"|"cancelled"} RowState
 * @typedef {{ index: number, ride: import("./rides.js").Ride, state: RowState, readBytes: number,
 *   readFraction: number, estimatedFraction: number, info: any, estimate: any,
 *   error: string | null, timings: any }} Row
 */

/** Statuses in the order a sort by status puts them (best first). */
const STATUS_ORDER = [
  "calibrated",
  "orientation_found",
  "uncalibrated",
  "not_calibratable",
  "error",
  "cancelled",
  "estimating",
  "reading",
  "queued",
];

/**
 * A ride's row before its worker has answered (batch.js makes every row with it).
 * @param {number} index @param {import("./rides.js").Ride} ride
 * @returns {Row}
 */
export function queuedRow(index, ride) {
  return {
    index,
    ride,
    state: "queued",
    readBytes: 0,
    readFraction: 0,
    estimatedFraction: 0,
    info: null,
    estimate: null,
    error: null,
    timings: null,
  };
}

/** The status word of a row: the estimator's status once done, else where the row is. */
export function rowStatus(row) {
  return row.state === "done" ? row.estimate.status : row.state;
}

/** The orientation bound of an estimate: the 95 % bound when the estimator gives one, else 1σ. */
export function orientationBound(e) {
  if (e?.orientation_bound_95_deg != null) return { deg: e.orientation_bound_95_deg, kind: "95 %" };
  if (e?.orientation_uncertainty_deg != null)
    return { deg: e.orientation_uncertainty_deg, kind: "1σ" };
  return { deg: null, kind: "" };
}

/** Read warnings first, then the estimator's (as `veloframe estimate --json` lists them). */
export function allWarnings(row) {
  return [...(row.info?.warnings ?? []), ...(row.estimate?.warnings ?? [])];
}

const axis = (v, k, scale = 1) => (Array.isArray(v) && v[k] != null ? v[k] * scale : null);

/** Which accelerometer-bias axes the estimate knows (`acc_bias_known`: one flag or one per axis). */
function accBiasKnown(e, k) {
  const known = e?.acc_bias_known;
  return Array.isArray(known) ? known[k] === true : known === true;
}

/** One axis of the accelerometer bias, m/s² × scale, or null while the estimator does not know it. */
const accBias = (e, k, scale = 1) =>
  accBiasKnown(e, k) ? axis(e?.acc_bias_sf_mps2, k, scale) : null;
const MG_PER_MPS2 = 1000 / G_MPS2;

/**
 * The table's columns: key, header, how to get the value from a row, digits for numbers.
 * @type {{ key: string, label: string, value: (r: Row) => any, digits?: number, title?: string }[]}
 */
export const COLUMNS = [
  { key: "ride", label: "ride", value: (r) => r.ride.name },
  { key: "status", label: "status", value: rowStatus },
  {
    key: "roll_deg",
    label: "roll °",
    value: (r) => axis(r.estimate?.roll_pitch_yaw_deg, 0),
    digits: 1,
  },
  {
    key: "pitch_deg",
    label: "pitch °",
    value: (r) => axis(r.estimate?.roll_pitch_yaw_deg, 1),
    digits: 1,
  },
  {
    key: "yaw_deg",
    label: "yaw °",
    value: (r) => axis(r.estimate?.roll_pitch_yaw_deg, 2),
    digits: 1,
  },
  {
    key: "bound_deg",
    label: "bound °",
    value: (r) => orientationBound(r.estimate).deg,
    digits: 2,
    title:
      "orientation error bound: 95 % (orientation_bound_95_deg) when given, else about 1σ (orientation_uncertainty_deg)",
  },
  ...["x", "y", "z"].map((a, k) => ({
    key: `acc_bias_${a}_mg`,
    label: `acc ${a} mg`,
    title: `accelerometer bias along the sensor's ${a} axis, mg (– while not known)`,
    value: (r) => accBias(r.estimate, k, MG_PER_MPS2),
    digits: 0,
  })),
  ...["x", "y", "z"].map((a, k) => ({
    key: `gyro_bias_${a}_dps`,
    label: `gyro ${a} °/s`,
    title: `gyroscope bias about the sensor's ${a} axis, °/s`,
    value: (r) => axis(r.estimate?.gyro_bias_sf_dps, k),
    digits: 2,
  })),
  {
    key: "warnings",
    label: "warnings",
    value: (r) => (r.state === "done" ? allWarnings(r).length : null),
    digits: 0,
  },
  {
    key: "note",
    label: "reasons / error",
    value: (r) => r.error ?? (r.estimate?.reasons ?? []).join("; "),
  },
];

/** Compares two rows by a column; numbers numerically, unknown values last in either direction. */
export function compareRows(a, b, key, direction) {
  const col = COLUMNS.find((c) => c.key === key);
  if (!col) return a.index - b.index;
  let va = col.value(a);
  let vb = col.value(b);
  if (key === "status") {
    va = STATUS_ORDER.indexOf(va);
    vb = STATUS_ORDER.indexOf(vb);
  }
  const missA = va == null || va === "";
  const missB = vb == null || vb === "";
  if (missA || missB) return missA === missB ? a.index - b.index : missA ? 1 : -1;
  const c =
    typeof va === "number" && typeof vb === "number"
      ? va - vb
      : NATURAL_ORDER.compare(String(va), String(vb));
  return c === 0 ? a.index - b.index : direction * c;
}

/** @param {string} name @param {(r: Row) => any} value */
const csv = (name, value) => ({ name, value });

/** The CSV export's columns: units in the names, the estimate's own units (m/s², °/s). */
const CSV_COLUMNS = [
  csv("file", (r) => r.ride.name),
  csv("status", rowStatus),
  csv("roll_deg", (r) => axis(r.estimate?.roll_pitch_yaw_deg, 0)),
  csv("pitch_deg", (r) => axis(r.estimate?.roll_pitch_yaw_deg, 1)),
  csv("yaw_deg", (r) => axis(r.estimate?.roll_pitch_yaw_deg, 2)),
  csv("orientation_bound_95_deg", (r) => r.estimate?.orientation_bound_95_deg),
  csv("orientation_uncertainty_deg", (r) => r.estimate?.orientation_uncertainty_deg),
  ...["x", "y", "z"].map((a, k) => csv(`acc_bias_sf_${a}_mps2`, (r) => accBias(r.estimate, k))),
  ...["x", "y", "z"].map((a, k) =>
    csv(`gyro_bias_sf_${a}_dps`, (r) => axis(r.estimate?.gyro_bias_sf_dps, k)),
  ),
  csv("warnings", (r) => (r.state === "done" ? allWarnings(r).length : null)),
  csv("samples", (r) => r.info?.samples),
  csv("duration_s", (r) => r.info?.duration_s),
  csv("format", (r) => r.info?.format),
  csv("reasons", (r) => (r.estimate?.reasons ?? []).join("; ")),
  csv("error", (r) => r.error),
];

const csvCell = (v) => {
  if (v == null) return "";
  const s = String(v);
  return /[",\n\r]/.test(s) ? `"${s.replaceAll('"', '""')}"` : s;
};

/** The table as CSV, rows in the order given (the table's current order). */
export function rowsCsv(rows) {
  const lines = [CSV_COLUMNS.map((c) => c.name).join(",")];
  for (const r of rows) lines.push(CSV_COLUMNS.map((c) => csvCell(c.value(r))).join(","));
  return `${lines.join("\n")}\n`;
}

/**
 * One object per row, like a line of `veloframe estimate RIDE... --json`: the estimate with
 * `warnings` (read first, then the estimator's) and `input`; or `{file, error: {message}}`.
 * `files` lists the paths the ride was read from.
 */
export function rowJson(r) {
  const files = r.ride.files.map((f) => f.path);
  if (r.state !== "done")
    return { file: r.ride.name, files, error: { message: r.error ?? r.state } };
  const { source_name, format, samples, duration_s } = r.info;
  return {
    file: r.ride.name,
    files,
    ...r.estimate,
    warnings: allWarnings(r),
    input: { file: source_name, format, samples, duration_s },
  };
}

/** The table as a JSON array, rows in the order given. */
export function rowsJson(rows) {
  return `${JSON.stringify(rows.map(rowJson), null, 1)}\n`;
}
