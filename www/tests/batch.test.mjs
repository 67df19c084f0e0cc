// Browser tests of the batch table (www/batch.js): a folder of simulated rides in headless
// Chromium → one row per ride with the status the wasm core gives in Node for the same file,
// sorting, the CSV and JSON exports, a row opening the ride's full view, a drop of several files,
// and the page answering input within 100 ms while a batch runs.
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import {
  mkdtempSync,
  writeFileSync,
  readFileSync,
  mkdirSync,
  copyFileSync,
  readdirSync,
  rmSync,
} from "node:fs";
import { tmpdir } from "node:os";
import { resolve } from "node:path";
import { launch, openPage, settled, wasm, estimateInNode, ROOT, ARTIFACTS } from "./harness.mjs";

// The page must handle input within this many milliseconds while a batch runs (issue 13).
const INPUT_DELAY_LIMIT_MS = 100;

let env;
let dir;
/** The folder's rides as the table names them, with the core's own estimate (null: unreadable). */
const expected = new Map();

before(async () => {
  const vf = await wasm();
  dir = mkdtempSync(resolve(tmpdir(), "veloframe-batch-"));
  const rides = resolve(dir, "rides");
  mkdirSync(resolve(rides, "phyphox-run"), { recursive: true });
  // Rides of different fates: long enough to find the mounting, too short, a loose mount.
  const sims = [
    ["commute-seed4.csv", "commute_hills", 4, 600],
    ["short-seed2.csv", "flat", 2, 40],
    ["loose-seed1.csv", "loose_mount", 1, 300],
    ["stop-go-seed5.csv", "stop_and_go", 5, 480],
  ];
  for (const [name, scenario, seed, duration] of sims) {
    const s = vf.Session.simulate(scenario, BigInt(seed), duration);
    const bytes = Buffer.from(s.rideCsv());
    s.free();
    writeFileSync(resolve(rides, name), bytes);
    expected.set(`rides/${name}`, estimateInNode(vf, [name], [bytes]));
  }
  writeFileSync(resolve(rides, "broken.csv"), "time_s,acc_x_mps2\n0.0,abc\n");
  expected.set("rides/broken.csv", null);
  const phyphox = resolve(ROOT, "tests/data/phyphox");
  const parts = readdirSync(phyphox).sort();
  for (const f of parts) copyFileSync(resolve(phyphox, f), resolve(rides, "phyphox-run", f));
  expected.set(
    "rides/phyphox-run/",
    estimateInNode(
      vf,
      parts.map((f) => `rides/phyphox-run/${f}`),
      parts.map((f) => readFileSync(resolve(phyphox, f))),
    ),
  );
  env = await launch();
});
after(async () => {
  await env?.close();
  if (dir) rmSync(dir, { recursive: true, force: true });
});

/** Opens the page, chooses the folder, waits for the whole table. */
async function tableOfFolder() {
  const page = await openPage(env.browser, `${env.url}?demo=0`);
  assert.equal(await settled(page), "idle");
  await page.locator("#folder").setInputFiles(resolve(dir, "rides"));
  await page.waitForFunction(() => document.body.dataset.batch === "done", null, {
    timeout: 120_000,
  });
  return page;
}

const tableRows = (page) =>
  page.evaluate(() =>
    [...document.querySelectorAll("#batch-table tbody tr")].map((tr) =>
      [...tr.cells].map((td) => td.textContent),
    ),
  );
const columnIndex = (page, key) =>
  page.evaluate(
    (key) =>
      [...document.querySelectorAll("#batch-table thead th")].findIndex(
        (th) => th.dataset.key === key,
      ),
    key,
  );

