// @ts-check
// A folder of rides: every ride goes to a pool of workers (worker.js, "files" with summary: true:
// the worker reads the File itself, estimates, and keeps nothing), its row in the table fills in
// as the answer arrives, progress shows bytes read and rides done, and the table exports as CSV
// or JSON. The page's own worker (the single-ride view) is not used here.
import { WorkerPool } from "./pool.js";
import { BatchTable, REDRAW_EVERY_MS } from "./batch-table.js";
import { queuedRow, rowsCsv, rowsJson } from "./batch-rows.js";

/** At most this many workers, whatever the core count (each holds one ride in memory). */
export const MAX_WORKERS = 8;

/** @typedef {import("./batch-rows.js").Row} Row */
/** @typedef {import("./rides.js").Ride} Ride */

const MB = 1e6;

/**
 * Rides whose size is read per task while a batch starts: a File's first size read is a round
 * trip to the browser (0.5–0.9 ms a file in Chromium), so 100 rides in one task held the page's
 * thread for 55–87 ms.
 */
export const SIZES_PER_TASK = 10;

export class Batch {
  /**
   * @param {{ section: HTMLElement, settings: () => object, onOpen: (ride: Ride) => void,
   *   download: (blob: Blob, name: string) => void }} options
   */
  constructor({ section, settings, onOpen, download }) {
    this.section = section;
    this.settings = settings;
    this.download = download;
    const $ = (/** @type {string} */ id) => /** @type {any} */ (section.querySelector(`#${id}`));
    this.bar = $("batch-progress");
    this.status = $("batch-status");
    this.cancelButton = $("batch-cancel");
    this.exportButtons = [$("batch-export-csv"), $("batch-export-json")];
    this.table = new BatchTable($("batch-table"), (row) => onOpen(row.ride));
    /** @type {Row[]} */
    this.rows = [];
    /** @type {WorkerPool | null} */
    this.pool = null;
    this.workers = 0;
    this.startedAt = 0;
    /** Rows (from the first) whose ride's size is read; the total shows once all are. */
    this.sized = 0;
    /** Milliseconds from the drop to the whole table filled and drawn (null while running). */
    this.doneMs = /** @type {number | null} */ (null);
    this.statusFrame = 0;
    this.cancelButton.addEventListener("click", () => this.cancel());
    this.exportButtons[0].addEventListener("click", () => this.save("csv"));
    this.exportButtons[1].addEventListener("click", () => this.save("json"));
  }

  /**
   * Analyses the rides; resolves when every row has its answer (or the batch was cancelled).
   * @param {Ride[]} rides
   * @param {number} [startedAt] when the drop happened (performance.now()), for `doneMs`
   */
  async run(rides, startedAt = performance.now()) {
    this.cancel();
    this.startedAt = startedAt;
    this.doneMs = null;
    this.rows = rides.map((ride, index) => queuedRow(index, ride));
    this.section.hidden = false;
    this.table.show(this.rows);
    this.setRunning(true);
    this.workers = Math.min(navigator.hardwareConcurrency || 2, rides.length, MAX_WORKERS);
    const pool = new WorkerPool(new URL("./worker.js", import.meta.url), this.workers);
    this.pool = pool;
    const settings = this.settings();
    const analysed = Promise.all(this.rows.map((row) => this.analyse(pool, row, settings)));
    this.readSizes(pool);
    await analysed;
    if (this.pool !== pool) return; // cancelled, or a newer batch
    pool.terminate();
    this.pool = null;
    this.table.flush();
    await new Promise((ok) => requestAnimationFrame(() => requestAnimationFrame(ok)));
    this.doneMs = performance.now() - this.startedAt;
    this.setRunning(false);
    this.showStatus();
  }

  /** Reads the rides' sizes, SIZES_PER_TASK per task, while `pool`'s batch runs. @param {WorkerPool} pool */
  async readSizes(pool) {
    this.sized = 0;
    while (this.pool === pool && this.sized < this.rows.length) {
      const end = Math.min(this.rows.length, this.sized + SIZES_PER_TASK);
      for (; this.sized < end; this.sized++) void this.rows[this.sized].ride.bytes;
      await new Promise((ok) => setTimeout(ok, 0));
    }
    this.scheduleStatus();
  }

