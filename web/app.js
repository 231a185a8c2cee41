// babble's dashboard: one experiment's live view over its WebSocket stream,
// and its controls over the JSON API (/api/openapi.json). Everything drawn
// here comes from the engine's events; nothing is computed but views of them
// (histogram counts, rolling means for the curves). What the page knows of
// the experiment is in state.js; this file draws it and wires the controls.

import { api, streamUrl, token } from "./api.js";
import { LineChart } from "./chart.js";
import { canvasSize, competenceColour as colourOf, drawAxes, fitTo as fitCanvas, fmtTick, frame } from "./plane.js";
import { rollingMean, spans } from "./series.js";
import { apply, emptyView, reset } from "./state.js";

const $ = (id) => document.getElementById(id);

const view = emptyView();
window.babble = view; // for the browser test and for poking from the console

// ---- the API ---------------------------------------------------------------

function say(text, ok = false) {
  const m = $("message");
  m.textContent = text;
  m.className = ok ? "message ok" : "message";
}

const act = (path, body) => api("POST", `/experiments/${view.id}${path}`, body).then(
  (r) => say(`${path.slice(1)} landed at round ${r.round}, step ${r.step}`, true),
  (e) => say(e.message));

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
  renderOverlayChoices();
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
    renderOverlayChoices();
  }
  if (changed.log) renderLog();
  if (changed.status) renderFiles();
  renderIslands();
  renderProgress();
  schedule();
}

// ---- controls --------------------------------------------------------------

$("pause").onclick = () => act("/pause");
$("resume").onclick = () => act("/resume");
$("step").onclick = () => act("/step", { rounds: 1 });
$("stop").onclick = () => act("/stop");
$("continue").onclick = (ev) => {
  ev.preventDefault();
  const steps = Number($("more-steps").value);
  if (!Number.isInteger(steps) || steps < 1) return say("more steps must be a whole number ≥ 1");
  act("/continue", { steps });
};
$("speed").addEventListener("change", (ev) => {
  const v = Number(ev.target.value);
  if (!Number.isFinite(v) || v < 0) {
    ev.target.value = view.info?.speed || 0;
    return say("speed must be a number ≥ 0 steps/s (0: no cap)");
  }
  act("/speed", { steps_per_s: v > 0 ? v : null });
});

const P = ["p1", "p2", "p3"];
let dragging = false;
for (const p of P) {
  const el = $(p);
  el.addEventListener("input", () => { dragging = true; rebalance(p); });
  el.addEventListener("change", async () => {
    dragging = false;
    const v = P.map((q) => Number($(q).value));
    v[2] = Math.max(0, 1 - v[0] - v[1]);
    try {
      const r = await api("PATCH", `/experiments/${view.id}/params`, { p1: v[0], p2: v[1], p3: v[2] });
      say(`p1/p2/p3 = ${fmt2(r.modes.p1)}/${fmt2(r.modes.p2)}/${fmt2(r.modes.p3)} ${r.landed.length ? `from round ${r.landed[0].round}` : "(unchanged)"}`, true);
    } catch (e) {
      say(e.message);
    }
  });
}

// Moving one probability shares the difference among the other two in
// proportion to their values, so the three always sum to 1.
function rebalance(moved) {
  const others = P.filter((q) => q !== moved);
  const v = Number($(moved).value);
  const a = Number($(others[0]).value), b = Number($(others[1]).value);
  const rest = 1 - v;
  const sum = a + b;
  const na = sum > 0 ? rest * a / sum : rest / 2;
  $(others[0]).value = round2(na);
  $(others[1]).value = round2(rest - round2(na));
  for (const q of P) $(`${q}-out`).value = fmt2(Number($(q).value));
}

// The region tree's parameters the dashboard retunes (PATCH /params).
const TREE = ["g_max", "zeta", "mean_weight"];
const treeText = (r) => `g_max ${r.g_max}, ζ ${r.zeta}, split weight ${r.mean_weight}`;

