// Estimator speed of the package's two wasm modules in Node: reads a ride file once, then pushes
// it into a fresh `Estimator` of `veloframe` (built for size) and of `veloframe/full` (built for
// speed), three times each, and prints samples per second.
// Run (in a folder where the package is installed): node bench.mjs RIDE.csv
import { readFileSync } from "node:fs";
import { basename } from "node:path";

const path = process.argv[2];
if (!path) {
  console.error("usage: node bench.mjs RIDE.csv");
  process.exit(2);
}
const bytes = readFileSync(path);
for (const entry of ["veloframe", "veloframe/full"]) {
  const { Estimator, readRide } = await import(entry);
  let t = performance.now();
  const ride = await readRide([{ name: basename(path), bytes }]);
  const readMs = performance.now() - t;
  const estimator = new Estimator();
  const runs = [];
  for (let k = 0; k < 3; k++) {
    estimator.reset();
    t = performance.now();
    estimator.push(ride.columns);
    runs.push(performance.now() - t);
  }
  const rate = (ms) => (ride.samples / ms / 1000).toFixed(2);
  console.log(
    `${entry}: read ${ride.samples} samples in ${readMs.toFixed(0)} ms; push ` +
      runs.map((ms) => `${ms.toFixed(0)} ms (${rate(ms)} M samples/s)`).join(", "),
  );
}
