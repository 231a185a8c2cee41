// babble's dashboard: one experiment's live view over its WebSocket stream,
// and its controls over the JSON API (/api/openapi.json). Everything drawn
// comes from the engine's events; nothing is computed but views of them
// (histogram counts, rolling means for the curves). This module lists the
// experiments, creates them, follows the one shown and draws each frame:
// state.js holds what the page knows, space.js, body.js and curves.js draw
// it, controls.js steers it.

import { api, streamUrl, token } from "./api.js";
import { drawBehaviour, drawCompetence, drawErrorCurve, drawInterest, drawPsi, refreshOverlays, renderOverlayChoices } from "./curves.js";
import { drawGait, drawPose } from "./body.js";
import { renderLog, renderProgress } from "./controls.js";
import { $, fmt, onDraw, say, schedule, view } from "./page.js";
import { drawSpace, renderIslands, setupProjection } from "./space.js";
import { apply, reset } from "./state.js";

// ---- experiments and presets -----------------------------------------------

let experiments = [];

async function refreshList() {
  try {
    experiments = await api("GET", "/experiments");
  } catch (e) {
    return say(`server unreachable: ${e.message}`);
  }
  const sel = $("experiment");
  const keep = view.id;
  sel.replaceChildren(...experiments.map((x) => {
    const o = document.createElement("option");
    o.value = x.id;
    o.textContent = `${x.id} — ${x.status}${x.status === "running" ? `, ${fmt(x.steps_per_s)} steps/s` : ""}`;
    return o;
  }));
  if (keep) sel.value = keep;
  if (!view.id && experiments.length) {
    // The address names the experiment shown, so a reload or a shared link keeps it.
    const named = decodeURIComponent(location.hash.slice(1));
    const first = experiments.find((x) => x.id === named) || experiments.find((x) => x.status === "running") || experiments[0];
    select(first.id);
  }
  renderOverlayChoices(experiments);
}

async function loadPresets() {
  const presets = await api("GET", "/presets");
  $("preset").replaceChildren(...presets.map((p) => {
    const o = document.createElement("option");
    o.value = p.name;
    o.textContent = `${p.name} (${p.steps.toLocaleString()} steps)`;
    return o;
  }));
  $("preset").value = presets.some((p) => p.name === "arm15-sagg-riac") ? "arm15-sagg-riac" : presets[0]?.name;
}

$("create").addEventListener("submit", async (ev) => {
  ev.preventDefault();
  try {
    const speed = Number($("new-speed").value);
    const steps = Number($("new-steps").value);
    if (!(speed >= 0)) return say("speed must be a number ≥ 0 steps/s (0: no cap)");
    if ($("new-steps").value !== "" && !(Number.isInteger(steps) && steps >= 1)) return say("steps must be a whole number ≥ 1 (empty: the preset's)");
    const body = { preset: $("preset").value, seed: Number($("seed").value) || 0, speed: speed > 0 ? speed : null, paused: $("new-paused").checked };
    if ($("new-steps").value !== "") body.overrides = { steps };
    const r = await api("POST", "/experiments", body);
    await refreshList();
    select(r.id);
    say(`created ${r.id}`, true);
  } catch (e) {
    say(e.message);
  }
});

$("experiment").addEventListener("change", (ev) => select(ev.target.value));

// ---- the stream ------------------------------------------------------------

let socket = null;
// For the browser test: drop the stream, as a network failure would.
window.babbleDropStream = () => socket?.close();

function select(id) {
  if (view.id === id && socket) return;
  view.id = id;
  $("experiment").value = id;
  history.replaceState(null, "", `${location.pathname}${location.search}#${encodeURIComponent(id)}`);
  if (socket) { socket.onclose = null; socket.close(); }
  reset(view);
  say("");
  connect();
  api("GET", `/experiments/${id}/events`).then((log) => { view.log = log; renderLog(); }, () => {});
  renderFiles();
}

function connect() {
  const id = view.id;
  socket = new WebSocket(streamUrl(id));
  socket.onmessage = (m) => onMessage(JSON.parse(m.data));
  socket.onclose = () => { if (view.id === id) setTimeout(() => view.id === id && connect(), 1000); };
}

function onMessage(msg) {
  const changed = apply(view, msg);
  if (changed.snapshot) {
    setupProjection();
    renderOverlayChoices(experiments);
  }
  if (changed.log) renderLog();
  if (changed.status) renderFiles();
  renderIslands();
  renderProgress();
  schedule();
}

async function renderFiles() {
  if (!view.id) return;
  try {
    const files = await api("GET", `/experiments/${view.id}/files`);
    const base = `/api/experiments/${encodeURIComponent(view.id)}`;
    const query = token ? `?token=${encodeURIComponent(token)}` : "";
    const link = (href, text) => {
      const a = document.createElement("a");
      a.href = href;
      a.textContent = text;
      return a;
    };
    const all = link(`${base}/archive${query}`, "the whole run folder (.zip)");
    all.id = "archive";
    $("files").replaceChildren(all, ...files.map((f) => link(`${base}/files/${f}${query}`, f)));
  } catch (_) { /* the list refreshes again soon */ }
}

// ---- drawing ---------------------------------------------------------------

function draw() {
  view.draws++;
  drawSpace();
  drawPose();
  drawGait();
  drawErrorCurve();
  drawCompetence();
  drawInterest();
  drawPsi();
  drawBehaviour();
}
onDraw(draw);

// ---- start -----------------------------------------------------------------

loadPresets().catch((e) => say(e.message));
api("GET", "/health").then((h) => {
  if (h.rerun_viewer) { $("rerun-link").href = h.rerun_viewer; $("rerun-link").hidden = false; }
}, () => {});
refreshList();
setInterval(refreshList, 2000);
setInterval(refreshOverlays, 5000);
window.addEventListener("resize", schedule);