test("a folder of rides fills the table: one row per ride, the core's status, mounting and bound", async () => {
  const page = await tableOfFolder();
  const rows = await tableRows(page);
  assert.equal(rows.length, expected.size, JSON.stringify(rows.map((r) => r[0])));
  const [yaw, bound] = [await columnIndex(page, "yaw_deg"), await columnIndex(page, "bound_deg")];
  const statuses = new Set();
  for (const cells of rows) {
    const e = expected.get(cells[0]);
    assert.ok(expected.has(cells[0]), `unexpected ride ${cells[0]}`);
    const status = e ? e.status : "error";
    statuses.add(status);
    assert.equal(cells[1], status.replaceAll("_", " "), cells[0]);
    assert.equal(
      cells[yaw],
      e?.roll_pitch_yaw_deg ? e.roll_pitch_yaw_deg[2].toFixed(1) : "–",
      cells[0],
    );
    const b = e?.orientation_bound_95_deg ?? e?.orientation_uncertainty_deg;
    assert.equal(cells[bound], b != null ? b.toFixed(2) : "–", cells[0]);
    if (!e) assert.match(cells.at(-1), /broken\.csv.*line/);
  }
  assert.ok(statuses.size >= 3, `the folder should give several statuses, got ${[...statuses]}`);
  const status = await page.locator("#batch-status").textContent();
  assert.match(
    status,
    new RegExp(`${expected.size} of ${expected.size} rides analysed \\(1 could not be read\\)`),
  );
  await page.locator("#batch").screenshot({ path: resolve(ARTIFACTS, "dashboard-batch.png") });
  assert.deepEqual(page.problems, []);
  await page.context().close();
});

test("clicking a column sorts the table by it, again reverses; unknown values stay last", async () => {
  const page = await tableOfFolder();
  const yaw = await columnIndex(page, "yaw_deg");
  const yaws = async () => (await tableRows(page)).map((r) => r[yaw]);
  const known = [...expected.values()]
    .filter((e) => e?.roll_pitch_yaw_deg)
    .map((e) => e.roll_pitch_yaw_deg[2]);
  const missing = expected.size - known.length;
  const asText = (v) => v.map((x) => x.toFixed(1));
  await page.locator('#batch-table th[data-key="yaw_deg"] button').click();
  assert.deepEqual(await yaws(), [
    ...asText([...known].sort((a, b) => a - b)),
    ...Array(missing).fill("–"),
  ]);
  assert.equal(
    await page.locator('#batch-table th[data-key="yaw_deg"]').getAttribute("aria-sort"),
    "ascending",
  );
  await page.locator('#batch-table th[data-key="yaw_deg"] button').click();
  assert.deepEqual(await yaws(), [
    ...asText([...known].sort((a, b) => b - a)),
    ...Array(missing).fill("–"),
  ]);
  await page.locator('#batch-table th[data-key="ride"] button').click();
  const names = (await tableRows(page)).map((r) => r[0]);
  assert.deepEqual(
    names,
    [...names].sort((a, b) => a.localeCompare(b, "en", { numeric: true })),
  );
  await page.context().close();
});

test("the table exports as CSV and JSON, in the table's order, with the core's numbers", async () => {
  const page = await tableOfFolder();
  await page.locator('#batch-table th[data-key="status"] button').click();
  const order = (await tableRows(page)).map((r) => r[0]);
  const [csvDl] = await Promise.all([
    page.waitForEvent("download"),
    page.locator("#batch-export-csv").click(),
  ]);
  assert.equal(csvDl.suggestedFilename(), "veloframe-rides.csv");
  const lines = readFileSync(await csvDl.path(), "utf8")
    .trimEnd()
    .split("\n");
  const head = lines[0].split(",");
  assert.equal(lines.length, expected.size + 1);
  const [jsonDl] = await Promise.all([
    page.waitForEvent("download"),
    page.locator("#batch-export-json").click(),
  ]);
  const json = JSON.parse(readFileSync(await jsonDl.path(), "utf8"));
  assert.deepEqual(
    json.map((o) => o.file),
    order,
  );
  for (const [i, o] of json.entries()) {
    const e = expected.get(o.file);
    const cells = lines[i + 1].split(",");
    assert.equal(cells[0], o.file);
    if (!e) {
      assert.match(o.error.message, /broken\.csv/);
      assert.equal(cells[head.indexOf("status")], "error");
      continue;
    }
    assert.equal(o.status, e.status);
    assert.deepEqual(o.rotation_sf_to_bf, e.rotation_sf_to_bf);
    assert.deepEqual(o.acc_bias_sf_mps2, e.acc_bias_sf_mps2);
    assert.ok(o.input.samples > 0 && typeof o.input.format === "string", JSON.stringify(o.input));
    assert.equal(cells[head.indexOf("status")], e.status);
    const rollCsv = cells[head.indexOf("roll_deg")];
    assert.equal(rollCsv, e.roll_pitch_yaw_deg ? String(e.roll_pitch_yaw_deg[0]) : "");
    assert.equal(Number(cells[head.indexOf("gyro_bias_sf_z_dps")]), e.gyro_bias_sf_dps[2]);
  }
  await page.context().close();
});

