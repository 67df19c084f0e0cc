// Checks that two estimate JSON files (`veloframe estimate --json`, the npm package's
// `estimator.estimate()`) give the same status, samples and rotation to a tolerance.
// Run: node scripts/same-rotation.mjs CLI.json PACKAGE.json TOLERANCE
import { readFileSync } from "node:fs";

const [cliPath, packagePath, toleranceText] = process.argv.slice(2);
const tolerance = Number(toleranceText);
const cli = JSON.parse(readFileSync(cliPath, "utf8"));
const pkg = JSON.parse(readFileSync(packagePath, "utf8"));
const fail = (message) => {
  console.error(`same-rotation: ${message}`);
  process.exit(1);
};
if (!(tolerance >= 0)) fail(`tolerance ${toleranceText} is not a number`);
if (!cli.rotation_sf_to_bf) fail(`the CLI found no rotation (${cli.status}): pick a longer ride`);
if (!pkg.rotation_sf_to_bf) fail(`the package found no rotation (${pkg.status})`);
for (const key of ["status", "samples_seen", "mode", "method"]) {
  if (cli[key] !== pkg[key]) fail(`${key}: CLI ${cli[key]}, package ${pkg[key]}`);
}
let worst = 0;
cli.rotation_sf_to_bf.forEach((row, i) =>
  row.forEach((value, j) => {
    worst = Math.max(worst, Math.abs(value - pkg.rotation_sf_to_bf[i][j]));
  }),
);
if (!(worst <= tolerance)) fail(`rotation differs by ${worst}, more than ${tolerance}`);
console.log(
  `same rotation: largest difference ${worst} (tolerance ${tolerance}), status ${cli.status}`,
);
