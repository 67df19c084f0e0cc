// @ts-check
// The batch table on the page: one row per ride, one header button per column (click sorts by it,
// again reverses), rows updated in place as results arrive (at most every REDRAW_EVERY_MS), and
// a click or Enter on a finished row opens that ride's full view.
//
// Only the rows in view (and OVERSCAN_ROWS either side) are in the DOM; a spacer row above and
// below stands for the others, so scrolling is as with every row there. Laying out the rows is
// what costs: 100 rows took 45–83 ms of style and layout in Chromium on an idle page, one frame of
// 255–309 ms when a 100-ride folder arrived on a loaded machine (docs/dashboard.md).
import { COLUMNS, compareRows, orientationBound, rowStatus, allWarnings } from "./batch-rows.js";

/** @typedef {import("./batch-rows.js").Row} Row */

/**
 * Rows changed since the last redraw are written at most this often: each redraw lays the shown
 * rows out again, and the page's thread shares the cores with the workers.
 */
export const REDRAW_EVERY_MS = 250;

/** Rows kept in the DOM above and below the ones in view, so a quick scroll meets drawn rows. */
export const OVERSCAN_ROWS = 10;

/** A row's height, px, until the first drawn row is measured (the stylesheet's usual row). */
const ESTIMATED_ROW_PX = 29;

/** A number to `digits` decimals, without a "-0" for a small negative value. */
const fixed = (v, digits) =>
  Number(v)
    .toFixed(digits)
    .replace(/^-(0\.?0*)$/, "$1");

/** A row standing for the rows not drawn above or below (hidden from assistive technology). */
function spacerRow() {
  const tr = document.createElement("tr");
  tr.className = "spacer";
  tr.setAttribute("aria-hidden", "true");
  const td = document.createElement("td");
  td.colSpan = COLUMNS.length;
  tr.append(td);
  return tr;
}

/**
 * Makes `body`'s rows `wanted`, in order, leaving the rows that stay where they are (a row taken
 * out and put back would lose the keyboard focus, e.g. while the arrow keys scroll the table).
 * `sizeSpacers` runs after the new rows are in and before the old ones go, so the content is
 * never shorter than it ends up and the box's scroll position is never clamped on the way.
 * @param {HTMLTableSectionElement} body @param {HTMLTableRowElement[]} wanted
 * @param {() => void} sizeSpacers
 */
function placeRows(body, wanted, sizeSpacers) {
  const keep = new Set(wanted);
  let next = body.firstElementChild;
  for (const tr of wanted) {
    while (next && !keep.has(/** @type {HTMLTableRowElement} */ (next)))
      next = next.nextElementSibling;
    if (tr === next) next = next.nextElementSibling;
    else body.insertBefore(tr, next);
  }
  sizeSpacers();
  for (const tr of [...body.rows]) if (!keep.has(tr)) tr.remove();
}

/**
 * Whether the keyboard focus is on one of `body`'s rows that `wanted` leaves out: then the
 * scrolling box takes it, so the keys keep scrolling the table instead of the page.
 * @param {HTMLTableSectionElement} body @param {HTMLTableRowElement[]} wanted
 */
function focusLeaves(body, wanted) {
  const active = document.activeElement;
  return (
    active instanceof HTMLTableRowElement &&
    active.parentElement === body &&
    !wanted.includes(active)
  );
}

export class BatchTable {
  /**
   * @param {HTMLTableElement} table (inside its scrolling box, e.g. `.table-wrap`)
   * @param {(row: Row) => void} onOpen
   */
  constructor(table, onOpen) {
    this.table = table;
    this.onOpen = onOpen;
    /** @type {Row[]} */
    this.rows = [];
    /** The rows in the order shown. @type {Row[]} */
    this.order = [];
    /** @type {Map<Row, HTMLTableRowElement>} made when first drawn */
    this.trs = new Map();
    /** Rows whose cells are behind their data (changed since drawn, or never drawn). */
    this.stale = new Set();
    this.sortKey = "";
    this.direction = 1;
    this.frame = 0;
    this.scrollFrame = 0;
    // Sizes, px, kept so that drawing never reads the layout (which would force it mid-task):
    // the box's scroll position (read when it scrolls), a row's and the header's height (measured
    // in the frame after the first rows are drawn), the most the box shows (its max-height).
    this.scrollTopPx = 0;
    this.rowPx = 0;
    this.headPx = 0;
    this.maxPx = 0;
    this.measuring = false;
    this.spacers = [spacerRow(), spacerRow()];
    this.view = /** @type {HTMLElement} */ (table.parentElement);
    this.view.addEventListener("scroll", () => this.scheduleWindow(), { passive: true });
    window.addEventListener("resize", () => this.measureSoon());
    this.buildHead();
  }