// A box per live parameter (a number, or a check box for a switch): a change
// is sent alone as PATCH /params, and the answer's values are said.
const boxValue = (el) => el.type === "checkbox" ? el.checked : Number(el.value);
function showValue(el, v) {
  if (document.activeElement === el) return;
  if (el.type === "checkbox") el.checked = v; else el.value = v;
}
function retune(keys, describe) {
  for (const k of keys) {
    $(k).addEventListener("change", async (ev) => {
      try {
        const r = await api("PATCH", `/experiments/${view.id}/params`, { [k]: boxValue(ev.target) });
        say(`${describe(r)} ${r.landed.length ? `from round ${r.landed[0].round}` : "(unchanged)"}`, true);
      } catch (e) {
        say(e.message);
      }
    });
  }
}
retune(TREE, (r) => treeText(r.regions));

// IAC's parameters the dashboard retunes (PATCH /params).
const IAC = ["epsilon", "c1", "tau", "theta", "candidates", "split"];
const iacText = (p) => `ε ${p.epsilon}, C1 ${p.c1}, τ ${p.tau}, θ ${p.theta}, ${p.candidates} candidates${p.split ? "" : ", no split"}`;

retune(IAC, (r) => iacText(r.iac));

function renderProgress() {
  const x = view.info;
  if (!x) return;
  const st = $("status");
  st.textContent = x.status;
  st.className = `status ${x.status}`;
  const evaluating = x.evaluating ? ` · evaluating ${x.evaluating[0]}/${x.evaluating[1]} test goals` : "";
  $("progress").textContent = `step ${x.step.toLocaleString()} / ${x.budget.toLocaleString()} · ${x.rounds.toLocaleString()} rounds · ${fmt(x.steps_per_s)} steps/s${x.speed ? ` (cap ${fmt(x.speed)})` : ""}${evaluating} · ${x.strategy}, ${x.dofs} DOF`;
  $("modes").hidden = !x.modes;
  if (x.modes && !dragging) {
    for (const p of P) { $(p).value = x.modes[p]; $(`${p}-out`).value = fmt2(x.modes[p]); }
  }
  $("tree-params").hidden = !x.regions;
  if (x.regions) {
    for (const k of TREE) showValue($(k), x.regions[k]);
  }
  $("iac-params").hidden = !x.iac;
  if (x.iac) {
    for (const k of IAC) showValue($(k), x.iac[k]);
  }
  if (document.activeElement !== $("speed")) $("speed").value = x.speed || 0;
  const live = ["running", "paused", "resuming"].includes(x.status);
  $("pause").disabled = x.status !== "running";
  $("resume").disabled = !(x.status === "paused" || x.status === "interrupted");
  $("step").disabled = !live;
  $("stop").disabled = !live;
  // A finished run is continued; one a person stopped is not.
  $("continue").disabled = !(live || x.status === "finished");
  $("continue").textContent = x.status === "finished" ? "Continue" : "Add";
}

