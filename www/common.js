// @ts-check
// Shared by the dashboard (main.js, plots.js) and the live page (live.js): the ride-time format,
// the x/y/z plot colours, standard gravity, the natural text order and the canonical ride CSV's
// channels.

/** Colours of the x, y and z series in every plot. */
export const COLORS = ["#d62728", "#2ca02c", "#1f77b4"];

/** Standard gravity, m/s² (the crate's STANDARD_GRAVITY_MPS2). */
export const G_MPS2 = 9.80665;

/** Text order with numbers by value ("ride2" before "ride10"), for file paths and table cells.
 * One collator for every comparison: `localeCompare` with options builds one per call (sorting 100
 * paths: 3.4 ms against 0.15 ms, in Node). */
export const NATURAL_ORDER = new Intl.Collator("en", { numeric: true });

/** Ride time in seconds as m:ss.s ("–" when unknown). */
export function fmtTime(s) {
  if (s == null || !Number.isFinite(s)) return "–";
  const tenths = Math.round(Math.abs(s) * 10);
  const m = Math.floor(tenths / 600);
  const sec = (tenths - 600 * m) / 10;
  return `${s < 0 ? "-" : ""}${m}:${sec.toFixed(1).padStart(4, "0")}`;
}

/** The canonical ride CSV's channels after `time_s`, in its column order. */
export const RIDE_CHANNELS = [
  "acc_x_mps2",
  "acc_y_mps2",
  "acc_z_mps2",
  "gyro_x_dps",
  "gyro_y_dps",
  "gyro_z_dps",
  "speed_mps",
  "cadence_rpm",
  "pressure_pa",
];