  buildHead() {
    const tr = document.createElement("tr");
    tr.setAttribute("aria-rowindex", "1");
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

  /** Shows a new set of rows (all queued), scrolled to the top. @param {Row[]} rows */
  show(rows) {
    this.rows = rows;
    this.trs.clear();
    this.stale = new Set(rows);
    this.table.setAttribute("aria-rowcount", String(rows.length + 1));
    if (this.scrollTopPx > 0) this.view.scrollTop = 0;
    this.scrollTopPx = 0;
    this.renderOrder();
  }

  /** The row's element, made on first use. @param {Row} row */
  trOf(row) {
    let tr = this.trs.get(row);
    if (!tr) {
      tr = this.makeRow(row);
      this.trs.set(row, tr);
    }
    return tr;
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
      const at = this.order.indexOf(row);
      const page = Math.max(1, Math.floor(this.view.clientHeight / this.rowHeight()) - 1);
      const last = this.order.length - 1;
      const to = {
        ArrowDown: at + 1,
        ArrowUp: at - 1,
        PageDown: Math.min(last, at + page),
        PageUp: Math.max(0, at - page),
        Home: 0,
        End: last,
      }[ev.key];
      if (ev.key === "Enter" || ev.key === " ") {
        ev.preventDefault();
        open();
      } else if (to !== undefined) {
        ev.preventDefault();
        this.focusAt(to);
      }
    });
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
    this.stale.add(row);
    if (!this.frame) {
      this.frame = 1;
      setTimeout(() => requestAnimationFrame(() => this.flush()), REDRAW_EVERY_MS);
    }
  }

  /** Redraws the changed rows now (those in view; the others when they come into view). */
  flush() {
    this.frame = 0;
    if (this.sortKey) this.renderOrder();
    else this.renderWindow();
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
    this.order = this.ordered();
    this.renderWindow();
  }

  /** Draws the rows in view at the next frame, where the box has scrolled to by then. */
  scheduleWindow() {
    if (!this.scrollFrame)
      this.scrollFrame = requestAnimationFrame(() => {
        this.scrollFrame = 0;
        this.scrollTopPx = this.view.scrollTop;
        this.measure(); // the layout is up to date after reading scrollTop: no extra cost
        this.renderWindow();
      });
  }

  /**
   * Measures a drawn row and the header in the next frame (the first rows drawn, a zoom or a new
   * font can change them) and draws again with those sizes.
   */
  measureSoon() {
    if (this.measuring) return;
    this.measuring = true;
    requestAnimationFrame(() => {
      this.measuring = false;
      if (this.measure()) this.renderWindow();
    });
  }

  /** Reads a drawn row's and the header's height, px; whether a row was there to measure. */
  measure() {
    const tr = this.table.tBodies[0].querySelector("tr:not(.spacer)");
    const rowPx = tr?.getBoundingClientRect().height ?? 0;
    if (!rowPx) return false;
    this.rowPx = rowPx;
    this.headPx = this.table.tHead?.offsetHeight ?? 0;
    return true;
  }

  /** A row's height, px: as measured, else the stylesheet's usual row. */
  rowHeight() {
    return this.rowPx || ESTIMATED_ROW_PX;
  }

  /** The most the box shows, px: its max-height (read once), else the window's height. */
  viewHeight() {
    if (!this.maxPx) {
      const maxPx = parseFloat(getComputedStyle(this.view).maxHeight);
      this.maxPx = Number.isFinite(maxPx) ? maxPx : window.innerHeight;
    }
    return this.maxPx;
  }

  /** Which positions of `order` are drawn: those in view, OVERSCAN_ROWS either side. */
  drawnRange() {
    const rowPx = this.rowHeight();
    const n = this.order.length;
    const top = Math.floor((this.scrollTopPx - this.headPx) / rowPx);
    const first = Math.min(n, Math.max(0, top - OVERSCAN_ROWS));
    const last = Math.min(
      n,
      Math.max(0, top) + Math.ceil(this.viewHeight() / rowPx) + OVERSCAN_ROWS,
    );
    return [first, Math.max(first, last)];
  }

  /** Puts the drawn rows (filled if stale) between the two spacers, in order. */
  renderWindow() {
    const [first, last] = this.drawnRange();
    const body = this.table.tBodies[0];
    const trs = [];
    for (let at = first; at < last; at++) {
      const row = this.order[at];
      const tr = this.trOf(row);
      if (this.stale.delete(row)) this.fill(row, tr);
      tr.setAttribute("aria-rowindex", String(at + 2));
      trs.push(tr);
    }
    const [above, below] = this.spacers;
    const wanted = [
      ...(first > 0 ? [above] : []),
      ...trs,
      ...(last < this.order.length ? [below] : []),
    ];
    if (!this.rowPx && trs.length) this.measureSoon();
    if (focusLeaves(body, wanted)) this.view.focus({ preventScroll: true });
    placeRows(body, wanted, () => {
      const rowPx = this.rowHeight();
      above.style.height = `${first * rowPx}px`;
      below.style.height = `${(this.order.length - last) * rowPx}px`;
    });
  }

  /** Scrolls the row at `position` of the shown order into view and focuses it. */
  focusAt(position) {
    if (position < 0 || position >= this.order.length) return;
    const rowPx = this.rowHeight();
    const view = this.view;
    // In the box's content the rows start below the header, which stays on top (sticky).
    const top = this.headPx + position * rowPx;
    const scrollTop = view.scrollTop;
    if (top < scrollTop + this.headPx) view.scrollTop = top - this.headPx;
    else if (top + rowPx > scrollTop + view.clientHeight)
      view.scrollTop = top + rowPx - view.clientHeight;
    this.scrollTopPx = view.scrollTop;
    this.renderWindow();
    this.trOf(this.order[position]).focus({ preventScroll: true });
  }
}
