// @ts-check
// Time plots with uPlot: linked cursor (sync key) and a shared x scale (zoom or pan one, all
// follow). Data arrive already decimated by the wasm core (min/max per pixel bucket); after a zoom
// the page asks the worker for finer columns of the new range and swaps them in.
import uPlot from "./vendor/uplot/uPlot.esm.js";
import { COLORS, G_MPS2, fmtTime } from "./common.js";

const SYNC_KEY = "veloframe-ride";
const AXES = ["x", "y", "z"];

/** Descriptions of the time plots: id, title, y label, series labels. */
export const TIME_PLOTS = [
  {
    id: "raw_acc",
    title: "Accelerometer, sensor frame (raw)",
    unit: "m/s²",
    labels: AXES.map((a) => `acc ${a}`),
  },
  {
    id: "raw_gyro",
    title: "Gyroscope, sensor frame (raw)",
    unit: "°/s",
    labels: AXES.map((a) => `gyro ${a}`),
  },
  {
    id: "bf_acc",
    title: "Accelerometer, bike frame after correction (x forward, y left, z up)",
    unit: "m/s²",
    labels: ["forward x", "left y", "up z"],
  },
  {
    id: "speed",
    title: "Speed and cadence (braking: green accepted, grey rejected)",
    unit: "km/h · rpm",
    labels: ["speed km/h", "cadence rpm"],
  },
  {
    id: "altitude",
    title: "Altitude (from pressure) and slope",
    unit: "m · %",
    labels: ["altitude m", "slope %"],
  },
  {
    id: "mounting",
    title: "Mounting estimate over time",
    unit: "°",
    labels: ["roll", "pitch", "yaw"],
  },
  {
    id: "bias",
    title: "Accelerometer bias estimate over time",
    unit: "mg",
    labels: AXES.map((a) => `bias ${a}`),
  },
];

function widthOf(el) {
  return Math.max(260, Math.floor(el.getBoundingClientRect().width) - 4);
}

/** Fills the braking events as translucent bands and shows their reason on hover. */
function eventBandsPlugin(getEvents, tooltip) {
  return {
    hooks: {
      drawClear: [
        (u) => {
          const events = getEvents();
          if (!events.length) return;
          const { ctx } = u;
          const { top, height } = u.bbox;
          ctx.save();
          for (const e of events) {
            const x0 = u.valToPos(e.start_s, "x", true);
            const x1 = u.valToPos(e.end_s, "x", true);
            if (x1 < u.bbox.left || x0 > u.bbox.left + u.bbox.width) continue;
            ctx.fillStyle = e.accepted ? "rgba(44,160,44,0.28)" : "rgba(128,128,128,0.28)";
            ctx.fillRect(x0, top, Math.max(1, x1 - x0), height);
          }
          ctx.restore();
        },
      ],
      setCursor: [
        (u) => {
          const x = u.cursor.left;
          if (x == null || x < 0) {
            tooltip.hidden = true;
            return;
          }
          const t = u.posToVal(x, "x");
          const hit = getEvents().find((e) => t >= e.start_s && t <= e.end_s);
          if (!hit) {
            tooltip.hidden = true;
            return;
          }
          tooltip.hidden = false;
          tooltip.textContent = `${hit.kind} ${fmtTime(hit.start_s)}–${fmtTime(hit.end_s)}: ${
            hit.accepted ? "accepted" : "rejected"
          }${hit.reason ? ` — ${hit.reason}` : ""}`;
          tooltip.style.left = `${Math.min(x + 12, u.bbox.width / devicePixelRatio - 160)}px`;
        },
      ],
    },
  };
}