function renderLog() {
  $("log").replaceChildren(...view.log.map((x) => {
    const li = document.createElement("li");
    const { round, step, action, ...rest } = x;
    const detail = action === "modes" ? `p1 ${fmt2(rest.modes.p1)}, p2 ${fmt2(rest.modes.p2)}, p3 ${fmt2(rest.modes.p3)}`
      : action === "goals" ? rest.goals.map((g) => `(${g.map((v) => v.toFixed(1)).join(", ")})`).join(" ") + (rest.island ? " opening an island" : "")
      : action === "remove-island" ? `island ${rest.island}`
      : action === "regions" ? treeText(rest.params)
      : action === "iac" ? iacText(rest.params)
      : action === "demonstrations" ? rest.commands.map((c) => c.length > 6 ? `(a posture of ${c.length} joints)` : `(${c.map((v) => v.toFixed(2)).join(", ")})`).join(" ")
      : action === "speed" ? (rest.steps_per_s ? `${rest.steps_per_s} steps/s` : "no cap")
      : action === "step" ? `${rest.rounds} round(s)`
      : action === "extend" ? `+${rest.steps.toLocaleString()} steps` : "";
    li.textContent = `round ${round} · step ${step.toLocaleString()} · ${action} ${detail}`;
    return li;
  }));
  $("log").scrollTop = $("log").scrollHeight;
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

let pending = false;
function schedule() {
  if (pending) return;
  pending = true;
  requestAnimationFrame(() => { pending = false; draw(); });
}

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

// A canvas's context at its CSS width, keeping the shape its attributes give.
function fit(canvas) {
  const w = canvas.clientWidth || canvas.width, h = Math.round(w * canvas.height / canvas.width) || canvas.height;
  return [fitTo(canvas, w, h), w, h];
}

// The space the big canvas draws: S′, where goal-babbling strategies choose
// goals, or IAC's SM(t), where it chooses actions.
const sensorimotor = () => !!view.info?.sensorimotor;
const space = () => view.info.sensorimotor?.space ?? view.info.goal_space;
const axes = () => view.info.sensorimotor?.axes ?? view.info.goal_axes ?? [];

let dims = [0, 1];
function setupProjection() {
  const n = space().length;
  $("space-title").textContent = sensorimotor() ? "Sensorimotor space SM(t)" : "Goal space S′";
  $("space-hint-goals").hidden = sensorimotor();
  $("demonstrate-label").hidden = !teachable();
  if (!teachable()) $("demonstrate").checked = false;
  $("island-label").hidden = !islandable();
  if (!islandable()) $("island").checked = false;
  $("space-hint-actions").hidden = !sensorimotor();
  $("projection-label").hidden = n <= 2;
  if (n > 2) {
    const pairs = [];
    for (let i = 0; i < n; i++) for (let j = i + 1; j < n; j++) pairs.push([i, j]);
    $("projection").replaceChildren(...pairs.map(([i, j]) => {
      const o = document.createElement("option");
      o.value = `${i},${j}`;
      const names = axes();
      o.textContent = `${names[i] ?? `dim ${i}`} × ${names[j] ?? `dim ${j}`}`;
      return o;
    }));
  }
  dims = view.info.sensorimotor?.view ?? [0, 1];
  if (n > 2) $("projection").value = dims.join(",");
}
$("projection").addEventListener("change", (ev) => { dims = ev.target.value.split(",").map(Number); schedule(); });
for (const id of ["window", "show-hist", "show-regions", "show-goals"]) $(id).addEventListener("change", schedule);

// The mapping between the space shown and the big canvas's pixels.
const frameOf = (w, h) => frame(space(), dims, w, h);

// The big canvas's size for the space shown, set as its CSS size.
function sizeSpace(canvas) {
  const [w, h] = canvasSize(space(), dims, canvas.parentElement.clientWidth, innerHeight);
  canvas.style.width = `${w}px`;
  canvas.style.height = `${h}px`;
  return [w, h];
}

const fitTo = (canvas, w, h) => fitCanvas(canvas, w, h, window.devicePixelRatio || 1);

// For the browser test: where the point (x, y) of the space shown is drawn, in CSS pixels.
window.babbleSpacePixel = (x, y) => { const c = $("goal-space"); const f = frameOf(c._w, c._h); return [f.px(x), f.py(y)]; };

// Competence from min_C (the config's floor of γ: red) to 0 (green).
const competenceColour = (c, a = 1) => colourOf(c, view.info?.competence_min, a);

function drawSpace() {
  const canvas = $("goal-space");
  if (!view.info) return;
  const [w, h] = sizeSpace(canvas);
  const g = fitTo(canvas, w, h);
  const f = frameOf(w, h);
  const [a, b] = dims;
  g.strokeStyle = "#999";
  g.strokeRect(f.px(f.x0), f.py(f.y1), (f.x1 - f.x0) * f.sx, (f.y1 - f.y0) * f.sy);
  drawAxes(g, f, dims, axes());
  $("competence-floor").textContent = fmtTick(view.info.competence_min ?? -1);
  const n = Number($("window").value);
  // Points: the goals chosen in S′ with their competence, or IAC's actions
  // in SM(t) with their prediction error as a competence (−error, at most 1).
  const all = sensorimotor() ? view.actions.map((x) => ({ goal: x.command, competence: -Math.min(1, x.error) })) : view.goals;
  const goals = n > 0 ? all.slice(-n) : all;
  // The histogram: 20 cells across the shorter side, square on the screen;
  // a cell's shade grows with the square root of its count against the
  // fullest cell's, so that one goal alone leaves hardly a mark.
  $("hist-key").textContent = "";
  if ($("show-hist").checked && goals.length) {
    const cell = Math.min((f.x1 - f.x0) * f.sx, (f.y1 - f.y0) * f.sy) / 20;
    const cx = cell / f.sx, cy = cell / f.sy;
    const nx = Math.ceil((f.x1 - f.x0) / cx - 1e-9), ny = Math.ceil((f.y1 - f.y0) / cy - 1e-9);
    const count = new Uint32Array(nx * ny);
    let max = 1;
    for (const q of goals) {
      const i = Math.min(nx - 1, Math.floor((q.goal[a] - f.x0) / cx)), j = Math.min(ny - 1, Math.floor((q.goal[b] - f.y0) / cy));
      if (i >= 0 && j >= 0) max = Math.max(max, ++count[j * nx + i]);
    }
    for (let j = 0; j < ny; j++) for (let i = 0; i < nx; i++) {
      const c = count[j * nx + i];
      if (!c) continue;
      g.fillStyle = `rgba(35, 100, 170, ${0.65 * Math.sqrt(c / max)})`;
      const top = Math.min(f.y1, f.y0 + (j + 1) * cy), right = Math.min(f.x1, f.x0 + (i + 1) * cx);
      g.fillRect(f.px(f.x0 + i * cx), f.py(top), (right - f.x0 - i * cx) * f.sx, (top - f.y0 - j * cy) * f.sy);
    }
    const unit = (v) => (Math.abs(v) >= 10 ? v.toFixed(0) : v.toFixed(2));
    $("hist-key").textContent = ` Histogram: cells of ${unit(cx)} × ${unit(cy)}, the darkest holds ${max} goal${max === 1 ? "" : "s"}.`;
  }
  if (view.info.reach && space().length === 2) {
    const r = view.info.reach;
    g.strokeStyle = "#2e7d32";
    g.lineWidth = 1.5;
    g.beginPath();
    g.arc(f.px(0), f.py(0), r * f.sx, -Math.PI / 2, Math.PI / 2);
    g.closePath();
    g.stroke();
    g.lineWidth = 1;
  }
  if ($("show-regions").checked && view.leaves.length) {
    // SM(t)'s leaves overlap once projected: each is shaded lightly, so the
    // projection of a region of high learning progress (negative: none) stands out.
    const top = Math.max(...view.leaves.map((l) => l.interest), 1e-9);
    const alpha = sensorimotor() ? 0.15 : 0.35;
    for (const l of view.leaves) {
      const [lx, hx] = l.bounds[a], [ly, hy] = l.bounds[b];
      g.fillStyle = `rgba(255, 152, 0, ${alpha * Math.max(0, l.interest) / top})`;
      g.fillRect(f.px(lx), f.py(hy), (hx - lx) * f.sx, (hy - ly) * f.sy);
      g.strokeStyle = "rgba(80, 80, 80, .55)";
      g.strokeRect(f.px(lx), f.py(hy), (hx - lx) * f.sx, (hy - ly) * f.sy);
    }
  }
  if ($("show-goals").checked) {
    for (const q of goals) {
      g.fillStyle = competenceColour(q.competence, 0.8);
      g.fillRect(f.px(q.goal[a]) - 1.5, f.py(q.goal[b]) - 1.5, 3, 3);
    }
  }
  // McSAGG-RIAC's goal space: seeds, and the first seed's sphere (eq. 8).
  for (const [i, sd] of view.seeds.entries()) {
    const x = f.px(sd.point[a]), y = f.py(sd.point[b]);
    g.strokeStyle = sd.social ? "#c2185b" : "#6a1b9a";
    g.beginPath(); g.moveTo(x - 5, y); g.lineTo(x + 5, y); g.moveTo(x, y - 5); g.lineTo(x, y + 5); g.stroke();
    if (i === 0 && view.radius) {
      g.setLineDash([4, 3]);
      g.beginPath(); g.ellipse(x, y, view.radius * f.sx, view.radius * f.sy, 0, 0, 2 * Math.PI); g.stroke();
      g.setLineDash([]);
    }
  }
  for (const s of view.social) {
    const x = f.px(s.goal[a]), y = f.py(s.goal[b]);
    if (s.reached) {
      g.strokeStyle = "rgba(194, 24, 91, .8)";
      g.beginPath(); g.moveTo(x, y); g.lineTo(f.px(s.reached[a]), f.py(s.reached[b])); g.stroke();
      g.fillStyle = "#c2185b";
      g.beginPath(); g.arc(f.px(s.reached[a]), f.py(s.reached[b]), 2.5, 0, 2 * Math.PI); g.fill();
    }
    g.fillStyle = s.reached ? "#c2185b" : "#ff4081";
    g.beginPath(); g.moveTo(x, y - 6); g.lineTo(x + 5, y); g.lineTo(x, y + 6); g.lineTo(x - 5, y); g.closePath(); g.fill();
  }
  canvas.dataset.goals = goals.length;
  canvas.dataset.leaves = view.leaves.length;
  // Demonstrations: a teal square where each took the hand.
  for (const d of view.demos) {
    if (d.reached.length <= Math.max(a, b)) continue;
    const x = f.px(d.reached[a]), y = f.py(d.reached[b]);
    g.strokeStyle = "#00897b"; g.lineWidth = 2;
    g.strokeRect(x - 4, y - 4, 8, 8);
    g.lineWidth = 1;
  }
  // Islands: a dashed teal circle of their current radius, numbered.
  const islands = view.info.islands ?? [];
  for (const i of islands) {
    if (i.center.length <= Math.max(a, b)) continue;
    const x = f.px(i.center[a]), y = f.py(i.center[b]);
    g.strokeStyle = "#00897b"; g.setLineDash([5, 4]); g.lineWidth = 1.5;
    g.beginPath(); g.ellipse(x, y, i.radius * f.sx, i.radius * f.sy, 0, 0, 2 * Math.PI); g.stroke();
    g.setLineDash([]); g.lineWidth = 1;
    g.fillStyle = "#00695c"; g.font = "11px sans-serif";
    g.fillText(`island ${i.id}`, x + 4, y - 4);
  }
  canvas.dataset.social = view.social.length;
  canvas.dataset.demos = view.demos.length;
  canvas.dataset.islands = islands.length;
}

// Islands of exploration (SAGG-RIAC, SAGG-Random; McSAGG-RIAC's are its seeds).
const islandable = () => ["sagg-riac", "sagg-random", "mcsagg-riac"].includes(view.info?.strategy);

// The open islands, from the status: the list is rebuilt only when which
// islands are open changes (a click on a button must not meet a new one),
// their growing radius and fading bonus are updated in place.
function renderIslands() {
  const open = view.info?.islands ?? [];
  $("islands-panel").hidden = !view.info?.islands;
  const list = $("islands");
  const ids = open.map((i) => i.id).join(",");
  if (list.dataset.ids !== ids) {
    list.dataset.ids = ids;
    list.replaceChildren(...open.map((i) => {
      const li = document.createElement("li");
      li.dataset.island = i.id;
      const text = document.createElement("span");
      const remove = document.createElement("button");
      remove.textContent = "remove";
      remove.title = `close island ${i.id}: its goals stop at the next round`;
      remove.onclick = async () => {
        try {
          const res = await api("DELETE", `/experiments/${view.id}/islands/${i.id}`);
          say(`island ${i.id} removed at round ${res.round}`, true);
        } catch (e) {
          say(e.message);
        }
      };
      li.append(text, " ", remove);
      return li;
    }));
    if (!open.length) list.replaceChildren(Object.assign(document.createElement("li"), { textContent: "none open: tick island and click the goal space" }));
  }
  for (const i of open) {
    const span = list.querySelector(`li[data-island="${i.id}"] span`);
    if (span) span.textContent = `island ${i.id} at (${i.center.map((v) => v.toFixed(1)).join(", ")}) · r ${i.radius.toFixed(1)} · ${i.goals} goals · share ${i.share.toFixed(3)} · progress ${i.progress.toFixed(3)} · since step ${i.opened_at.toLocaleString()}`;
  }
}

// Demonstrate mode (the arm bodies and the quadruped): a click asks the
// body's teacher for a command reaching that point (the arm's inverse
// kinematics, the quadruped's synergy library) and gives it as a demonstration.
const teachable = () => ["arm", "episodic-arm", "quadruped"].includes(view.info?.body);

$("goal-space").addEventListener("click", async (ev) => {
  if (!view.info) return;
  if (sensorimotor()) return say("IAC chooses whole actions, not goals: demonstrate one with POST /api/experiments/{id}/demonstrations");
  const canvas = ev.currentTarget;
  const r = canvas.getBoundingClientRect();
  const f = frameOf(canvas._w, canvas._h);
  const px = (ev.clientX - r.left) * canvas._w / r.width, py = (ev.clientY - r.top) * canvas._h / r.height;
  const goal = space().map(([lo, hi]) => (lo + hi) / 2);
  goal[dims[0]] = round2(f.gx(px));
  goal[dims[1]] = round2(f.gy(py));
  if ($("demonstrate").checked && teachable()) {
    try {
      const res = await api("POST", `/experiments/${view.id}/demonstrations`, { at: [goal] });
      say(`demonstration of (${goal.map((v) => v.toFixed(1)).join(", ")}) given at round ${res.round}`, true);
    } catch (e) {
      say(e.message);
    }
    return;
  }
  try {
    const island = $("island").checked && islandable();
    const res = await api("POST", `/experiments/${view.id}/goals`, island ? { goals: [goal], island } : { goals: [goal] });
    say(`goal (${goal.map((v) => v.toFixed(1)).join(", ")}) given${island ? ", opening an island," : ""} at round ${res.round}`, true);
  } catch (e) {
    say(e.message);
  }
});

function drawPose() {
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

const PRIMITIVES = ["bash", "bite", "turn-head", "vocalize"];
const LOOKING = ["nothing", "ear", "toy", "adult"];

function drawBehaviour() {
  const panel = $("behaviour-panel");
  panel.hidden = view.info?.body !== "playground";
  // IAC chooses actions, not goals: no competence curve, no goal-space tree.
  $("competence-panel").hidden = $("interest-panel").hidden = !panel.hidden;
  if (panel.hidden) return;
  const end = view.info.step;
  const stages = view.devStages.slice().sort((a, b) => a.from - b.from);
  const shade = spans(stages.map((s) => s.from), end);
  const series = (names, key) => names.map((name, i) => ({ label: name, points: view.behaviour.map((b) => [b.step, b[key][i]]), colour: palette[i] }));
  curve("primitives-curve", { x: "action", y: "share using it", ymin: 0, ymax: 1, height: 180 }).set(series(PRIMITIVES, "primitives"), { shade });
  curve("looking-curve", { x: "action", y: "share looking at it", ymin: 0, ymax: 1, height: 180 }).set(series(LOOKING, "looking"), { shade });
  $("stages-text").textContent = stages.length
    ? `Stages (Table 1): ${stages.map((s) => `${s.stage} (${s.pattern}) from action ${s.from}`).join(" · ")}`
    : "No stage yet: no pattern of Table 1 is more frequent than under random choice.";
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

function drawGait() {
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

const palette = ["#2364aa", "#c62828", "#2e7d32", "#ef6c00", "#6a1b9a", "#00838f", "#5d4037"];

// The curves, made when first drawn (uPlot measures its host then).
const charts = {};
window.babbleCharts = charts; // for the browser test: each curve's uPlot is `.plot`
function curve(id, options) {
  return (charts[id] ??= new LineChart($(id), options));
}

// The error is a distance in the goal space's units (the arm's: those of its
// length, 50); the quadruped's mixes lengths and an angle, so it is scaled.
const errorUnit = () => (view.info?.body === "quadruped" ? "mean scaled distance" : "mean distance");

function drawErrorCurve() {
  const series = [{ label: view.id ?? "this run", points: view.evals.map((e) => [e.step, e.mean]), colour: palette[0], width: 2 }];
  let i = 1;
  for (const [id, evals] of overlays) series.push({ label: id, points: evals, colour: palette[i++ % palette.length] });
  curve("error-curve", { y: errorUnit(), ymin: 0, empty: "no evaluation yet: the first one runs at step 0" }).set(series);
}

function drawCompetence() {
  const points = rollingMean(view.goals.map((q) => [q.step, q.competence]), 20);
  curve("competence-curve", { y: "competence γ", ymax: 0, empty: "no goal reached for yet" }).set([{ label: "mean of the last 20 goals", points, colour: palette[2] }]);
}

function drawInterest() {
  const current = view.leaves.slice().sort((a, b) => b.interest - a.interest).slice(0, 5);
  curve("interest-curve", { y: "interest", ymin: 0, empty: "no region has an interest yet" })
    .set(current.map((l, i) => ({ label: `region ${l.id}`, points: view.interest.get(l.id) || [], colour: palette[i] })));
}

// ψ(t) with its evolution stages shaded (each lasts until the next stage
// begins) and ψ_max, where the clock stops, as a dashed line.
function drawPsi() {
  $("psi-panel").hidden = !view.psi.length;
  if (!view.psi.length) return;
  const end = view.info ? view.info.step : view.psi[view.psi.length - 1][0];
  const shade = spans(view.stages.map((st) => st.from), end).filter((_, i) => view.stages[i].kind === "evolution");
  const lines = view.info?.psi_max != null ? [{ y: view.info.psi_max, colour: "#6a1b9a", label: "ψ_max" }] : [];
  curve("psi-curve", { y: "ψ", ymin: 0 }).set([{ label: "ψ(t)", points: view.psi, colour: palette[4] }], { shade, lines });
}

// ---- comparing experiments: other runs' error curves over this one --------

const overlays = new Map(); // id -> [[step, mean]]
const chosen = new Set();

// Only runs of the same body: their errors are in the same units. A run
// ticked for another experiment is dropped when this one's body differs.
function renderOverlayChoices() {
  const box = $("overlay");
  const body = view.info?.body;
  const others = experiments.filter((x) => x.id !== view.id && body && x.body === body);
  for (const id of [...chosen]) {
    if (!others.some((x) => x.id === id)) { chosen.delete(id); overlays.delete(id); }
  }
  box.replaceChildren(...others.map((x) => {
    const l = document.createElement("label");
    const c = document.createElement("input");
    c.type = "checkbox";
    c.checked = chosen.has(x.id);
    c.onchange = () => { if (c.checked) chosen.add(x.id); else { chosen.delete(x.id); overlays.delete(x.id); } refreshOverlays(); };
    l.append(c, ` ${x.id}`);
    return l;
  }));
}

async function refreshOverlays() {
  for (const id of chosen) {
    try {
      const res = await fetch(`/api/experiments/${encodeURIComponent(id)}/files/evaluation.csv`, { headers: token ? { authorization: `Bearer ${token}` } : {} });
      if (!res.ok) continue;
      const rows = (await res.text()).trim().split("\n").slice(1).map((r) => r.split(",").map(Number));
      overlays.set(id, rows.map(([step, mean]) => [step, mean]));
    } catch (_) { /* try again on the next refresh */ }
  }
  schedule();
}

// ---- formatting ------------------------------------------------------------

const round2 = (v) => Math.round(v * 100) / 100;
const fmt2 = (v) => v.toFixed(2);
const fmt = (v) => Math.round(v).toLocaleString();
const fmtShort = (v) => (Math.abs(v) >= 1000 ? `${(v / 1000).toFixed(Math.abs(v) >= 1e4 ? 0 : 1)}k` : Math.abs(v) >= 10 ? v.toFixed(0) : v.toFixed(2));

// ---- start -----------------------------------------------------------------

loadPresets().catch((e) => say(e.message));
api("GET", "/health").then((h) => {
  if (h.rerun_viewer) { $("rerun-link").href = h.rerun_viewer; $("rerun-link").hidden = false; }
}, () => {});
refreshList();
setInterval(refreshList, 2000);
setInterval(refreshOverlays, 5000);
window.addEventListener("resize", schedule);
