// The dashboard's curves, drawn by uPlot (web/vendor/uplot/, loaded by the
// page as the global `uPlot`): axes with ticks and titles, a legend whose
// values follow the cursor, zoom by dragging across the plot, pan by
// dragging with Shift held, and a double-click to see the whole run again.
// A zoomed or panned window stays put while new points arrive.

import { align, pan, xRange } from "./series.js";

const AXIS = { stroke: "#66707a", grid: { stroke: "#eceff2" }, ticks: { stroke: "#ccd2d8" }, font: "11px system-ui", labelFont: "12px system-ui" };

const number = (v) => (v == null ? "—" : Math.abs(v) >= 1000 ? Math.round(v).toLocaleString() : Math.abs(v) >= 10 ? v.toFixed(1) : v.toFixed(3));

export class LineChart {
  // `host`: the element the chart fills (its width; `height` CSS pixels).
  // `x`, `y`: the axis titles; `ymin`/`ymax` fix an end of the y axis;
  // `empty`: what the chart says before it has a point.
  constructor(host, { x = "step", y, ymin, ymax, empty = "no data yet", height = 220 }) {
    Object.assign(this, { host, x, y, ymin, ymax, height });
    this.plot = null;
    this.key = null;
    this.zoomed = false;
    this.shade = [];
    this.lines = [];
    this.note = document.createElement("p");
    this.note.className = "chart-empty";
    this.note.textContent = empty;
    host.append(this.note);
  }

  // Draws `series` ([{label, colour, points: [[x, y]], width, dash}]) with
  // the x-intervals `shade` ([[from, to]]) tinted and horizontal `lines`
  // ([{y, colour, label}], say ψ_max) across.
  set(series, { shade = [], lines = [] } = {}) {
    this.shade = shade;
    this.lines = lines;
    const data = align(series);
    this.data = data;
    this.note.hidden = data[0].length > 0;
    this.host.dataset.points = data[0].length;
    const key = JSON.stringify([series.map((s) => [s.label, s.colour]), data[0].length < 3, this.host.clientWidth]);
    if (this.key !== key) {
      this.key = key;
      this.plot?.destroy();
      this.plot = new uPlot(this.options(series, data[0].length < 3), data, this.host);
      return;
    }
    this.plot.setData(data, !this.zoomed);
  }

  options(series, few) {
    const chart = this;
    const yRange = (u, min, max) => {
      let lo = this.ymin ?? min, hi = this.ymax ?? max;
      for (const l of this.lines) { lo = Math.min(lo, l.y); hi = Math.max(hi, l.y); }
      if (!(hi > lo)) [lo, hi] = this.ymax != null ? [hi - 1, hi] : [lo, lo + 1];
      // Room above and below the data, where no end is fixed, so that a
      // line at its extreme is not drawn on the frame.
      const pad = 0.05 * (hi - lo);
      return [this.ymin ?? lo - pad, this.ymax ?? hi + pad];
    };
    return {
      width: Math.max(200, this.host.clientWidth),
      height: this.height,
      scales: { x: { time: false, range: (u, min, max) => xRange(min, max) }, y: { range: yRange } },
      axes: [{ ...AXIS, label: this.x, size: 40 }, { ...AXIS, label: this.y, size: 56 }],
      series: [
        { label: this.x, value: (u, v) => (v == null ? "—" : Math.round(v).toLocaleString()) },
        ...series.map((s) => ({
          label: s.label,
          stroke: s.colour,
          width: s.width ?? 1.5,
          dash: s.dash,
          spanGaps: true,
          points: { show: few, size: 6, fill: s.colour },
          value: (u, v) => number(v),
        })),
      ],
      legend: { live: true },
      cursor: {
        drag: { x: true, y: false },
        bind: {
          // Shift + drag pans instead of selecting a range to zoom into.
          mousedown: (u, target, handler) => (e) => {
            if (!e.shiftKey) return handler(e);
            chart.startPan(e);
            return null;
          },
          dblclick: (u, target, handler) => (e) => { chart.zoomed = false; return handler(e); },
        },
      },
      hooks: {
        setSelect: [(u) => { if (u.select.width > 0) chart.zoomed = true; }],
        drawClear: [(u) => chart.drawShade(u)],
        draw: [(u) => chart.drawLines(u)],
      },
    };
  }

  startPan(e) {
    const u = this.plot;
    const xs = this.data[0];
    if (!u || xs.length < 2) return;
    const from = [u.scales.x.min, u.scales.x.max];
    const x0 = e.clientX;
    const move = (m) => {
      const dx = -((m.clientX - x0) / u.over.clientWidth) * (from[1] - from[0]);
      const [min, max] = pan(from, dx, [xs[0], xs[xs.length - 1]]);
      this.zoomed = true;
      u.setScale("x", { min, max });
    };
    const up = () => { document.removeEventListener("mousemove", move); document.removeEventListener("mouseup", up); };
    document.addEventListener("mousemove", move);
    document.addEventListener("mouseup", up);
  }

  drawShade(u) {
    if (!this.shade.length) return;
    const { ctx, bbox } = u;
    ctx.save();
    ctx.fillStyle = "rgba(35, 100, 170, .1)";
    for (const [a, b] of this.shade) {
      const x0 = Math.max(bbox.left, u.valToPos(a, "x", true));
      const x1 = Math.min(bbox.left + bbox.width, u.valToPos(b, "x", true));
      if (x1 > x0) ctx.fillRect(x0, bbox.top, x1 - x0, bbox.height);
    }
    ctx.restore();
  }

  drawLines(u) {
    const { ctx, bbox } = u;
    const dpr = devicePixelRatio || 1;
    ctx.save();
    ctx.font = `${11 * dpr}px system-ui`;
    for (const l of this.lines) {
      const y = u.valToPos(l.y, "y", true);
      ctx.strokeStyle = ctx.fillStyle = l.colour;
      ctx.setLineDash([4 * dpr, 3 * dpr]);
      ctx.beginPath();
      ctx.moveTo(bbox.left, y);
      ctx.lineTo(bbox.left + bbox.width, y);
      ctx.stroke();
      ctx.fillText(l.label, bbox.left + 4 * dpr, y - 3 * dpr);
    }
    ctx.restore();
  }
}
