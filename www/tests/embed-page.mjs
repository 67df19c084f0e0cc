// Opens the Vite build of examples/embed/index.html in headless Chromium, drops a ride file on it
// and checks that the page shows the status and angles `veloframe estimate --json` gives.
// Run by scripts/test.sh package: node www/tests/embed-page.mjs DIST_DIR RIDE.csv CLI.json
import { readFileSync } from "node:fs";
import { basename, resolve } from "node:path";
import { chromium } from "playwright-core";
import { startServer } from "../../scripts/serve.mjs";
import { ARGS, CHROMIUM } from "./harness.mjs";

const [dist, ridePath, cliPath] = process.argv.slice(2);
const cli = JSON.parse(readFileSync(cliPath, "utf8"));
const server = await startServer(resolve(dist), 0);
const browser = await chromium.launch({ executablePath: CHROMIUM, args: ARGS });
try {
  const page = await browser.newPage();
  const problems = [];
  page.on("pageerror", (e) => problems.push(String(e)));
  await page.goto(`http://127.0.0.1:${server.address().port}/`);
  const csv = readFileSync(ridePath, "utf8");
  await page.evaluate(
    ([text, name]) => {
      const data = new DataTransfer();
      data.items.add(new File([text], name, { type: "text/csv" }));
      const drop = document.getElementById("drop");
      drop.dispatchEvent(
        new DragEvent("drop", { dataTransfer: data, bubbles: true, cancelable: true }),
      );
    },
    [csv, basename(ridePath)],
  );
  await page.waitForFunction(() => document.getElementById("out").textContent !== "", null, {
    timeout: 60_000,
  });
  const text = await page.locator("#out").textContent();
  if (problems.length) throw new Error(`page errors: ${problems.join("; ")}`);
  if (!text.startsWith("{")) throw new Error(`the page says: ${text}`);
  const shown = JSON.parse(text);
  if (shown.status !== cli.status) throw new Error(`status ${shown.status}, CLI ${cli.status}`);
  const worst = Math.max(
    ...shown.roll_pitch_yaw_deg.map((v, k) => Math.abs(v - cli.roll_pitch_yaw_deg[k])),
  );
  if (!(worst <= 1e-9)) throw new Error(`angles differ by ${worst}°: ${text}`);
  console.log(`embed page: ${shown.file} ${shown.status}, angles within ${worst}° of the CLI's`);
} finally {
  await browser.close();
  server.close();
}
