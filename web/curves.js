// The curves: the test error (with other runs of the same body overlaid),
// the competence, the leaves' interest, ψ(t) and the playground's behaviour,
// each a LineChart (chart.js) made when first drawn.

import { token } from "./api.js";
import { LineChart } from "./chart.js";
import { $, schedule, view } from "./page.js";
import { rollingMean, spans } from "./series.js";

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

export function drawErrorCurve() {
  const series = [{ label: view.id ?? "this run", points: view.evals.map((e) => [e.step, e.mean]), colour: palette[0], width: 2 }];
  let i = 1;
  for (const [id, evals] of overlays) series.push({ label: id, points: evals, colour: palette[i++ % palette.length] });
  curve("error-curve", { y: errorUnit(), ymin: 0, empty: "no evaluation yet: the first one runs at step 0" }).set(series);
}

export function drawCompetence() {
  const points = rollingMean(view.goals.map((q) => [q.step, q.competence]), 20);
  curve("competence-curve", { y: "competence γ", ymax: 0, empty: "no goal reached for yet" }).set([{ label: "mean of the last 20 goals", points, colour: palette[2] }]);
}

export function drawInterest() {
  const current = view.leaves.slice().sort((a, b) => b.interest - a.interest).slice(0, 5);
  curve("interest-curve", { y: "interest", ymin: 0, empty: "no region has an interest yet" })
    .set(current.map((l, i) => ({ label: `region ${l.id}`, points: view.interest.get(l.id) || [], colour: palette[i] })));
}

// ψ(t) with its evolution stages shaded (each lasts until the next stage
// begins) and ψ_max, where the clock stops, as a dashed line.
export function drawPsi() {
  $("psi-panel").hidden = !view.psi.length;
  if (!view.psi.length) return;
  const end = view.info ? view.info.step : view.psi[view.psi.length - 1][0];
  const shade = spans(view.stages.map((st) => st.from), end).filter((_, i) => view.stages[i].kind === "evolution");
  const lines = view.info?.psi_max != null ? [{ y: view.info.psi_max, colour: "#6a1b9a", label: "ψ_max" }] : [];
  curve("psi-curve", { y: "ψ", ymin: 0 }).set([{ label: "ψ(t)", points: view.psi, colour: palette[4] }], { shade, lines });
}

const PRIMITIVES = ["bash", "bite", "turn-head", "vocalize"];
const LOOKING = ["nothing", "ear", "toy", "adult"];

export function drawBehaviour() {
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

// ---- comparing experiments: other runs' error curves over this one --------

const overlays = new Map(); // id -> [[step, mean]]
const chosen = new Set();

// Only runs of the same body: their errors are in the same units. A run
// ticked for another experiment is dropped when this one's body differs.
export function renderOverlayChoices(experiments) {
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

export async function refreshOverlays() {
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