test("clicking a row opens that ride's full view", async () => {
  const page = await tableOfFolder();
  const name = "rides/commute-seed4.csv";
  await page.locator("#batch-table tbody tr", { hasText: name }).click();
  await page.waitForFunction(
    (n) =>
      document.body.dataset.state === "ready" && window.veloframe.result?.info.source_name === n,
    name,
    { timeout: 60_000 },
  );
  const e = expected.get(name);
  assert.equal(await page.locator("#status-text").getAttribute("data-status"), e.status);
  assert.deepEqual(
    await page.evaluate(() => window.veloframe.result.estimate.rotation_sf_to_bf),
    e.rotation_sf_to_bf,
  );
  await page.waitForFunction(() => window.veloframe.plots.count >= 7, null, { timeout: 30_000 });
  assert.equal(await page.locator("#batch").isVisible(), true, "the table stays");
  assert.deepEqual(page.problems, []);
  await page.context().close();
});

test("several files dropped together: rides by the grouping rule, a phone export stays one ride", async () => {
  const page = await openPage(env.browser, `${env.url}?demo=0`);
  await settled(page);
  const phyphox = resolve(ROOT, "tests/data/phyphox");
  const files = [
    ...readdirSync(phyphox).map((f) => ({
      name: f,
      text: readFileSync(resolve(phyphox, f), "utf8"),
    })),
    { name: "short.csv", text: readFileSync(resolve(dir, "rides/short-seed2.csv"), "utf8") },
  ];
  const dt = await page.evaluateHandle((files) => {
    const dt = new DataTransfer();
    for (const f of files) dt.items.add(new File([f.text], f.name, { type: "text/csv" }));
    return dt;
  }, files);
  await page.dispatchEvent("#drop", "drop", { dataTransfer: dt });
  await page.waitForFunction(() => document.body.dataset.batch === "done", null, {
    timeout: 60_000,
  });
  const rows = await tableRows(page);
  assert.deepEqual(rows.map((r) => r[0]).sort(), ["phone export", "short.csv"]);
  const phone = rows.find((r) => r[0] === "phone export");
  assert.equal(phone[1], expected.get("rides/phyphox-run/").status.replaceAll("_", " "));
  await page.context().close();
});

test("the page handles input within 100 ms while a batch runs", async () => {
  const page = await openPage(env.browser, `${env.url}?demo=0`);
  await settled(page);
  // The probe: every keydown's delay from the event's time stamp to its handler, and long tasks.
  await page.evaluate(() => {
    window.probe = { delays: [], longTasks: [] };
    document
      .getElementById("seed")
      .addEventListener("keydown", (e) =>
        window.probe.delays.push(performance.now() - e.timeStamp),
      );
    new PerformanceObserver((list) => {
      for (const t of list.getEntries()) window.probe.longTasks.push(t.duration);
    }).observe({ type: "longtask" });
  });
  // A bigger folder than the others use, so the batch lasts a few seconds: the test folder's rides
  // and ten copies of its 10-minute ride.
  const folder = resolve(dir, "probe");
  mkdirSync(folder, { recursive: true });
  for (const f of readdirSync(resolve(dir, "rides"))) {
    if (f.endsWith(".csv")) copyFileSync(resolve(dir, "rides", f), resolve(folder, f));
  }
  for (let i = 0; i < 10; i++) {
    copyFileSync(resolve(dir, "rides/commute-seed4.csv"), resolve(folder, `copy-${i}.csv`));
  }
  await page.locator("#folder").setInputFiles(folder);
  await page.locator("#seed").focus();
  let presses = 0;
  while ((await page.evaluate(() => document.body.dataset.batch)) !== "done") {
    await page.keyboard.press(presses % 2 ? "ArrowUp" : "ArrowDown");
    presses++;
    await page.waitForTimeout(20);
  }
  const probe = await page.evaluate(() => window.probe);
  assert.ok(
    probe.delays.length >= 5,
    `only ${probe.delays.length} key presses landed during the batch`,
  );
  const worstDelay = Math.max(...probe.delays);
  const worstTask = Math.max(0, ...probe.longTasks);
  console.log(
    `responsiveness: ${probe.delays.length} key presses, worst input delay ${worstDelay.toFixed(1)} ms, longest main-thread task ${worstTask.toFixed(0)} ms (${probe.longTasks.length} over 50 ms)`,
  );
  assert.ok(worstDelay < INPUT_DELAY_LIMIT_MS, `input waited ${worstDelay.toFixed(1)} ms`);
  // Long tasks are reported, not asserted: their wall-clock length on this shared machine measures
  // the other processes' load as much as the page (the input delay above is the requirement).
  await page.context().close();
});

