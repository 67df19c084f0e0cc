// Which files form which ride (www/rides.js) and the batch table's rows and exports
// (www/batch-rows.js): plain functions, tested in Node without a browser.
import { test } from "node:test";
import assert from "node:assert/strict";
import { groupRides } from "../rides.js";
import { compareRows, rowsCsv, rowsJson, orientationBound, queuedRow } from "../batch-rows.js";

const file = (path, size = 10) => ({
  file: new File([new Uint8Array(size)], path.split("/").at(-1)),
  path,
});
const names = (rides) => rides.map((r) => [r.name, r.files.map((f) => f.path)]);

test("files chosen together without a folder: phone-export parts are one ride, others one each", () => {
  const rides = groupRides([
    file("ride-b.csv"),
    file("Accelerometer.csv"),
    file("Gyroscope.csv"),
    file("ride-a.fit"),
    file("Pressure.csv"),
  ]);
  assert.deepEqual(names(rides), [
    ["phone export", ["Accelerometer.csv", "Gyroscope.csv", "Pressure.csv"]],
    ["ride-a.fit", ["ride-a.fit"]],
    ["ride-b.csv", ["ride-b.csv"]],
  ]);
});

test("a folder: one ride per plain file, one per phone-export subfolder (with its meta/), hidden files skipped", () => {
  const rides = groupRides([
    file("rides/2026-05-01.csv"),
    file("rides/phyphox-run/Accelerometer.csv"),
    file("rides/phyphox-run/meta/device.csv"),
    file("rides/phyphox-run/Gyroscope.csv"),
    file("rides/logger/Accelerometer.csv"),
    file("rides/logger/Gravity.csv"),
    file("rides/logger/Metadata.csv"),
    file("rides/.DS_Store"),
    file("rides/export.zip"),
    file("rides/2026-04-30.csv"),
  ]);
  assert.deepEqual(names(rides), [
    ["rides/2026-04-30.csv", ["rides/2026-04-30.csv"]],
    ["rides/2026-05-01.csv", ["rides/2026-05-01.csv"]],
    ["rides/export.zip", ["rides/export.zip"]],
    [
      "rides/logger/",
      ["rides/logger/Accelerometer.csv", "rides/logger/Gravity.csv", "rides/logger/Metadata.csv"],
    ],
    [
      "rides/phyphox-run/",
      [
        "rides/phyphox-run/Accelerometer.csv",
        "rides/phyphox-run/Gyroscope.csv",
        "rides/phyphox-run/meta/device.csv",
      ],
    ],
  ]);
  assert.equal(rides[3].bytes, 30);
});

test("grouping reads no file's size; a ride's bytes reads each of its files' size once", () => {
  let reads = 0;
  const counted = (path, size) => ({
    path,
    file: {
      name: path,
      get size() {
        reads++;
        return size;
      },
    },
  });
  const rides = groupRides([
    counted("run/Accelerometer.csv", 100),
    counted("run/Gyroscope.csv", 50),
    counted("ride.csv", 7),
  ]);
  assert.equal(reads, 0, "grouping read a size");
  assert.deepEqual(
    rides.map((r) => r.bytes),
    [7, 150],
  );
  assert.equal(reads, 3);
  assert.deepEqual(
    rides.map((r) => r.bytes),
    [7, 150],
  );
  assert.equal(reads, 3, "the sizes are read once");
});

test("a part name that is not a CSV (accelerometer.fit) is a ride of its own", () => {
  assert.deepEqual(names(groupRides([file("accelerometer.fit"), file("Gyroscope.csv")])), [
    ["accelerometer.fit", ["accelerometer.fit"]],
    ["phone export", ["Gyroscope.csv"]],
  ]);
});