  /** @param {WorkerPool} pool @param {Row} row @param {object} settings */
  async analyse(pool, row, settings) {
    const files = row.ride.files.map((f) => ({ name: f.path, bytes: f.file }));
    try {
      const msg = await pool.run("files", { files, settings, summary: true }, (p) =>
        this.progress(row, p),
      );
      Object.assign(row, {
        state: "done",
        info: msg.info,
        estimate: msg.estimate,
        timings: msg.timings,
        readBytes: row.ride.bytes,
        readFraction: 1,
        estimatedFraction: 1,
      });
    } catch (e) {
      if (/** @type {any} */ (e).cancelled) return;
      Object.assign(row, {
        state: "error",
        error: String(/** @type {any} */ (e)?.message ?? e),
        readBytes: row.ride.bytes,
        readFraction: 1,
        estimatedFraction: 1,
      });
    }
    this.table.update(row);
    this.scheduleStatus();
  }

  /** A progress message from the worker analysing this row. @param {Row} row */
  progress(row, msg) {
    const before = row.state;
    if (msg.phase === "reading") {
      row.state = "reading";
      if (msg.unit === "bytes") {
        row.readBytes = msg.done;
        row.readFraction = msg.total > 0 ? msg.done / msg.total : 0;
      }
    } else if (msg.phase === "estimating") {
      row.state = "estimating";
      row.readBytes = row.ride.bytes;
      row.readFraction = 1;
      row.estimatedFraction = msg.total > 0 ? msg.done / msg.total : 0;
    }
    if (row.state !== before) this.table.update(row);
    this.scheduleStatus();
  }

  scheduleStatus() {
    if (!this.statusFrame) {
      this.statusFrame = 1;
      setTimeout(() => {
        this.statusFrame = 0;
        this.showStatus();
      }, REDRAW_EVERY_MS);
    }
  }

  /** Bytes read of all (once all sizes are read), rides finished of all, on the bar and in words. */
  showStatus() {
    const rows = this.rows;
    const readBytes = rows.reduce((n, r) => n + r.readBytes, 0);
    const finished = rows.filter((r) => ["done", "error"].includes(r.state)).length;
    const failed = rows.filter((r) => r.state === "error").length;
    this.bar.max = Math.max(1, 2 * rows.length);
    this.bar.value = rows.reduce((n, r) => n + r.readFraction + r.estimatedFraction, 0);
    const of =
      this.sized === rows.length
        ? ` of ${(rows.reduce((n, r) => n + r.ride.bytes, 0) / MB).toFixed(1)}`
        : "";
    const mb = `${(readBytes / MB).toFixed(1)}${of} MB read`;
    const done = `${finished} of ${rows.length} rides analysed${failed ? ` (${failed} could not be read)` : ""}`;
    const cancelled = rows.some((r) => r.state === "cancelled");
    this.status.textContent =
      this.doneMs != null
        ? `${done} in ${(this.doneMs / 1000).toFixed(2)} s with ${this.workers} workers. Click a row for its full view.`
        : cancelled
          ? `Cancelled: ${done}.`
          : `Analysing with ${this.workers} workers: ${mb}, ${done}…`;
  }

  /** @param {boolean} running */
  setRunning(running) {
    document.body.dataset.batch = running
      ? "running"
      : this.rows.some((r) => r.state === "cancelled")
        ? "cancelled"
        : "done";
    this.cancelButton.disabled = !running;
    for (const b of this.exportButtons) b.disabled = running || !this.rows.length;
  }

  /** Stops a running batch: its workers end, rows not finished say "cancelled". */
  cancel() {
    if (!this.pool) return;
    const pool = this.pool;
    this.pool = null;
    for (const row of this.rows)
      if (!["done", "error"].includes(row.state)) row.state = "cancelled";
    pool.terminate();
    for (const row of this.rows) this.table.update(row);
    this.table.flush();
    this.setRunning(false);
    this.showStatus();
  }

  /** Downloads the table, in its current order. @param {"csv"|"json"} what */
  save(what) {
    const rows = this.table.ordered();
    const blob =
      what === "csv"
        ? new Blob([rowsCsv(rows)], { type: "text/csv" })
        : new Blob([rowsJson(rows)], { type: "application/json" });
    this.download(blob, `veloframe-rides.${what}`);
  }
}