/** Draws a vertical marker at `getX()` (the cadence frequency in the spectrum). */
function markerPlugin(getX, label) {
  return {
    hooks: {
      draw: [
        (u) => {
          const x = getX();
          if (x == null) return;
          const px = u.valToPos(x, "x", true);
          const { ctx } = u;
          ctx.save();
          ctx.strokeStyle = "#9467bd";
          ctx.setLineDash([6, 4]);
          ctx.lineWidth = 2 * devicePixelRatio;
          ctx.beginPath();
          ctx.moveTo(px, u.bbox.top);
          ctx.lineTo(px, u.bbox.top + u.bbox.height);
          ctx.stroke();
          ctx.fillStyle = "#9467bd";
          ctx.font = `${12 * devicePixelRatio}px sans-serif`;
          ctx.fillText(label(), px + 4 * devicePixelRatio, u.bbox.top + 14 * devicePixelRatio);
          ctx.restore();
        },
      ],
    },
  };
}

function toNullable(a) {
  // uPlot draws gaps for null, not for NaN.
  const out = new Array(a.length);
  for (let i = 0; i < a.length; i++) out[i] = Number.isFinite(a[i]) ? a[i] : null;
  return out;
}

/**
 * All the dashboard's plots. `onRangeChange(x0, x1)` is called (debounced) after a zoom or pan so
 * the page can fetch finer data; uPlot's own gestures
 * stay: drag to zoom, double-click to show the whole ride.
 */
export class Plots {
  constructor(root, { onRangeChange }) {
    this.root = root;
    this.onRangeChange = onRangeChange;
    this.plots = new Map();
    this.braking = [];
    this.cadenceHz = null;
    this.fullRange = null;
    this.syncing = false;
    this.rangeTimer = 0;
    this.drawn = 0;
    this.buildFrames();
    new ResizeObserver(() => this.resize()).observe(root);
  }

  buildFrames() {
    this.frames = new Map();
    for (const p of [
      ...TIME_PLOTS,
      { id: "spectrum", title: "Gyroscope spectrum of a pedalling window (paper Fig. 5b)" },
    ]) {
      const fig = document.createElement("figure");
      fig.className = "plot";
      fig.id = `plot-${p.id}`;
      const cap = document.createElement("figcaption");
      cap.textContent = p.title;
      const holder = document.createElement("div");
      holder.className = "plot-holder";
      const note = document.createElement("p");
      note.className = "plot-note";
      note.hidden = true;
      const tip = document.createElement("div");
      tip.className = "plot-tip";
      tip.hidden = true;
      tip.setAttribute("role", "tooltip");
      fig.append(cap, holder, note, tip);
      this.root.append(fig);
      this.frames.set(p.id, { fig, holder, note, tip, spec: p });
    }
  }

  /** Shared x scale: a zoom or pan of one plot sets the same range on the others. */
  linkHook(id) {
    return (u, key) => {
      if (key !== "x" || this.syncing) return;
      const { min, max } = u.scales.x;
      if (min == null || max == null) return;
      this.syncing = true;
      for (const [other, v] of this.plots) {
        if (other !== id && other !== "spectrum" && v.scales.x.min !== min)
          v.setScale("x", { min, max });
      }
      this.syncing = false;
      clearTimeout(this.rangeTimer);
      this.rangeTimer = setTimeout(() => this.onRangeChange?.(min, max), 120);
    };
  }

  makeTimePlot(id, series, data, extraPlugins = [], scales = {}, axes = null) {
    const frame = this.frames.get(id);
    this.plots.get(id)?.destroy();
    frame.holder.replaceChildren();
    frame.note.hidden = true;
    const opts = {
      width: widthOf(frame.holder),
      height: 190,
      cursor: { sync: { key: SYNC_KEY, setSeries: false }, drag: { x: true, y: false } },
      scales: { x: { time: false }, ...scales },
      legend: { live: true },
      series: [{ label: "time", value: (u, v) => fmtTime(v) }, ...series],
      axes: axes ?? [
        { label: "time (min:s)", values: (u, vals) => vals.map(fmtTime) },
        { size: 54 },
      ],
      hooks: {
        setScale: [this.linkHook(id)],
        draw: [
          () => {
            this.drawn++;
          },
        ],
        ready: [
          (u) => u.over.addEventListener("dblclick", () => setTimeout(() => this.resetZoom(), 0)),
        ],
      },
      plugins: extraPlugins,
    };
    const u = new uPlot(opts, data, frame.holder);
    u.root.querySelector(".u-over")?.setAttribute("aria-hidden", "true");
    u.root.setAttribute("role", "img");
    u.root.setAttribute("aria-label", frame.title ?? frame.spec.title);
    this.plots.set(id, u);
    return u;
  }

