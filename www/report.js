// @ts-check
// The one-page PNG report a dealer can hand over: the result card, the 3D axes view and the key
// plots, rendered onto one A4-shaped canvas (1240 × 1754 px, 150 dpi).

const W = 1240;
const H = 1754;
const M = 60;

function wrap(ctx, text, maxWidth) {
  const words = String(text).split(/\s+/);
  const lines = [];
  let line = "";
  for (const w of words) {
    const next = line ? `${line} ${w}` : w;
    if (ctx.measureText(next).width > maxWidth && line) {
      lines.push(line);
      line = w;
    } else line = next;
  }
  if (line) lines.push(line);
  return lines;
}

/**
 * Draws the report and returns the canvas.
 * `summary`: {title, source, statusText, reasons: [..], rows: [[label, value]], matrix: 3×3 | null,
 *             generated: string}; `view`: the 3D view canvas; `plots`: [[title, canvas, [{label, color}]]].
 */
export function renderReport(summary, view, plots) {
  const c = document.createElement("canvas");
  c.width = W;
  c.height = H;
  const ctx = c.getContext("2d");
  ctx.fillStyle = "#fff";
  ctx.fillRect(0, 0, W, H);
  ctx.fillStyle = "#111";
  ctx.font = "bold 40px system-ui, sans-serif";
  ctx.fillText("veloframe — IMU mounting report", M, M + 30);
  ctx.font = "20px system-ui, sans-serif";
  ctx.fillStyle = "#444";
  ctx.fillText(`${summary.source} · ${summary.generated}`, M, M + 66);
  let y = M + 110;
  ctx.font = "bold 28px system-ui, sans-serif";
  ctx.fillStyle = summary.statusColor ?? "#111";
  for (const l of wrap(ctx, summary.statusText, W - 2 * M)) {
    ctx.fillText(l, M, y);
    y += 34;
  }
  ctx.font = "19px system-ui, sans-serif";
  ctx.fillStyle = "#333";
  for (const r of summary.reasons) {
    for (const l of wrap(ctx, `• ${r}`, W - 2 * M)) {
      ctx.fillText(l, M, y);
      y += 25;
    }
  }
  y += 10;
  const tableTop = y;
  const colW = 680;
  const labelW = 300;
  for (const [label, value] of summary.rows) {
    ctx.font = "bold 19px system-ui, sans-serif";
    ctx.fillStyle = "#222";
    ctx.fillText(label, M, y);
    ctx.font = "19px ui-monospace, monospace";
    const lines = wrap(ctx, value, colW - labelW);
    for (const l of lines) {
      ctx.fillText(l, M + labelW, y);
      y += 25;
    }
    y += 3;
  }
  if (summary.matrix) {
    ctx.font = "bold 19px system-ui, sans-serif";
    ctx.fillText("R (sensor → bike)", M, y + 8);
    ctx.font = "19px ui-monospace, monospace";
    for (let i = 0; i < 3; i++) {
      const row = summary.matrix[i].map((v) => v.toFixed(4).padStart(8)).join("  ");
      ctx.fillText(row, M + labelW, y + 8 + 25 * i);
    }
    y += 90;
  }
  if (view) {
    const size = 440;
    ctx.strokeStyle = "#ccc";
    ctx.strokeRect(M + colW + 20, tableTop - 6, size, size * (view.height / view.width));
    ctx.drawImage(view, M + colW + 20, tableTop - 6, size, size * (view.height / view.width));
  }
  y = Math.max(y, tableTop + 340) + 20;
  const plotW = W - 2 * M;
  const room = H - y - 50;
  const each = plots.length ? Math.min(260, room / plots.length) : 0;
  for (const [title, canvas, legend = []] of plots) {
    ctx.font = "bold 18px system-ui, sans-serif";
    ctx.fillStyle = "#222";
    ctx.fillText(title, M, y + 16);
    // uPlot's legend is HTML, not on the canvas: write the series names in their colours.
    let lx = M;
    ctx.font = "15px system-ui, sans-serif";
    for (const { label, color } of legend) {
      const w = ctx.measureText(label).width + 34;
      if (lx + w > W - M) break;
      ctx.fillStyle = color;
      ctx.fillRect(lx, y + 27, 14, 10);
      ctx.fillStyle = "#333";
      ctx.fillText(label, lx + 18, y + 37);
      lx += w;
    }
    const top = legend.length ? 46 : 24;
    const h = each - top - 4;
    const ratio = canvas.height / canvas.width;
    const drawW = Math.min(plotW, h / ratio);
    ctx.drawImage(canvas, M, y + top, drawW, drawW * ratio);
    y += each;
  }
  ctx.font = "15px system-ui, sans-serif";
  ctx.fillStyle = "#777";
  ctx.fillText(
    "Bike frame ISO 8855: x forward, y left, z up; m_BF = R · m_SF. Method after Schnee et al., Sensors 2020.",
    M,
    H - 30,
  );
  return c;
}

/** The report as a PNG Blob. */
export function reportBlob(summary, view, plots) {
  const c = renderReport(summary, view, plots);
  return new Promise((ok, fail) =>
    c.toBlob((b) => (b ? ok(b) : fail(new Error("the report could not be drawn"))), "image/png"),
  );
}
