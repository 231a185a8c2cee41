// The controls of the experiment shown: pause, resume, step, stop, more
// steps, the speed cap, p1/p2/p3, the region tree's and IAC's parameters,
// and the readouts that go with them (progress, the intervention log).

import { api } from "./api.js";
import { $, act, fmt, fmt2, round2, say, view } from "./page.js";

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


export function renderProgress() {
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

export function renderLog() {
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

