// @ts-check
// The batch table on the page: one row per ride, one header button per column (click sorts by it,
// again reverses), rows updated in place as results arrive (at most every REDRAW_EVERY_MS), and
// a click or Enter on a finished row opens that ride's full view.
import { COLUMNS, compareRows, orientationBound, rowStatus, allWarnings } from "./batch-rows.js";

/** @typedef {import("./batch-rows.js").Row} Row */

/**
 * Rows changed since the last redraw are written at most this often: each redraw lays the whole
 * table out again, and the page's thread shares the cores with the workers.
 */
export const REDRAW_EVERY_MS = 250;

/** A number to `digits` decimals, without a "-0" for a small negative value. */
const fixed = (v, digits) =>
  Number(v)
    .toFixed(digits)
    .replace(/^-(0\.?0*)$/, "$1");

export class BatchTable {
  /**
   * @param {HTMLTableElement} table
   * @param {(row: Row) => void} onOpen
   */
  constructor(table, onOpen) {
    this.table = table;
    this.onOpen = onOpen;
    /** @type {Row[]} */
    this.rows = [];
    /** @type {Map<Row, HTMLTableRowElement>} */
    this.trs = new Map();
    /** @type {Set<Row>} */
    this.dirty = new Set();
    this.sortKey = "";
    this.direction = 1;
    this.frame = 0;
    this.buildHead();
  }

  buildHead() {
    const tr = document.createElement("tr");
    for (const col of COLUMNS) {
      const th = document.createElement("th");
      th.scope = "col";
      th.dataset.key = col.key;
      const b = Object.assign(document.createElement("button"), {
        type: "button",
        textContent: col.label,
        className: "sort",
      });
      if (col.title) b.title = col.title;
      b.addEventListener("click", () => this.sortBy(col.key));
      th.append(b);
      tr.append(th);
    }
    this.table.tHead?.replaceChildren(tr);
  }

  /** Shows a new set of rows (all queued). @param {Row[]} rows */
  show(rows) {
    this.rows = rows;
    this.trs.clear();
    this.dirty.clear();
    for (const row of rows) this.trs.set(row, this.makeRow(row));
    this.renderOrder();
  }

  /** @param {Row} row */
  makeRow(row) {
    const tr = document.createElement("tr");
    tr.tabIndex = 0;
    for (const col of COLUMNS) {
      const td = document.createElement("td");
      if (col.digits != null) td.className = "num";
      tr.append(td);
    }
    const open = () => {
      if (["done", "error"].includes(row.state)) this.onOpen(row);
    };
    tr.addEventListener("click", open);
    tr.addEventListener("keydown", (ev) => {
      if (ev.key === "Enter" || ev.key === " ") {
        ev.preventDefault();
        open();
      } else if (ev.key === "ArrowDown")
        /** @type {HTMLElement | null} */ (tr.nextElementSibling)?.focus();
      else if (ev.key === "ArrowUp")
        /** @type {HTMLElement | null} */ (tr.previousElementSibling)?.focus();
    });
    this.fill(row, tr);
    return tr;
  }

  /** Writes a row's cells. @param {Row} row @param {HTMLTableRowElement} tr */
  fill(row, tr) {
    const status = rowStatus(row);
    tr.dataset.status = status;
    tr.dataset.index = String(row.index);
    COLUMNS.forEach((col, i) => {
      const td = tr.cells[i];
      const v = col.value(row);
      td.textContent =
        v == null || v === "" ? "–" : col.digits != null ? fixed(v, col.digits) : String(v);
      if (col.key === "status") td.textContent = status.replaceAll("_", " ");
      if (col.key === "ride" || col.key === "note") td.title = td.textContent ?? ""; // one line; all on hover
      if (col.key === "bound_deg" && v != null) td.title = orientationBound(row.estimate).kind;
      if (col.key === "warnings" && row.state === "done")
        td.title = allWarnings(row)
          .map((w) => w.message ?? String(w))
          .join("\n");
    });
  }

  /** Marks a row changed; the table catches up within REDRAW_EVERY_MS. @param {Row} row */
  update(row) {
    this.dirty.add(row);
    if (!this.frame) {
      this.frame = 1;
      setTimeout(() => requestAnimationFrame(() => this.flush()), REDRAW_EVERY_MS);
    }
  }

  flush() {
    this.frame = 0;
    for (const row of this.dirty) {
      const tr = this.trs.get(row);
      if (tr) this.fill(row, tr);
    }
    this.dirty.clear();
    if (this.sortKey) this.renderOrder();
  }

  /** @param {string} key */
  sortBy(key) {
    this.direction = this.sortKey === key ? -this.direction : 1;
    this.sortKey = key;
    for (const th of this.table.tHead?.rows[0]?.cells ?? []) {
      if (th.dataset.key === key)
        th.setAttribute("aria-sort", this.direction > 0 ? "ascending" : "descending");
      else th.removeAttribute("aria-sort");
    }
    this.renderOrder();
  }

  /** The rows in the order shown. */
  ordered() {
    if (!this.sortKey) return [...this.rows];
    return [...this.rows].sort((a, b) => compareRows(a, b, this.sortKey, this.direction));
  }

  renderOrder() {
    const body = this.table.tBodies[0];
    const trs = this.ordered().map((r) => /** @type {HTMLTableRowElement} */ (this.trs.get(r)));
    const same = trs.length === body.rows.length && trs.every((tr, i) => body.rows[i] === tr);
    if (!same) body.replaceChildren(...trs);
  }
}