test("Cancel rides stops the batch: unfinished rows say cancelled, and the next batch runs", async () => {
  const page = await openPage(env.browser, `${env.url}?demo=0`);
  await settled(page);
  const folder = resolve(dir, "cancel");
  mkdirSync(folder, { recursive: true });
  for (let i = 0; i < 12; i++) {
    copyFileSync(resolve(dir, "rides/commute-seed4.csv"), resolve(folder, `copy-${i}.csv`));
  }
  await page.locator("#folder").setInputFiles(folder);
  await page.waitForFunction(() => document.body.dataset.batch === "running");
  await page.locator("#batch-cancel").click();
  await page.waitForFunction(() => document.body.dataset.batch === "cancelled");
  const statuses = (await tableRows(page)).map((r) => r[1]);
  assert.ok(statuses.includes("cancelled"), statuses.join(", "));
  assert.match(await page.locator("#batch-status").textContent(), /^Cancelled/);
  assert.equal(await page.locator("#batch-cancel").isDisabled(), true);
  await page.locator("#folder").setInputFiles(resolve(dir, "rides"));
  await page.waitForFunction(() => document.body.dataset.batch === "done", null, {
    timeout: 120_000,
  });
  assert.equal((await tableRows(page)).length, expected.size);
  assert.deepEqual(page.problems, []);
  await page.context().close();
});

