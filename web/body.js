// The body's canvases: the arm's or the quadruped's posture (with the last
// demonstration ghosted), the playground's mat seen from above, and the
// quadruped's gait from the side.

import { api } from "./api.js";
import { $, fit, view } from "./page.js";

export function drawPose() {
  if (view.info?.body === "playground") return drawMat();
  const [g, w, h] = fit($("pose"));
  const pts = view.pose;
  if (!pts.length) return;
  let px, py;
  if (view.info?.reach) {
    // The arm: its base at the left edge, the wall x = 0 drawn.
    const reach = view.info.reach;
    const s = Math.min((w - 20) / reach, (h - 20) / (2 * reach));
    px = (x) => 10 + x * s; py = (y) => h / 2 - y * s;
    g.strokeStyle = "#ccc";
    g.beginPath(); g.moveTo(px(0), 4); g.lineTo(px(0), h - 4); g.stroke();
  } else {
    // Another body (the quadruped seen from above, where its last experimentation
    // left it): fit the posture and the start (0, 0), marked with a cross.
    const xs = pts.map((p) => p[0]).concat([0]), ys = pts.map((p) => p[1]).concat([0]);
    const cx = (Math.min(...xs) + Math.max(...xs)) / 2, cy = (Math.min(...ys) + Math.max(...ys)) / 2;
    const span = Math.max(Math.max(...xs) - Math.min(...xs), Math.max(...ys) - Math.min(...ys), 4);
    const s = Math.min(w, h) / (span * 1.3);
    px = (x) => w / 2 + (x - cx) * s; py = (y) => h / 2 - (y - cy) * s;
    g.strokeStyle = "#999";
    g.beginPath(); g.moveTo(px(0) - 6, py(0)); g.lineTo(px(0) + 6, py(0)); g.moveTo(px(0), py(0) - 6); g.lineTo(px(0), py(0) + 6); g.stroke();
  }
  // The last demonstration's posture, ghosted beside the learner's own.
  const demo = view.demos[view.demos.length - 1];
  $("pose").dataset.ghost = demo ? 1 : 0;
  if (demo) {
    g.strokeStyle = "rgba(0, 137, 123, .45)";
    g.lineWidth = 4;
    g.beginPath();
    demo.posture.forEach(([x, y], i) => (i ? g.lineTo(px(x), py(y)) : g.moveTo(px(x), py(y))));
    g.stroke();
  }
  g.strokeStyle = "#2364aa";
  g.lineWidth = 2;
  g.beginPath();
  pts.forEach(([x, y], i) => (i ? g.lineTo(px(x), py(y)) : g.moveTo(px(x), py(y))));
  g.stroke();
  g.lineWidth = 1;
  g.fillStyle = "#1d232a";
  for (const [x, y] of pts) { g.beginPath(); g.arc(px(x), py(y), 2, 0, 2 * Math.PI); g.fill(); }
}

// ---- the playground's mat, seen from above ------------------------------------

// Coloured as in the looking-at curves' legend (palette[1..3]).
const OBJECTS = [["ear", "#c62828"], ["toy", "#2e7d32"], ["adult", "#ef6c00"]];
const SEEN = [null, "ear", "toy", "adult"];

// The robot at the bottom, facing up; each object at its pan (left is left),
// nearer or farther as it is on the mat; the head's gaze and field of view
// after the last action, and what that action did.
function drawMat() {
  const canvas = $("pose");
  const [g, w, h] = fit(canvas);
  const c = view.info.mat;
  if (!c) return;
  // Placement::from_above: the robot at the bottom facing up, the mat's edge at radius R.
  const cx = w / 2, cy = h - 18, R = Math.min(w / 2 - 12, h - 34);
  const at = (pan, d) => [cx - Math.sin(pan) * d * R, cy - Math.cos(pan) * d * R];
  g.font = "11px system-ui";
  g.strokeStyle = "#ddd";
  g.beginPath(); g.arc(cx, cy, R, Math.PI, 2 * Math.PI); g.stroke();
  const a = view.action;
  const cmd = a?.command;
  const on = (i) => cmd && cmd[i] >= 0;
  const pan = on(3) ? c.pan[0] + cmd[3] * (c.pan[1] - c.pan[0]) : 0;
  // Field of view: a wedge along the gaze.
  g.fillStyle = "rgba(35, 100, 170, .15)";
  g.beginPath(); g.moveTo(cx, cy);
  g.arc(cx, cy, R, -Math.PI / 2 - pan - c.field_of_view, -Math.PI / 2 - pan + c.field_of_view);
  g.closePath(); g.fill();
  const seen = a ? SEEN[Math.round(a.outcome[1] * 3)] : null;
  for (const [name, colour] of OBJECTS) {
    const o = c[name], d = o.distance;
    const [x, y] = at(o.pan, d);
    g.fillStyle = colour;
    g.globalAlpha = seen === name ? 1 : 0.45;
    g.beginPath(); g.arc(x, y, Math.max(5, o.radius * d * R), 0, 2 * Math.PI); g.fill();
    g.globalAlpha = 1;
    g.fillStyle = "#1d232a";
    g.fillText(name, x + 9, y - 6);
  }
  g.fillStyle = "#1d232a";
  g.beginPath(); g.arc(cx, cy, 6, 0, 2 * Math.PI); g.fill();
  const [gx, gy] = at(pan, 1);
  g.strokeStyle = "#2364aa"; g.lineWidth = 2;
  g.beginPath(); g.moveTo(cx, cy); g.lineTo(gx, gy); g.stroke(); g.lineWidth = 1;
  if (!a) { g.fillStyle = "#999"; g.fillText("waiting for an action", 8, 14); return; }
  const used = [[0, "bash"], [2, "bite"], [3, "turn-head"], [5, "vocalize"]].filter(([i]) => on(i)).map(([, n]) => n);
  const did = [];
  if (a.outcome[0] > 0.5) did.push("the toy swings");
  if (a.outcome[2] > 0.5) did.push("holds the ear");
  if (seen === "adult" && on(5) && a.outcome[3] > 0) did.push(`the adult answers (pitch ${a.outcome[3].toFixed(2)})`);
  g.fillText(`action ${a.step}: ${used.join(", ") || "nothing"}`, 8, 14);
  g.fillText(`sees ${seen || "nothing"}${did.length ? " · " + did.join(" · ") : ""}`, 8, 28);
  canvas.dataset.action = a.step;
}