  noData(id, text) {
    const frame = this.frames.get(id);
    this.plots.get(id)?.destroy();
    this.plots.delete(id);
    frame.holder.replaceChildren();
    frame.note.hidden = false;
    frame.note.textContent = text;
  }

  /** Columns for the speed/cadence and altitude/slope plots, aligned on one time column. */
  static sparsePair(a, b, scaleA = 1) {
    const ta = a?.[0] ?? new Float64Array(0);
    const tb = b?.[0] ?? new Float64Array(0);
    const va = a?.[1] ?? new Float64Array(0);
    const vb = b?.[1] ?? new Float64Array(0);
    const sa = scaleA === 1 ? va : va.map((v) => v * scaleA);
    if (ta.length === 0 && tb.length === 0) return null;
    if (ta.length === 0) return [tb, new Array(tb.length).fill(null), toNullable(vb)];
    if (tb.length === 0) return [ta, toNullable(sa), new Array(ta.length).fill(null)];
    const joined = uPlot.join([
      [ta, toNullable(sa)],
      [tb, toNullable(vb)],
    ]);
    return joined;
  }

  timeData(plots) {
    const out = {};
    for (const id of ["raw_acc", "raw_gyro", "bf_acc"]) if (plots[id]) out[id] = plots[id];
    out.speed = Plots.sparsePair(plots.speed_mps, plots.cadence_rpm, 3.6);
    out.altitude = Plots.sparsePair(plots.altitude_m, plots.slope_percent);
    return out;
  }

  /** Draws a new ride: decimated columns, events, estimator history and truth. */
  show({ plots, range, events, history, truth, convergence, convergenceLabel }) {
    this.fullRange = range;
    this.braking = events.filter((e) => /brak/i.test(e.kind));
    const data = this.timeData(plots);
    const line = (label, i, extra = {}) => ({ label, stroke: COLORS[i % 3], width: 1, ...extra });
    for (const spec of TIME_PLOTS.slice(0, 3)) {
      if (data[spec.id])
        this.makeTimePlot(
          spec.id,
          spec.labels.map((l, i) => line(l, i)),
          data[spec.id],
        );
      else
        this.noData(spec.id, "Shown once the mounting is found: the correction needs a rotation.");
    }
    if (data.speed) {
      const tip = this.frames.get("speed").tip;
      this.makeTimePlot(
        "speed",
        [
          { label: "speed km/h", stroke: "#1f77b4", width: 1.5, spanGaps: true },
          { label: "cadence rpm", stroke: "#ff7f0e", width: 1, spanGaps: true, scale: "rpm" },
        ],
        data.speed,
        [eventBandsPlugin(() => this.braking, tip)],
        {},
        [
          { label: "time (min:s)", values: (u, vals) => vals.map(fmtTime) },
          { label: "km/h", size: 50 },
          { side: 1, scale: "rpm", label: "rpm", size: 50, grid: { show: false } },
        ],
      );
    } else this.noData("speed", "This ride has no speed or cadence channel.");
    if (data.altitude) {
      this.makeTimePlot(
        "altitude",
        [
          { label: "altitude m", stroke: "#8c564b", width: 1.5, spanGaps: true },
          { label: "slope %", stroke: "#17becf", width: 1, spanGaps: false, scale: "pct" },
        ],
        data.altitude,
        [],
        {},
        [
          { label: "time (min:s)", values: (u, vals) => vals.map(fmtTime) },
          { label: "m", size: 54 },
          { side: 1, scale: "pct", label: "%", size: 44, grid: { show: false } },
        ],
      );
    } else this.noData("altitude", "This ride has no pressure channel, so no altitude.");
    this.showHistory(history, truth, convergence, convergenceLabel);
    this.resetZoom();
  }

