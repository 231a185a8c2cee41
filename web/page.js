// What every part of the page shares: the experiment's view (state.js), the
// message line, the API's POSTs for the experiment shown, the next frame's
// drawing and the number formats.

import { api } from "./api.js";
import { fitTo as fitCanvas } from "./plane.js";
import { emptyView } from "./state.js";

export const $ = (id) => document.getElementById(id);

/** The experiment shown, as the stream's messages built it. */
export const view = emptyView();
window.babble = view; // for the browser test and for poking from the console

export function say(text, ok = false) {
  const m = $("message");
  m.textContent = text;
  m.className = ok ? "message ok" : "message";
}

/** POSTs to the experiment shown and says where it landed, or why not. */
export const act = (path, body) => api("POST", `/experiments/${view.id}${path}`, body).then(
  (r) => say(`${path.slice(1)} landed at round ${r.round}, step ${r.step}`, true),
  (e) => say(e.message));

// Drawing is batched to one pass per animation frame, whatever asked for it.
let pending = false;
let drawAll = () => {};
export function onDraw(fn) {
  drawAll = fn;
}
export function schedule() {
  if (pending) return;
  pending = true;
  requestAnimationFrame(() => { pending = false; drawAll(); });
}

export const fitTo = (canvas, w, h) => fitCanvas(canvas, w, h, window.devicePixelRatio || 1);

// A canvas's context at its CSS width, keeping the shape its attributes give.
export function fit(canvas) {
  const w = canvas.clientWidth || canvas.width, h = Math.round(w * canvas.height / canvas.width) || canvas.height;
  return [fitTo(canvas, w, h), w, h];
}

export const round2 = (v) => Math.round(v * 100) / 100;
export const fmt2 = (v) => v.toFixed(2);
export const fmt = (v) => Math.round(v).toLocaleString();
