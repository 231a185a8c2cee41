// The dashboard's DOM-free view of an experiment (web/state.js), fed
// stream messages as the server sends them: `node --test tests/web/`.
import { test } from "node:test";
import assert from "node:assert/strict";
import { apply, canonical, emptyView, reset } from "../../web/state.js";

const snapshot = (events, extra = {}) => ({ type: "snapshot", experiment: { id: "arm7-s1", step: 0, status: "running" }, events, ...extra });
const delta = (events, progress = {}, extra = {}) => ({ type: "delta", progress, events, ...extra });

test("a snapshot starts the view again but keeps the log read from /events, merging its entries", () => {
  const view = emptyView();
  view.log = [{ round: 3, step: 150, action: "goals", goals: [[30, 10]] }];
  view.goals.push({ step: 1, goal: [0, 0] });
  // The stream's copy of the same entry, its fields in another order.
  const changed = apply(view, snapshot([{ type: "intervention", goals: [[30, 10]], action: "goals", step: 150, round: 3 }]));
  assert.deepEqual(changed, { snapshot: true, log: false, status: false });
  assert.equal(view.log.length, 1, "the entry is not shown twice");
  assert.deepEqual(view.goals, []);
  assert.equal(view.info.id, "arm7-s1");
  assert.equal(canonical({ b: [1, { d: 2, c: 3 }], a: null }), canonical({ a: null, b: [1, { c: 3, d: 2 }] }));
});

test("a new intervention says the log changed; a status event that the status did", () => {
  const view = emptyView();
  apply(view, snapshot([]));
  const changed = apply(view, delta([{ type: "intervention", round: 9, step: 450, action: "pause" }, { type: "status", status: "paused", step: 450 }]));
  assert.deepEqual(changed, { snapshot: false, log: true, status: true });
  assert.equal(view.info.status, "paused");
  assert.equal(view.info.type, undefined, "the event's type is not a field of the experiment");
});

test("a social goal is drawn pending once, then reached, whether the log or the learner announced it first", () => {
  const view = emptyView();
  apply(view, snapshot([]));
  apply(view, delta([{ type: "intervention", round: 1, step: 50, action: "goals", goals: [[30, 10]] }]));
  apply(view, delta([{ type: "goal-chosen", mode: "social", goal: [30, 10] }]));
  assert.deepEqual(view.social, [{ goal: [30, 10], reached: null }]);
  apply(view, delta([{ type: "attempt-finished", mode: "social", step: 120, goal: [30, 10], reached: [29.5, 10.2], competence: -0.01 }]));
  assert.deepEqual(view.social, [{ goal: [30, 10], reached: [29.5, 10.2] }]);
  assert.deepEqual(view.goals, [], "a social goal is not one the learner chose");
  apply(view, delta([{ type: "attempt-finished", mode: "interest", step: 170, goal: [5, 5], reached: [4, 4], competence: -0.1 }]));
  assert.equal(view.goals.length, 1);
});

test("each region's interest curve comes from the attempts filed in it, the last thousand kept", () => {
  const view = emptyView();
  apply(view, snapshot([]));
  const attempt = (step, region, interest) => ({ type: "attempt-finished", mode: "interest", step, goal: [1, 1], reached: [1, 1], competence: -0.1, region, interest });
  for (let step = 0; step < 1200; step++) apply(view, delta([attempt(step, step % 2, step / 1000)], { step }, { leaves: [{ id: 0, interest: 9 }] }));
  // SAGG-Random files no attempt in a region: no curve.
  apply(view, delta([{ ...attempt(1200, null, null), region: null }]));
  const s = view.interest.get(0);
  assert.equal(s.length, 600, "the leaves' refreshes add no point");
  assert.deepEqual(s[0], [0, 0]);
  assert.deepEqual(s.at(-1), [1198, 1.198]);
  for (let step = 1200; step < 2500; step++) apply(view, delta([attempt(step, 1, 0.5)]));
  assert.equal(view.interest.get(1).length, 1000);
  assert.deepEqual(view.interest.get(1).at(-1), [2499, 0.5]);
  assert.equal(view.interest.size, 2);
});

test("the clock's ψ keeps one point per step, and the playground's stages each once", () => {
  const view = emptyView();
  apply(view, snapshot([
    { type: "maturation", step: 10, psi: 0.1, radius: 2 },
    { type: "maturation", step: 10, psi: 0.2 },
    { type: "maturation", step: 11, psi: 0.3 },
    { type: "developmental-stage", stage: 1, from: 5 },
    { type: "developmental-stage", stage: 1, from: 5 },
  ]));
  assert.deepEqual(view.psi, [[10, 0.1], [11, 0.3]]);
  assert.equal(view.radius, 2);
  assert.equal(view.devStages.length, 1);
  reset(view);
  assert.deepEqual(view.psi, []);
  assert.equal(view.info, null);
});