  /** Sets a plot's caption (the figure's and the one the report uses). */
  caption(id, text) {
    const frame = this.frames.get(id);
    frame.title = text;
    frame.fig.querySelector("figcaption").textContent = text;
  }

  showHistory(history, truth, convergence, convergenceLabel) {
    this.caption(
      "mounting",
      `Mounting estimate over time${truth ? " (dashed: truth)" : ""}; black, right axis: angle ${truth ? "to the truth" : "to the final estimate"}, °`,
    );
    this.caption("bias", `Accelerometer bias estimate over time${truth ? " (dashed: truth)" : ""}`);
    const h = history ?? [];
    const t = Float64Array.from(h, (s) => s.time_s);
    const rpy = (k) => h.map((s) => s.roll_pitch_yaw_deg?.[k] ?? null);
    const bias = (k) =>
      h.map((s) => (s.acc_bias_sf_mps2 ? (s.acc_bias_sf_mps2[k] / G_MPS2) * 1000 : null));
    if (!h.length) {
      this.noData("mounting", "No estimator history yet.");
      this.noData("bias", "No estimator history yet.");
      return;
    }
    const series = [];
    /** @type {(Float64Array | (number | null)[])[]} */
    const mountData = [t];
    for (let k = 0; k < 3; k++) {
      series.push({ label: ["roll", "pitch", "yaw"][k], stroke: COLORS[k], width: 1.5 });
      mountData.push(rpy(k));
    }
    if (truth?.roll_pitch_yaw_deg) {
      for (let k = 0; k < 3; k++) {
        series.push({
          label: `${["roll", "pitch", "yaw"][k]} truth`,
          stroke: COLORS[k],
          width: 1,
          dash: [6, 4],
        });
        mountData.push(new Array(h.length).fill(truth.roll_pitch_yaw_deg[k]));
      }
    }
    let mountScales = {};
    let mountAxes = null;
    if (convergence && convergence[0].length) {
      // Geodesic angle to the reference (from wasm), on its own axis: shows the convergence.
      const byTime = new Map();
      for (let i = 0; i < convergence[0].length; i++)
        byTime.set(convergence[0][i], convergence[1][i]);
      series.push({ label: convergenceLabel, stroke: "#111", width: 2, scale: "err" });
      mountData.push(Array.from(t, (x) => byTime.get(x) ?? null));
      mountScales = { err: { range: (u, min, max) => [0, Math.max(1, Math.min(max ?? 1, 45))] } };
      mountAxes = [
        { label: "time (min:s)", values: (u, vals) => vals.map(fmtTime) },
        { label: "roll, pitch, yaw °", size: 54 },
        { side: 1, scale: "err", label: convergenceLabel, size: 54, grid: { show: false } },
      ];
    }
    this.makeTimePlot("mounting", series, mountData, [], mountScales, mountAxes);
    const bSeries = [];
    /** @type {(Float64Array | (number | null)[])[]} */
    const bData = [t];
    for (let k = 0; k < 3; k++) {
      bSeries.push({ label: `bias ${AXES[k]} mg`, stroke: COLORS[k], width: 1.5 });
      bData.push(bias(k));
    }
    if (truth?.acc_bias_sf_mps2) {
      for (let k = 0; k < 3; k++) {
        bSeries.push({ label: `truth ${AXES[k]}`, stroke: COLORS[k], width: 1, dash: [6, 4] });
        bData.push(new Array(h.length).fill((truth.acc_bias_sf_mps2[k] / G_MPS2) * 1000));
      }
    }
    this.makeTimePlot("bias", bSeries, bData);
  }