// ---- gait (bodies that have one: the quadruped) -----------------------------

// The last experimentation's motion, fetched every few seconds and played in a
// loop: each part's box seen from the side (x forward, y up).
const gait = { data: null, id: null, fetched: 0, start: 0, timer: null };
async function fetchGait() {
  if (!view.info || view.info.body !== "quadruped") return;
  const id = view.id;
  try {
    const data = await api("GET", `/experiments/${id}/gait`);
    if (view.id === id) Object.assign(gait, { data, id, fetched: performance.now(), start: performance.now() });
  } catch (_) { /* not running, or nothing yet */ }
}
setInterval(fetchGait, 4000);

// Andrew's monotone chain: the outline of a box's projected corners.
function convexHull(points) {
  const p = points.slice().sort((a, b) => a[0] - b[0] || a[1] - b[1]);
  const cross = (o, a, b) => (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  const half = (pts) => {
    const out = [];
    for (const q of pts) {
      while (out.length >= 2 && cross(out[out.length - 2], out[out.length - 1], q) <= 0) out.pop();
      out.push(q);
    }
    out.pop();
    return out;
  };
  return half(p).concat(half(p.slice().reverse()));
}

export function drawGait() {
  const canvas = $("gait");
  const quadruped = view.info?.body === "quadruped";
  canvas.hidden = !quadruped;
  if (!quadruped) return;
  if (gait.id !== view.id) { gait.data = null; gait.id = view.id; fetchGait(); }
  const [g, w, h] = fit(canvas);
  const d = gait.data;
  canvas.dataset.frames = d ? d.frames.length : 0;
  if (!d || !d.frames.length) { g.fillStyle = "#999"; g.fillText("gait: waiting for an experimentation", 12, 20); return; }
  const end = d.frames[d.frames.length - 1].time;
  const t = ((performance.now() - gait.start) / 1000) % Math.max(end, 1e-3);
  const f = d.frames.find((fr) => fr.time >= t) || d.frames[d.frames.length - 1];
  // Fixed scale: 1 m across the canvas, the start at a third of the width.
  const s = w / 1.6, ox = w / 3, oy = h - 14;
  g.strokeStyle = "#8d6e63";
  g.beginPath(); g.moveTo(0, oy); g.lineTo(w, oy); g.stroke();
  g.fillStyle = "#666";
  g.fillText(`gait, t = ${f.time.toFixed(2)} s (side view)`, 8, 14);
  d.parts.forEach((part, i) => {
    const [[x, y, z], [qx, qy, qz, qw]] = f.poses[i];
    const [hx, hy, hz] = part.half_extents;
    // Corners of the box, rotated by the quaternion, projected on (x, y).
    const corners = [];
    for (const sx of [-1, 1]) for (const sy of [-1, 1]) for (const sz of [-1, 1]) {
      const v = [sx * hx, sy * hy, sz * hz];
      const tx = 2 * (qy * v[2] - qz * v[1]), ty = 2 * (qz * v[0] - qx * v[2]), tz = 2 * (qx * v[1] - qy * v[0]);
      const rx = v[0] + qw * tx + (qy * tz - qz * ty), ry = v[1] + qw * ty + (qz * tx - qx * tz);
      corners.push([x + rx, y + ry]);
    }
    const hull = convexHull(corners);
    g.fillStyle = part.name === "head" ? "rgba(194,24,91,0.5)" : z > 0 ? "rgba(35,100,170,0.35)" : "rgba(35,100,170,0.6)";
    g.beginPath();
    hull.forEach(([cx, cy], k) => (k ? g.lineTo(ox + cx * s, oy - cy * s) : g.moveTo(ox + cx * s, oy - cy * s)));
    g.closePath();
    g.fill();
  });
  if (!gait.timer) gait.timer = requestAnimationFrame(() => { gait.timer = null; drawGait(); });
}
