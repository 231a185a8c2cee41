// The goal-space canvas's geometry: where a point of the space shown is
// drawn, how large the canvas is, its axes. DOM-free but for the canvas
// context it is handed, so that `node --test tests/web/` checks the mapping.

import { ticks } from "./series.js";

/** The drawing area inside the canvas: room on the left and below for the axes' ticks and names. */
export const MARGIN = { left: 46, right: 14, top: 10, bottom: 38 };

/**
 * The mapping between the coordinates of `space` (one [lo, hi] per
 * dimension; `dims` the two shown) and the pixels of a w × h canvas: equal
 * scales on both axes for a 2-D space (the arm's x, y); for more dimensions
 * the axes may be of different kinds (u, v in dm, θ in rad), so each fills
 * the canvas.
 */
export function frame(space, dims, w, h) {
  const [x0, x1] = space[dims[0]], [y0, y1] = space[dims[1]];
  const pw = w - MARGIN.left - MARGIN.right, ph = h - MARGIN.top - MARGIN.bottom;
  let sx = Math.min(pw / (x1 - x0), ph / (y1 - y0)), sy = sx;
  if (space.length > 2) { sx = pw / (x1 - x0); sy = ph / (y1 - y0); }
  const ox = MARGIN.left + (pw - sx * (x1 - x0)) / 2, oy = MARGIN.bottom + (ph - sy * (y1 - y0)) / 2;
  return {
    x0, x1, y0, y1, sx, sy,
    px: (x) => ox + (x - x0) * sx,
    py: (y) => h - oy - (y - y0) * sy,
    gx: (px) => x0 + (px - ox) / sx,
    gy: (py) => y0 + (h - oy - py) / sy,
  };
}

/**
 * The canvas's CSS size [w, h] for `space` shown on `dims` in a panel
 * `room` pixels wide, in a window `height` tall: a 2-D space at equal
 * scales (the arm's 150 × 300 is twice as tall as wide) as large as the
 * width and 80 % of the window's height allow; a projection of more
 * dimensions, a square.
 */
export function canvasSize(space, dims, room, height) {
  const [x0, x1] = space[dims[0]], [y0, y1] = space[dims[1]];
  const aspect = space.length > 2 ? 1 : (x1 - x0) / (y1 - y0);
  const mw = MARGIN.left + MARGIN.right, mh = MARGIN.top + MARGIN.bottom;
  const tallest = Math.max(240, Math.round(height * 0.8));
  let h = Math.min(tallest, Math.round((room - mw) / aspect + mh));
  const w = Math.min(room, Math.round((h - mh) * aspect + mw));
  h = Math.round((w - mw) / aspect + mh);
  return [w, h];
}

/** A 2-D context over the canvas's CSS size (w × h), cleared, sharp on any display. */
export function fitTo(canvas, w, h, dpr = 1) {
  if (canvas._w !== w || canvas._h !== h) { canvas._w = w; canvas._h = h; canvas.width = w * dpr; canvas.height = h * dpr; }
  const g = canvas.getContext("2d");
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, w, h);
  return g;
}

/** A tick label: whole numbers as they are, others to two places below 1, a true minus sign. */
export const fmtTick = (v) => (Number.isInteger(v) ? String(v) : v.toFixed(Math.abs(v) < 1 ? 2 : 1)).replace("-", "−");

/** Ticks and names (`names[i]` of dimension i) of the two axes `f` shows, outside the space's box. */
export function drawAxes(g, f, dims, names) {
  const [a, b] = dims;
  g.save();
  g.strokeStyle = "#99a1a8";
  g.fillStyle = "#4f5860";
  g.font = "11px system-ui";
  const bottom = f.py(f.y0), left = f.px(f.x0);
  g.textAlign = "center";
  g.textBaseline = "top";
  for (const t of ticks(f.x0, f.x1, Math.max(2, Math.round((f.x1 - f.x0) * f.sx / 70)))) {
    const x = f.px(t);
    g.beginPath(); g.moveTo(x, bottom); g.lineTo(x, bottom + 4); g.stroke();
    g.fillText(fmtTick(t), x, bottom + 6);
  }
  g.textAlign = "right";
  g.textBaseline = "middle";
  for (const t of ticks(f.y0, f.y1, Math.max(2, Math.round((f.y1 - f.y0) * f.sy / 50)))) {
    const y = f.py(t);
    g.beginPath(); g.moveTo(left, y); g.lineTo(left - 4, y); g.stroke();
    g.fillText(fmtTick(t), left - 6, y);
  }
  g.font = "12px system-ui";
  g.textAlign = "center";
  g.textBaseline = "bottom";
  g.fillText(names[a] ?? `dim ${a}`, f.px((f.x0 + f.x1) / 2), bottom + 34);
  g.translate(12, f.py((f.y0 + f.y1) / 2));
  g.rotate(-Math.PI / 2);
  g.textBaseline = "middle";
  g.fillText(names[b] ?? `dim ${b}`, 0, 0);
  g.restore();
}

/** Competence `c` from `floor` (the config's min_C: red) to 0 (green), with alpha `a`. */
export function competenceColour(c, floor, a = 1) {
  const f = Math.min(-1e-9, floor ?? -1);
  return `hsla(${Math.round(120 * Math.max(0, Math.min(1, 1 - c / f)))}, 75%, 40%, ${a})`;
}
