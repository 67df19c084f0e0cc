// @ts-check
// A small 3D view (canvas 2D, orthographic projection) of the sensor's axes inside the bike frame.
// Bike frame (ISO 8855): x forward, y left, z up, drawn thick with a wheel outline; the sensor axes
// are the columns of R (the sensor's unit vectors written in bike coordinates), drawn dashed.
// Drag with the mouse or a finger to turn the view; arrow keys do the same when it has focus.

const BIKE = [
  { v: [1, 0, 0], label: "x fwd", color: "#d62728" },
  { v: [0, 1, 0], label: "y left", color: "#2ca02c" },
  { v: [0, 0, 1], label: "z up", color: "#1f77b4" },
];

export class AxesView {
  constructor(canvas) {
    this.canvas = canvas;
    this.azimuth = 1.05; // radians about bike z (π/2: seen from the right side)
    this.elevation = 0.35; // radians above the x-y plane
    this.rotation = null;
    this.truth = null;
    canvas.tabIndex = 0;
    canvas.setAttribute("role", "img");
    let drag = null;
    canvas.addEventListener("pointerdown", (e) => {
      drag = { x: e.clientX, y: e.clientY, az: this.azimuth, el: this.elevation };
      canvas.setPointerCapture(e.pointerId);
    });
    canvas.addEventListener("pointermove", (e) => {
      if (!drag) return;
      this.azimuth = drag.az - (e.clientX - drag.x) * 0.01;
      this.elevation = Math.max(-1.5, Math.min(1.5, drag.el + (e.clientY - drag.y) * 0.01));
      this.draw();
    });
    const end = () => {
      drag = null;
    };
    canvas.addEventListener("pointerup", end);
    canvas.addEventListener("pointercancel", end);
    canvas.addEventListener("keydown", (e) => {
      const step = 0.1;
      if (e.key === "ArrowLeft") this.azimuth += step;
      else if (e.key === "ArrowRight") this.azimuth -= step;
      else if (e.key === "ArrowUp") this.elevation = Math.min(1.5, this.elevation + step);
      else if (e.key === "ArrowDown") this.elevation = Math.max(-1.5, this.elevation - step);
      else return;
      e.preventDefault();
      this.draw();
    });
    new ResizeObserver(() => this.draw()).observe(canvas);
    this.draw();
  }

  /** `rotation`: 3×3 rows (sensor → bike), or null; `truth` likewise (drawn faint). */
  set(rotation, truth = null) {
    this.rotation = rotation;
    this.truth = truth;
    const text = rotation
      ? "Sensor axes inside the bike frame. " +
        ["x", "y", "z"]
          .map(
            (a, j) =>
              `sensor ${a} points along bike (${[0, 1, 2].map((i) => rotation[i][j].toFixed(2)).join(", ")})`,
          )
          .join("; ")
      : "Sensor axes not known yet";
    this.canvas.setAttribute("aria-label", text);
    this.draw();
  }

  project([x, y, z]) {
    // View direction from azimuth/elevation; screen right = (−sin az, cos az, 0)… orthographic.
    const ca = Math.cos(this.azimuth),
      sa = Math.sin(this.azimuth);
    const ce = Math.cos(this.elevation),
      se = Math.sin(this.elevation);
    const right = -sa * x + ca * y;
    const depth = ca * ce * x + sa * ce * y + se * z;
    const up = -ca * se * x - sa * se * y + ce * z;
    return [-right, up, depth];
  }

  draw() {
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(120, c.clientWidth || 300),
      h = Math.max(120, c.clientHeight || 260);
    if (c.width !== Math.round(w * dpr) || c.height !== Math.round(h * dpr)) {
      c.width = Math.round(w * dpr);
      c.height = Math.round(h * dpr);
    }
    const ctx = c.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    ctx.fillStyle = getComputedStyle(c).getPropertyValue("--view-bg") || "#fff";
    ctx.fillRect(0, 0, w, h);
    const scale = Math.min(w, h) * 0.36;
    const cx = w / 2,
      cy = h / 2 + 10;
    const to2d = (v) => {
      const [px, py] = this.project(v);
      return [cx + px * scale, cy - py * scale];
    };
    // Wheels: circles in the bike's x-z plane, behind and ahead of the sensor.
    ctx.strokeStyle = "#bbb";
    ctx.lineWidth = 1.5;
    for (const xc of [-1.05, 1.05]) {
      ctx.beginPath();
      for (let k = 0; k <= 48; k++) {
        const a = (k / 48) * 2 * Math.PI;
        const [px, py] = to2d([xc + 0.62 * Math.cos(a), 0, -0.7 + 0.62 * Math.sin(a)]);
        k ? ctx.lineTo(px, py) : ctx.moveTo(px, py);
      }
      ctx.stroke();
    }
    const frameLines = [
      [
        [-1.05, 0, -0.7],
        [0, 0, -0.3],
      ],
      [
        [0, 0, -0.3],
        [1.05, 0, -0.7],
      ],
      [
        [-0.3, 0, 0.2],
        [0, 0, -0.3],
      ],
      [
        [0.8, 0, 0.3],
        [1.05, 0, -0.7],
      ],
    ];
    ctx.beginPath();
    for (const [a, b] of frameLines) {
      const [ax, ay] = to2d(a),
        [bx, by] = to2d(b);
      ctx.moveTo(ax, ay);
      ctx.lineTo(bx, by);
    }
    ctx.stroke();
    const arrow = (v, color, width, dash, label) => {
      const [x0, y0] = to2d([0, 0, 0]);
      const [x1, y1] = to2d(v);
      ctx.save();
      ctx.strokeStyle = color;
      ctx.fillStyle = color;
      ctx.lineWidth = width;
      ctx.setLineDash(dash);
      ctx.beginPath();
      ctx.moveTo(x0, y0);
      ctx.lineTo(x1, y1);
      ctx.stroke();
      ctx.setLineDash([]);
      const ang = Math.atan2(y1 - y0, x1 - x0);
      ctx.beginPath();
      ctx.moveTo(x1, y1);
      ctx.lineTo(x1 - 9 * Math.cos(ang - 0.4), y1 - 9 * Math.sin(ang - 0.4));
      ctx.lineTo(x1 - 9 * Math.cos(ang + 0.4), y1 - 9 * Math.sin(ang + 0.4));
      ctx.fill();
      if (label) {
        ctx.font = "12px system-ui, sans-serif";
        ctx.fillText(label, x1 + 4 * Math.cos(ang) + 2, y1 + 4 * Math.sin(ang) + 4);
      }
      ctx.restore();
    };
    for (const b of BIKE) arrow(b.v, b.color, 3, [], b.label);
    const col = (r, j) => [r[0][j], r[1][j], r[2][j]].map((v) => v * 0.75);
    if (this.truth) for (let j = 0; j < 3; j++) arrow(col(this.truth, j), "#999", 1, [2, 3], null);
    if (this.rotation) {
      for (let j = 0; j < 3; j++)
        arrow(col(this.rotation, j), BIKE[j].color, 2, [7, 4], `s${"xyz"[j]}`);
    } else {
      ctx.fillStyle = "#666";
      ctx.font = "13px system-ui, sans-serif";
      ctx.fillText("sensor axes: not known yet", 10, h - 12);
    }
    ctx.fillStyle = "#666";
    ctx.font = "11px system-ui, sans-serif";
    ctx.fillText(
      "solid: bike frame · dashed: sensor axes" + (this.truth ? " · grey: truth" : ""),
      8,
      14,
    );
  }
}
