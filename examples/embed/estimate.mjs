// Estimates the mounting from a ride file with the veloframe package in Node and prints the
// estimate as one JSON object (the keys of `veloframe estimate RIDE --json` but `input`).
// Run: node estimate.mjs RIDE.csv [SETTINGS.json]
import { readFileSync } from "node:fs";
import { basename } from "node:path";
import { Estimator, readRide } from "veloframe";

const [path, settingsPath] = process.argv.slice(2);
if (!path) {
  console.error("usage: node estimate.mjs RIDE [SETTINGS.json]");
  process.exit(2);
}
try {
  const ride = await readRide([{ name: basename(path), bytes: readFileSync(path) }]);
  const settings = settingsPath ? JSON.parse(readFileSync(settingsPath, "utf8")) : undefined;
  const estimator = new Estimator(settings);
  estimator.push(ride.columns);
  console.log(JSON.stringify(estimator.estimate()));
} catch (error) {
  console.error(`error: ${error.message}`);
  process.exit(1);
}
