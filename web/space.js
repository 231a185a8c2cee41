// The big canvas: the goal space S′ (or IAC's SM(t)) with the goals, the
// histogram, the region tree's leaves, social goals, demonstrations and
// islands; a click gives a goal, a demonstration or an island.

import { api } from "./api.js";
import { canvasSize, competenceColour as colourOf, drawAxes, fmtTick, frame } from "./plane.js";
import { $, fitTo, round2, say, schedule, view } from "./page.js";

// The space the big canvas draws: S′, where goal-babbling strategies choose
// goals, or IAC's SM(t), where it chooses actions.
const sensorimotor = () => !!view.info?.sensorimotor;
const space = () => view.info.sensorimotor?.space ?? view.info.goal_space;
const axes = () => view.info.sensorimotor?.axes ?? view.info.goal_axes ?? [];

let dims = [0, 1];
export function setupProjection() {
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


// For the browser test: where the point (x, y) of the space shown is drawn, in CSS pixels.
window.babbleSpacePixel = (x, y) => { const c = $("goal-space"); const f = frameOf(c._w, c._h); return [f.px(x), f.py(y)]; };

// Competence from min_C (the config's floor of γ: red) to 0 (green).
const competenceColour = (c, a = 1) => colourOf(c, view.info?.competence_min, a);

export function drawSpace() {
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
export function renderIslands() {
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
