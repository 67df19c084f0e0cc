// A TypeScript consumer of the package: `tsc --noEmit` on it (scripts/test.sh package) checks that
// the shipped declarations describe the API as the README shows it.
import {
  applyCalibration,
  Estimator,
  init,
  readRide,
  type Columns,
  type Estimate,
} from "veloframe";
import { scenarioNames, simulateRide } from "veloframe/full";

export async function check(file: File): Promise<string> {
  await init();
  const ride = await readRide([file]);
  const estimator = new Estimator({ method: "robust" });
  const seen: number = estimator.push(ride.columns);
  const estimate: Estimate = estimator.estimate();
  if (estimate.rotation_sf_to_bf === null) return `${seen} samples: ${estimate.reasons.join("; ")}`;
  const bike: Columns = applyCalibration(estimator.calibration(ride.source_name), ride.columns);
  estimator.reset();
  estimator.free();
  new Estimator().free(); // settings are optional
  return `${estimate.status}, mean bike-frame z ${bike.acc_z_mps2.reduce((a, b) => a + b, 0) / seen}`;
}

export function demo(): number {
  const ride = simulateRide(scenarioNames()[0], 1n, 60);
  return ride.columns.time_s.length;
}
