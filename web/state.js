// What the dashboard knows of one experiment, built from its stream's
// messages (GET /api/experiments/{id}/stream): the goals, evaluations,
// leaves, interventions and the rest, as the page draws them. DOM-free, so
// that `node --test tests/web/` checks it; app.js renders what it says changed.

// The fields a snapshot starts again from.
function fresh() {
  return {
    info: null,
    goals: [], // {step, goal, reached, competence, mode}
    evals: [], // {step, mean, median}
    leaves: [], // {id, bounds, interest, samples}
    interest: new Map(), // region id -> [[step, interest]] after each attempt filed there, the last INTEREST_POINTS
    pose: [],
    log: [], // interventions as logged
    social: [], // {goal, reached|null}
    psi: [], // [step, psi] where the strategy has a clock (McSAGG-RIAC)
    stages: [], // {from, kind} as the clock's stage detection reports them
    seeds: [], // goal-space seeds {point, social}
    radius: null, // R_goal of the first seed's sphere now
    behaviour: [], // the playground's behaviour measures
    devStages: [], // the playground's stages, each once
    action: null, // IAC's last action
    actions: [], // {command, error}, the last ACTIONS of them
    demos: [], // {reached, posture, by, step}
  };
}

const INTEREST_POINTS = 1000;
const ACTIONS = 20000;

/** A view of no experiment yet. */
export function emptyView() {
  return { id: null, draws: 0, ...fresh() };
}

/** Forgets what was shown (another experiment, or a snapshot to start again from). */
export function reset(view) {
  Object.assign(view, fresh());
}

/**
 * Applies one stream message to `view`. Returns what the page must redo
 * beyond drawing: `snapshot` (a new experiment's set-up), `log` (the
 * interventions changed), `status` (its status changed).
 */
export function apply(view, msg) {
  const changed = { snapshot: false, log: false, status: false };
  if (msg.type === "snapshot") {
    // The log came from /events too: keep it, the snapshot's entries merge into it.
    const log = view.log;
    reset(view);
    view.log = log;
    view.info = msg.experiment;
    changed.snapshot = true;
  } else if (view.info) {
    Object.assign(view.info, msg.progress);
  }
  for (const e of msg.events) {
    const what = take(view, e);
    if (what) changed[what] = true;
  }
  if (msg.leaves) view.leaves = msg.leaves;
  if (msg.pose) view.pose = msg.pose;
  return changed;
}

/** Takes one event into `view`; returns "log" or "status" where that changed. */
export function take(view, e) {
  switch (e.type) {
    case "attempt-finished":
      if (e.region != null && e.interest != null) {
        // From the events, not the leaves' refreshes: a run's files give the same curve.
        let s = view.interest.get(e.region);
        if (!s) view.interest.set(e.region, (s = []));
        s.push([e.step, e.interest]);
        if (s.length > INTEREST_POINTS) s.splice(0, s.length - INTEREST_POINTS);
      }
      if (e.mode === "social") {
        const pending = view.social.find((s) => s.reached === null && same(s.goal, e.goal));
        if (pending) pending.reached = e.reached;
        else view.social.push({ goal: e.goal, reached: e.reached });
      } else {
        view.goals.push({ step: e.step, goal: e.goal, reached: e.reached, competence: e.competence, mode: e.mode });
      }
      return null;
    case "goal-chosen":
      if (e.mode === "social" && !view.social.some((s) => s.reached === null && same(s.goal, e.goal))) {
        view.social.push({ goal: e.goal, reached: null });
      }
      return null;
    case "evaluation":
      view.evals.push(e);
      return null;
    case "intervention": {
      let changed = null;
      if (!view.log.some((x) => x.round === e.round && x.action === e.action && canonical(x) === canonical(strip(e)))) {
        view.log.push(strip(e));
        changed = "log";
      }
      if (e.action === "goals") for (const g of e.goals) view.social.push({ goal: g, reached: null });
      return changed;
    }
    case "status":
      if (view.info) Object.assign(view.info, strip(e));
      return "status";
    case "maturation":
      // One per attempt; keep the curve at one point per step.
      if (!view.psi.length || view.psi[view.psi.length - 1][0] !== e.step) view.psi.push([e.step, e.psi]);
      if (typeof e.radius === "number") view.radius = e.radius;
      return null;
    case "stage":
      view.stages.push({ from: e.from, kind: e.kind });
      return null;
    case "seed-added":
      view.seeds.push({ point: e.point, social: e.social });
      return null;
    case "action":
      view.action = e;
      view.actions.push({ command: e.command, error: e.error });
      if (view.actions.length > ACTIONS) view.actions.splice(0, ACTIONS / 4);
      return null;
    case "behaviour":
      view.behaviour.push(e);
      return null;
    case "demonstration":
      view.demos.push({ reached: e.reached, posture: e.posture, by: e.by, step: e.step });
      return null;
    case "developmental-stage":
      if (!view.devStages.some((s) => s.stage === e.stage)) view.devStages.push(e);
      return null;
    default:
      return null; // events this page does not draw
  }
}

/** An event without its `type`: the intervention as the log holds it. */
export const strip = (e) => {
  const c = { ...e };
  delete c.type;
  return c;
};

/**
 * JSON with every object's keys sorted: the stream and `/events` may order
 * an entry's fields differently, and the log must not show it twice.
 */
export const canonical = (v) =>
  Array.isArray(v) ? `[${v.map(canonical).join(",")}]`
  : v && typeof v === "object" ? `{${Object.keys(v).sort().map((k) => `${JSON.stringify(k)}:${canonical(v[k])}`).join(",")}}`
  : JSON.stringify(v);

/** Whether two points are the same, to the nanometre. */
export const same = (a, b) => a.length === b.length && a.every((v, i) => Math.abs(v - b[i]) < 1e-9);