  /** Finer columns for the current range, from the worker after a zoom. */
  update(plots) {
    const data = this.timeData(plots);
    for (const [id, d] of Object.entries(data)) {
      const u = this.plots.get(id);
      if (u && d) u.setData(d, false);
    }
  }

  /** The x range shown now (all time plots share it). */
  get range() {
    for (const [id, u] of this.plots)
      if (id !== "spectrum") return [u.scales.x.min, u.scales.x.max];
    return this.fullRange;
  }

  setRange(min, max) {
    if (!this.fullRange) return;
    const [lo, hi] = this.fullRange;
    const span = Math.min(hi - lo, Math.max(max - min, 1));
    min = Math.max(lo, Math.min(min, hi - span));
    const first = [...this.plots.entries()].find(([id]) => id !== "spectrum");
    first?.[1].setScale("x", { min, max: min + span });
  }

  /** Moves the shown range by `fraction` of its width (negative: earlier). */
  pan(fraction) {
    const [min, max] = this.range ?? [0, 0];
    this.setRange(min + fraction * (max - min), max + fraction * (max - min));
  }

  /** Zooms about the middle of the shown range (`factor` < 1 zooms in). */
  zoom(factor) {
    const [min, max] = this.range ?? [0, 0];
    const mid = (min + max) / 2;
    const half = ((max - min) * factor) / 2;
    this.setRange(mid - half, mid + half);
  }

  resetZoom() {
    if (!this.fullRange) return;
    const [min, max] = this.fullRange;
    for (const [id, u] of this.plots) if (id !== "spectrum") u.setScale("x", { min, max });
  }

  showSpectrum(s) {
    this.cadenceHz = s.cadence_hz ?? null;
    const frame = this.frames.get("spectrum");
    frame.fig.querySelector("figcaption").textContent =
      `Gyroscope spectrum, ${fmtTime(s.window_start_s)}–${fmtTime(s.window_end_s)} (${s.samples} samples)` +
      (s.cadence_hz ? `; cadence ${s.cadence_hz.toFixed(2)} Hz marked` : "");
    const data = [s.frequency_hz, ...s.amplitude_dps];
    this.plots.get("spectrum")?.destroy();
    frame.holder.replaceChildren();
    frame.note.hidden = true;
    const u = new uPlot(
      {
        width: widthOf(frame.holder),
        height: 190,
        scales: { x: { time: false } },
        series: [
          { label: "Hz", value: (u, v) => (v == null ? "–" : v.toFixed(2)) },
          ...AXES.map((a, i) => ({ label: `gyro ${a} °/s`, stroke: COLORS[i], width: 1.5 })),
        ],
        axes: [{ label: "frequency (Hz)" }, { label: "amplitude °/s", size: 54 }],
        hooks: {
          draw: [
            () => {
              this.drawn++;
            },
          ],
        },
        plugins: [
          markerPlugin(
            () => this.cadenceHz,
            () => "cadence",
          ),
        ],
      },
      data,
      frame.holder,
    );
    u.root.setAttribute("role", "img");
    u.root.setAttribute("aria-label", frame.fig.querySelector("figcaption").textContent);
    this.plots.set("spectrum", u);
  }

  spectrumError(text) {
    this.noData("spectrum", text);
  }

  resize() {
    for (const [id, u] of this.plots) {
      const w = widthOf(this.frames.get(id).holder);
      if (Math.abs(u.width - w) > 2) u.setSize({ width: w, height: u.height });
    }
  }

  /** The canvases of the given plots (for the PNG report). */
  canvases(ids) {
    return ids
      .filter((id) => this.plots.has(id))
      .map((id) => {
        const u = this.plots.get(id);
        const legend = u.series.slice(1).map((s) => ({
          label: s.label,
          color: typeof s.stroke === "function" ? s.stroke(u, 1) : s.stroke,
        }));
        const frame = this.frames.get(id);
        return [frame.title ?? frame.spec.title, u.ctx.canvas, legend];
      });
  }

  /** Number of plots currently drawn with data. */
  get count() {
    return this.plots.size;
  }
}