// Rows as batch.js makes them.
const ride = (name) => ({ name, files: [{ path: name }], bytes: 1 });
const done = (index, name, estimate, warnings = []) => ({
  ...queuedRow(index, ride(name)),
  state: "done",
  readBytes: 1,
  readFraction: 1,
  estimatedFraction: 1,
  info: { source_name: name, format: "canonical_csv", samples: 1000, duration_s: 9.99, warnings },
  estimate,
});
const est = (status, rpy, extra = {}) => ({
  status,
  reasons: status === "calibrated" ? [] : ["no braking seen yet"],
  roll_pitch_yaw_deg: rpy,
  orientation_uncertainty_deg: rpy ? 0.4 : null,
  acc_bias_sf_mps2: [0.1, -0.2, 0.05],
  acc_bias_known: [true, true, false],
  gyro_bias_sf_dps: [0.5, 0, -0.25],
  warnings: [{ code: "w", message: "estimator warning", count: 1 }],
  ...extra,
});
const rows = [
  done(0, "b.csv", est("orientation_found", [1, 20, 90])),
  {
    index: 1,
    ride: ride('broken, "quoted".csv'),
    state: "error",
    readBytes: 1,
    estimatedFraction: 1,
    error: 'broken.csv: line 2, column 2: "abc" is not a number',
    info: null,
    estimate: null,
    timings: null,
  },
  done(2, "a.csv", est("calibrated", [-3, 5, 180], { orientation_bound_95_deg: 1.2 }), [
    { code: "r", message: "read warning", count: 4 },
  ]),
  done(3, "c.csv", est("uncalibrated", null)),
];
const order = (key, dir) =>
  [...rows].sort((a, b) => compareRows(a, b, key, dir)).map((r) => r.index);

test("rows sort by number, by text and by status; unknown values last both ways", () => {
  assert.deepEqual(order("yaw_deg", 1), [0, 2, 1, 3]);
  assert.deepEqual(order("yaw_deg", -1), [2, 0, 1, 3]);
  assert.deepEqual(order("ride", 1), [2, 0, 1, 3]);
  assert.deepEqual(order("status", 1), [2, 0, 3, 1]);
  assert.deepEqual(order("bound_deg", 1), [0, 2, 1, 3]); // 0.4 (1σ) before 1.2 (95 %), unknown last
});

test("the bound column takes the 95 % bound when given, else the 1σ uncertainty", () => {
  assert.deepEqual(orientationBound(rows[2].estimate), { deg: 1.2, kind: "95 %" });
  assert.deepEqual(orientationBound(rows[0].estimate), { deg: 0.4, kind: "1σ" });
  assert.deepEqual(orientationBound(null), { deg: null, kind: "" });
});

test("CSV export: a header with units, one line per row, quoting where needed", () => {
  const lines = rowsCsv(rows).trimEnd().split("\n");
  assert.equal(lines.length, 5);
  const head = lines[0].split(",");
  assert.deepEqual(head.slice(0, 7), [
    "file",
    "status",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "orientation_bound_95_deg",
    "orientation_uncertainty_deg",
  ]);
  const cell = (line, name) => line.split(",")[head.indexOf(name)];
  assert.equal(cell(lines[1], "yaw_deg"), "90");
  assert.equal(cell(lines[1], "acc_bias_sf_y_mps2"), "-0.2");
  assert.equal(cell(lines[1], "acc_bias_sf_z_mps2"), ""); // acc_bias_known false: empty
  assert.equal(cell(lines[1], "warnings"), "1");
  assert.equal(cell(lines[3], "warnings"), "2");
  assert.equal(cell(lines[3], "orientation_bound_95_deg"), "1.2");
  assert.ok(lines[2].startsWith('"broken, ""quoted"".csv",error,'), lines[2]);
  assert.ok(lines[2].endsWith('"broken.csv: line 2, column 2: ""abc"" is not a number"'), lines[2]);
});

test("JSON export: the estimate with read warnings first and input, or {file, error}", () => {
  const out = JSON.parse(rowsJson(rows));
  assert.equal(out.length, 4);
  assert.equal(out[2].status, "calibrated");
  assert.deepEqual(
    out[2].warnings.map((w) => w.message),
    ["read warning", "estimator warning"],
  );
  assert.deepEqual(out[2].input, {
    file: "a.csv",
    format: "canonical_csv",
    samples: 1000,
    duration_s: 9.99,
  });
  assert.deepEqual(out[2].files, ["a.csv"]);
  assert.deepEqual(out[1], {
    file: 'broken, "quoted".csv',
    files: ['broken, "quoted".csv'],
    error: { message: rows[1].error },
  });
});