test("a long table draws only the rows in view: scrolling, the keyboard, sorting and updates reach every row", async () => {
  const page = await openPage(env.browser, `${env.url}?demo=0`);
  await settled(page);
  const count = 500;
  // The table alone, with queued rows (a folder of 500 rides would take minutes).
  await page.evaluate(async (count) => {
    const { queuedRow } = await import("./batch-rows.js");
    const b = window.veloframe.batch;
    b.rows = Array.from({ length: count }, (_, index) =>
      queuedRow(index, {
        name: `big/ride-${String(index).padStart(3, "0")}.csv`,
        files: [],
        bytes: 1e6,
      }),
    );
    b.section.hidden = false;
    b.table.show(b.rows);
  }, count);
  const frames = () =>
    page.evaluate(
      () => new Promise((ok) => requestAnimationFrame(() => requestAnimationFrame(ok))),
    );
  const drawn = () =>
    page.evaluate(() =>
      [...document.querySelectorAll("#batch-table tbody tr:not(.spacer)")].map((tr) => ({
        name: tr.cells[0].textContent,
        status: tr.cells[1].textContent,
        at: Number(tr.getAttribute("aria-rowindex")),
      })),
    );
  await frames();
  let rows = await drawn();
  assert.ok(rows.length >= 15 && rows.length <= 60, `${rows.length} rows drawn`);
  assert.deepEqual(rows.slice(0, 2), [
    { name: "big/ride-000.csv", status: "queued", at: 2 },
    { name: "big/ride-001.csv", status: "queued", at: 3 },
  ]);
  const box = await page.evaluate(() => {
    const t = document.getElementById("batch-table");
    const row = t.tBodies[0].rows[0].getBoundingClientRect().height;
    return {
      row,
      body: t.tBodies[0].getBoundingClientRect().height,
      count: t.getAttribute("aria-rowcount"),
    };
  });
  assert.equal(box.count, String(count + 1));
  assert.ok(Math.abs(box.body - count * box.row) < 2 * box.row, JSON.stringify(box));
  // Scrolled to the bottom: the last rows are drawn where they belong.
  await page.evaluate(() => {
    const view = document.querySelector("#batch .table-wrap");
    view.scrollTop = view.scrollHeight;
  });
  await frames();
  rows = await drawn();
  assert.deepEqual(rows.at(-1), { name: "big/ride-499.csv", status: "queued", at: count + 1 });
  assert.ok(rows.length <= 60, `${rows.length} rows drawn`);
  // A row changed out of view shows its new state once it is drawn.
  await page.evaluate(() => {
    const b = window.veloframe.batch;
    b.rows[0].state = "cancelled";
    b.table.update(b.rows[0]);
    b.table.flush();
  });
  // The keyboard walks past the drawn rows: Home, ArrowDown, End, ArrowUp.
  await page.locator("#batch-table tbody tr:not(.spacer)").last().focus();
  const focused = () => page.evaluate(() => document.activeElement?.cells?.[0]?.textContent);
  await page.keyboard.press("Home");
  assert.equal(await focused(), "big/ride-000.csv");
  rows = await drawn();
  assert.equal(rows[0].status, "cancelled");
  for (let i = 0; i < 40; i++) await page.keyboard.press("ArrowDown");
  assert.equal(await focused(), "big/ride-040.csv");
  await page.keyboard.press("End");
  assert.equal(await focused(), "big/ride-499.csv");
  await page.keyboard.press("ArrowUp");
  assert.equal(await focused(), "big/ride-498.csv");
  // A page of rows at a time; the focus stays on a drawn row.
  await page.keyboard.press("PageUp");
  const up = Number((await focused())?.match(/ride-(\d+)/)?.[1]);
  assert.ok(up >= 498 - 20 && up <= 498 - 5, `PageUp from row 498 went to ${up}`);
  await page.keyboard.press("PageDown");
  assert.equal(await focused(), "big/ride-498.csv");
  // Scrolled away from the focused row (the wheel, the scroll bar): the box takes the focus, so
  // the keys still scroll the table, not the page.
  await page.evaluate(() => (document.querySelector("#batch .table-wrap").scrollTop = 0));
  await frames();
  assert.equal(await page.evaluate(() => document.activeElement?.className), "table-wrap");
  // Shorter rows (a smaller font): the table measures them again, and wherever the box is
  // scrolled to, what shows in it are drawn rows, not a spacer's blank (with the old height the
  // drawn rows would end above the box's bottom).
  await page.evaluate(() => {
    document.getElementById("batch-table").style.fontSize = "0.45rem";
    window.dispatchEvent(new Event("resize"));
  });
  await frames();
  for (const at of [0.25, 0.5, 0.9]) {
    const seen = await page.evaluate(async (at) => {
      const view = document.querySelector("#batch .table-wrap");
      view.scrollTop = at * (view.scrollHeight - view.clientHeight);
      await new Promise((ok) => requestAnimationFrame(() => requestAnimationFrame(ok)));
      const box = view.getBoundingClientRect();
      return [0.3, 0.6, 0.95].map((y) => {
        const tr = document
          .elementFromPoint(box.left + 30, box.top + y * box.height)
          ?.closest("tr");
        return tr ? tr.className || "row" : "nothing";
      });
    }, at);
    assert.deepEqual(seen, ["row", "row", "row"], `scrolled to ${at} of the table`);
  }
  await page.evaluate(() => (document.getElementById("batch-table").style.fontSize = ""));
  // Sorting reorders all rows, not only the drawn ones.
  await page.locator('#batch-table th[data-key="ride"] button').click();
  await page.locator('#batch-table th[data-key="ride"] button').click();
  await page.evaluate(() => (document.querySelector("#batch .table-wrap").scrollTop = 0));
  await frames();
  rows = await drawn();
  assert.deepEqual(
    rows.slice(0, 2).map((r) => r.name),
    ["big/ride-499.csv", "big/ride-498.csv"],
  );
  assert.deepEqual(page.problems, []);
  await page.context().close();
});
