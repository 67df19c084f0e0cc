// Benchmark (not a test): CPU time of `Session.read` (the wasm reader: parse + columns) on a
// simulated 1-hour ride of canonical CSV, in Node with the page's wasm build, median and best of 7.
// CPU time (process.cpuUsage) rather than wall clock, so a busy machine does not hide the cost.
// Run: node www/tests/bench-read-cpu.mjs [minutes=60] [pkg dir=www/pkg]
import { readFileSync } from "node:fs";
import { resolve } from "node:path";
import { WWW } from "./harness.mjs";

const minutes = Number(process.argv[2] ?? 60);
const pkg = resolve(process.argv[3] ?? resolve(WWW, "pkg", "wasm-full"));
const vf = await import(resolve(pkg, "veloframe.js"));
vf.initSync({ module: readFileSync(resolve(pkg, "veloframe_bg.wasm")) });
const sim = vf.Session.simulate("commute_hills", 1n, minutes * 60);
const csv = new Uint8Array(Buffer.from(sim.rideCsv()));
sim.free();
const cpuMs = [];
for (let run = 0; run < 7; run++) {
  const before = process.cpuUsage();
  const session = vf.Session.read(["ride.csv"], [csv]);
  const used = process.cpuUsage(before);
  cpuMs.push((used.user + used.system) / 1000);
  session.free();
}
cpuMs.sort((a, b) => a - b);
const mb = csv.length / 1e6;
console.log(
  `Session.read of ${mb.toFixed(1)} MB (${minutes} min): CPU median ${cpuMs[3].toFixed(0)} ms, ` +
    `best ${cpuMs[0].toFixed(0)} ms (${(mb / (cpuMs[0] / 1000)).toFixed(0)} MB per CPU-second)`,
);
