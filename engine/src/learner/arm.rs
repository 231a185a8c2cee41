//! The arm moved by micro-actions, and the lower level of §2.3.2–§2.3.3:
//! sub-goals, the reaching phase with a local Jacobian, the ε-triggered
//! exploration phase, timeouts and the rest position.

use std::collections::VecDeque;

use rand::Rng as _;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{Attempt, Learner, MotorConstraints, MotorSpace};
use crate::Rng;
use crate::body::{ArmConfig, PlanarArm};
use crate::competence::{CompetenceParams, competence};
use crate::config::MemoryConfig;
use crate::evaluation::{Evaluation, EvaluationConfig, Schedule};
use crate::jacobian::{Fit, LocalJacobian};
use crate::memory::{Approximation, Memory, SearchOrder, SearchWork};
use crate::space::{Bounds, distance};

/// The lower level's parameters (defaults: the chapter's where it gives them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReachingParams {
    /// l: sub-goals on the straight path to each goal (§2.4.1: 5).
    pub subgoals: u32,
    /// v: wanted hand displacement per micro-action (§2.4.1: 0.5).
    pub velocity: f64,
    /// q: random micro-actions of one exploration phase (§2.4.1: 20).
    pub explore_actions: u32,
    /// Half-width (rad) of the uniform random Δθ of exploration and of motor
    /// babbling. 0.01 moves a 15-joint hand by ≈ v on average.
    pub explore_amplitude: f64,
    /// ε_max: an observed displacement this far from the wanted one means the
    /// local model is not reliable here, and an exploration phase follows.
    pub error_threshold: f64,
    /// Micro-actions allowed for one reaching attempt (a sub-goal or the goal).
    pub timeout: u32,
    /// A reaching attempt ends as reached within this distance of its goal.
    pub tolerance: f64,
    /// r: the arm goes back to rest every r goals (§2.4.1: 2).
    pub rest_every: u32,
    /// Samples the Jacobian is estimated from (nearest in θ); 0, the
    /// default, chooses them from the number of joints
    /// ([`neighbours_for`]).
    pub neighbours: usize,
    /// λ of the Jacobian's ridge fit, relative to the mean diagonal of its
    /// normal equations ([`LocalJacobian::estimate`]). Default 1e-3: of
    /// 1e-6, 1e-3, 3e-3 and 1e-2, measured from 3 to 64 joints, the one
    /// that held where the joints are about as many as `neighbours` and
    /// cost nothing elsewhere (docs/results/arm.md, "The Jacobian's ridge").
    pub ridge: f64,
    /// ε of the neighbour search: with the k-d tree, each of the `neighbours`
    /// may be up to 1 + ε times as far from θ as the exact one of its rank
    /// (0, the default: exact within the leaf cap). Without the previous
    /// answer's bound, ε = 1 was measured to learn worse (docs/results/performance.md).
    pub approximation: f64,
    /// With the k-d tree, the neighbour search reads at most this many of its
    /// leaves (buckets of up to 32 samples) once it holds `neighbours`
    /// (0: no limit). Default 64: an exact search at 200 000 steps of the
    /// 15-DOF arm stops by itself after about 30, so the cap seldom binds
    /// but bounds the rare search that would read far more; 16 or 32 bind
    /// more and learn worse (docs/results/performance.md).
    pub max_leaves: usize,
    /// The order in which the k-d tree walks its cells (see [`SearchOrder`]);
    /// best first by default.
    pub search: SearchOrder,
    /// Whether the previous search's neighbours bound the next one (θ moves
    /// little between two), with a search at every estimate (`candidates`
    /// 0 or 1; candidates' searches are not bounded). Off by default: with
    /// a leaf cap, the leaves read before `neighbours` samples within that
    /// bound are held are not capped, and those make the work of a bounded
    /// search grow as a power of n. Without it a search holds them after a
    /// leaf or two and its work grows as log n (docs/results/performance.md,
    /// "The neighbour search as the memory grows"). The arm30 presets keep
    /// the bound (and ε = 1, depth first, no cap, a search every estimate),
    /// the search their results were measured with.
    pub bound_by_previous: bool,
    /// Each neighbour search while learning gathers this many times
    /// `neighbours` samples, and the estimates after it take their k
    /// neighbours from those and the samples stored since for as long as
    /// they provably are the k nearest ([`LocalJacobian::reusing`]); 0 or
    /// 1: a search every estimate. θ moves little between two estimates,
    /// so most need no search, and fewer the larger the memory
    /// (docs/results/performance.md, "Candidates while learning").
    pub candidates: u32,
    /// Whether the controller leaves out of J⁺ the joints its last move found
    /// against a stop in the direction J⁺ would move them (a joint that
    /// moved less than half its command), so that the others take the whole
    /// wanted displacement. Without it J⁺ keeps giving most of the move to
    /// a joint stopped at the wall, the hand creeps, and goals along the
    /// wall are missed (docs/results/arm.md, "The stops").
    pub avoid_stops: bool,
    /// Largest joint move of one micro-action (rad): the arm's speed limit.
    /// Larger commands are scaled down, keeping their direction.
    pub max_joint_step: f64,
    /// ACTUATOR strategies: back to rest every this many micro-actions — the
    /// chapter's `max`, the steps between the two most distant reachable
    /// points: the diameter 2L = 100 at v = 0.5.
    pub babble_rest_every: u64,
}

impl Default for ReachingParams {
    fn default() -> Self {
        Self {
            subgoals: 5,
            velocity: 0.5,
            explore_actions: 20,
            explore_amplitude: 0.01,
            error_threshold: 0.25,
            timeout: 100,
            tolerance: 0.1,
            rest_every: 2,
            neighbours: 0,
            ridge: 1e-3,
            approximation: 0.0,
            max_leaves: 64,
            search: SearchOrder::BestFirst,
            bound_by_previous: false,
            candidates: 6,
            avoid_stops: true,
            max_joint_step: 0.1,
            babble_rest_every: 200,
        }
    }
}

/// The neighbour count an arm of `joints` joints fits its Jacobian on
/// when `reaching.neighbours` is 0: 20, or 2n where 20 is too close to n.
///
/// The fit estimates n coefficients per hand coordinate from k samples. How
/// far apart the k Δθ spread the joint space is the smallest singular value
/// of that k × n matrix, which for random directions is about √k − √n
/// (Marchenko–Pastur): near 0 where k ≈ n, and the fit then amplifies the
/// spread of the neighbours' own Jacobians. With k = 20 the final test
/// error peaked at 18–22 joints; k = 2n removed the peak there, and cost at
/// 15 joints and from 30 up, where more neighbours reach farther from θ in
/// a sparse space (docs/results/arm.md, "The neighbour count"). So 20 where
/// |√20 − √n| ≥ 0.55, and 2n where it is less: 16 to 25 joints.
pub fn neighbours_for(joints: usize) -> usize {
    const K: usize = 20;
    let gap = ((joints as f64).sqrt() - (K as f64).sqrt()).abs();
    if gap < 0.55 { 2 * joints } else { K }
}

impl ReachingParams {
    /// These parameters with the neighbour count resolved for an arm of
    /// `joints` joints (see [`neighbours_for`]).
    pub fn for_joints(mut self, joints: usize) -> Self {
        if self.neighbours == 0 {
            self.neighbours = neighbours_for(joints);
        }
        self
    }

    /// Neighbours a learning search gathers (see [`Self::candidates`]).
    fn candidate_count(&self) -> usize {
        self.candidates as usize * self.neighbours
    }

    /// The Jacobian fit these parameters ask for.
    pub fn fit(&self) -> Fit {
        Fit { neighbours: self.neighbours, search: self.search(), bounded: self.bound_by_previous, ridge: self.ridge }
    }

    /// The neighbour search that `approximation` and `max_leaves` ask for.
    pub fn search(&self) -> Approximation {
        let max_leaves = if self.max_leaves == 0 { usize::MAX } else { self.max_leaves };
        Approximation { epsilon: self.approximation, max_leaves, order: self.search }
    }
}

/// Δθ smaller than this everywhere (the arm pushed against a stop) teaches
/// nothing and is not stored.
const STILL: f64 = 1e-12;

/// The most micro-actions a demonstration's move takes: from one joint
/// limit to the other (2π) at the default amplitude 0.01 is 629.
pub const DEMONSTRATION_STEPS: u32 = 1000;

/// Planning steps (a neighbour search and a Jacobian each) that one call of
/// [`Learner::evaluate_some`] advances each chain of test goals under way
/// by: a call takes about this many steps of one thread.
pub const EVALUATION_STEPS: u32 = 25;

/// Test goals come in chains of this many: the first from rest, the next
/// from where the previous ended ("half the time from rest").
const CHAIN: usize = 2;

/// The arm, its memory of micro-actions and the reaching controller.
#[derive(Serialize, Deserialize)]
pub struct ArmLearner {
    body: PlanarArm,
    goal_space: Bounds,
    motor_space: MotorSpace,
    params: ReachingParams,
    competence: CompetenceParams,
    memory: Memory,
    jacobian: LocalJacobian,
    theta: Vec<f64>,
    hand: [f64; 2],
    steps: u64,
    budget: u64,
    goals_since_rest: u32,
    babbles_since_rest: u64,
    test_goals: Vec<[f64; 2]>,
    schedule: Schedule,
    eval_timeout: u32,
    /// `evaluation.candidates`.
    eval_candidates: u32,
    /// `evaluation.approximation`.
    eval_approximation: f64,
    evaluations: Vec<Evaluation>,
    /// Evaluations that fell due and are still to be computed, oldest first
    /// (see [`Learner::evaluate_some`]).
    deferred: VecDeque<Deferred>,
    /// Planning steps a call of [`Learner::evaluate_some`] gives each chain
    /// (not saved: it changes when results come, not what they are).
    #[serde(skip, default = "evaluation_steps")]
    evaluation_steps: u32,
    /// Maturational constraints (see [`MotorConstraints`]): time steps a
    /// command is held, the perception tolerance, and r_i when `ranged`.
    period: u32,
    perceived: Option<f64>,
    ranged: bool,
    ranges: Vec<f64>,
    // Scratch buffers of the hot path, so that a micro-action does not allocate.
    command: Vec<f64>,
    moved: Vec<f64>,
    key: Vec<f64>,
}

impl ArmLearner {
    pub fn new(
        arm: &ArmConfig,
        params: ReachingParams,
        competence: CompetenceParams,
        memory: &MemoryConfig,
        budget: u64,
        test_goals: Vec<[f64; 2]>,
        evaluation: &EvaluationConfig,
    ) -> Self {
        let body = PlanarArm::new(arm);
        let n = body.dofs();
        let a = params.explore_amplitude;
        let mut motor = body.joint_space().intervals().to_vec();
        motor.extend(std::iter::repeat_n([-a, a], n));
        let theta = body.rest().to_vec();
        let hand = body.hand(&theta);
        let params = params.for_joints(n);
        let mut learner = Self {
            goal_space: arm.goal_space.clone(),
            motor_space: MotorSpace { bounds: Bounds::new(motor), context_dims: n },
            memory: Memory::with_capacity(memory.index, n, n, 2, usize::try_from(memory.capacity).unwrap_or(usize::MAX)),
            jacobian: LocalJacobian::new(n, 2).reusing(params.candidate_count()),
            theta,
            hand,
            steps: 0,
            budget,
            goals_since_rest: 0,
            babbles_since_rest: 0,
            test_goals,
            schedule: Schedule::new(evaluation.every, budget),
            eval_timeout: evaluation.timeout,
            eval_candidates: evaluation.candidates,
            eval_approximation: evaluation.approximation,
            evaluations: Vec::new(),
            deferred: VecDeque::new(),
            evaluation_steps: EVALUATION_STEPS,
            period: 1,
            perceived: None,
            ranged: false,
            ranges: vec![0.0; n],
            command: vec![0.0; n],
            moved: vec![0.0; n],
            key: vec![0.0; n],
            body,
            params,
            competence,
        };
        if learner.schedule.take(0) {
            // Nothing learned yet: computed at once, and at no cost.
            learner.evaluate_now();
        }
        learner
    }

    pub fn body(&self) -> &PlanarArm {
        &self.body
    }

    pub fn theta(&self) -> &[f64] {
        &self.theta
    }

    pub fn params(&self) -> &ReachingParams {
        &self.params
    }

    /// Changes the lower level's parameters while running (ε_max, tolerance, …).
    pub fn set_params(&mut self, params: ReachingParams) {
        self.params = params.for_joints(self.body.dofs());
        self.jacobian.set_candidates(self.params.candidate_count());
    }

    pub fn memory(&self) -> &Memory {
        &self.memory
    }

    /// Sets the planning steps a call of [`Learner::evaluate_some`] gives
    /// each chain of test goals under way ([`EVALUATION_STEPS`] by default,
    /// and after a restore; at least 1). The results do not depend on it.
    pub fn set_evaluation_steps(&mut self, steps: u32) {
        self.evaluation_steps = steps.max(1);
    }

    /// Puts the arm back to θ_rest. This costs no micro-action: the chapter sets
    /// the rest position "without any need of planning".
    pub fn rest(&mut self) {
        self.theta.copy_from_slice(self.body.rest());
        self.hand = self.body.hand(&self.theta);
    }

    /// One micro-action: moves by `self.command` (as far as the stops allow),
    /// stores (θ, Δθ, Δx) and runs an evaluation when one falls due. Returns Δx,
    /// or `None` when the budget is spent.
    fn micro_action(&mut self) -> Option<[f64; 2]> {
        if self.steps >= self.budget {
            return None;
        }
        let before = self.hand;
        self.key.copy_from_slice(&self.theta);
        if self.ranged {
            // The learner's own limit on what it commands (eq. 7), around the
            // rest posture, applied like a stop.
            let rest = self.body.rest();
            for (((c, t), r), o) in self.command.iter_mut().zip(&self.theta).zip(&self.ranges).zip(rest) {
                *c = (t + *c).clamp(o - r, o + r) - t;
            }
        }
        self.body.actuate(&mut self.theta, &self.command);
        let mut moved = false;
        // The key is the midpoint of the move: the Jacobian a move measures is
        // the one between its two postures, and midpoints never repeat the rest
        // posture exactly (a k-d tree dislikes many identical keys).
        for ((k, m), t) in self.key.iter_mut().zip(&mut self.moved).zip(&self.theta) {
            *m = t - *k;
            moved |= m.abs() > STILL;
            *k += 0.5 * *m;
        }
        self.hand = self.body.hand(&self.theta);
        let dx = [self.hand[0] - before[0], self.hand[1] - before[1]];
        if moved {
            self.memory.push(&self.key, &self.moved, &dx);
        }
        self.steps += 1;
        if self.schedule.take(self.steps) {
            self.fall_due();
        }
        Some(dx)
    }

    /// The exploration phase: up to q random micro-actions around θ, stored;
    /// `used` counts them against the attempt's timeout. Under a control
    /// period p a random command is drawn every p steps and held in between.
    fn explore(&mut self, rng: &mut Rng, used: &mut u32) {
        let a = self.params.explore_amplitude;
        for k in 0..self.params.explore_actions {
            if *used >= self.params.timeout {
                return;
            }
            if k % self.period == 0 {
                self.command.iter_mut().for_each(|c| *c = rng.random_range(-a..=a));
            }
            if self.micro_action().is_none() {
                return;
            }
            *used += 1;
        }
    }

    /// One reaching attempt at `target`: reaching phase, exploration phases when
    /// the local model fails, until reached, timeout or the end of the budget.
    fn reach_point(&mut self, target: [f64; 2], rng: &mut Rng) {
        let min_samples = self.params.explore_actions.max(1) as usize;
        let tolerance = self.perceived.unwrap_or(self.params.tolerance);
        let mut used = 0;
        // What the controller commanded, before the learner's own range
        // (eq. 7) clamps it: a joint held at its range is stopped too.
        let (mut blocked, mut planned_command) = (vec![0i8; self.theta.len()], vec![0.0; self.theta.len()]);
        while used < self.params.timeout && !self.exhausted() {
            let planned = plan(
                &self.params,
                tolerance,
                self.period,
                &self.memory,
                &mut self.jacobian,
                &self.theta,
                self.hand,
                target,
                min_samples,
                &blocked,
                &mut self.command,
            );
            match planned {
                Plan::Reached => return,
                Plan::NoModel => self.explore(rng, &mut used),
                Plan::Move(wanted) => {
                    // One control impulse: the command is held for the period,
                    // without feedback; each time step is a stored micro-action.
                    let (mut moved, mut held) = ([0.0; 2], 0u32);
                    planned_command.copy_from_slice(&self.command);
                    while held < self.period && used < self.params.timeout {
                        let Some(dx) = self.micro_action() else { return };
                        used += 1;
                        held += 1;
                        moved = [moved[0] + dx[0], moved[1] + dx[1]];
                        note_stops(&planned_command, &self.moved, &mut blocked);
                    }
                    let h = f64::from(held);
                    let error = distance(&[moved[0] / h, moved[1] / h], &wanted);
                    if error > self.params.error_threshold {
                        self.explore(rng, &mut used);
                    }
                }
            }
        }
    }

    /// An evaluation of the model as it is now falls due. A memory that keeps
    /// every sample only grows, so the model of now is its first `len`
    /// samples whenever the evaluation is computed: it is deferred, for the
    /// driver to compute a few planning steps at a time ([`Learner::evaluate_some`]);
    /// the memory keeps a copy of its k-d tree until then, which shares the
    /// tree's blocks and holds apart only those written to after. A bounded
    /// memory overwrites its samples: its evaluation is computed at once (as
    /// is one without test goals, which costs nothing).
    fn fall_due(&mut self) {
        if self.memory.keeps_all() && !self.test_goals.is_empty() {
            self.memory.freeze();
            self.deferred.push_back(Deferred { step: self.steps, samples: self.memory.len(), reached: Vec::new(), chains: Vec::new() });
        } else {
            self.evaluate_now();
        }
    }

    /// Neighbours an evaluation's search gathers for the steps after it,
    /// and the ε they are taken within.
    fn reuse(&self) -> (usize, f64) {
        (self.eval_candidates as usize * self.params.neighbours, self.eval_approximation)
    }

    fn evaluate_now(&mut self) {
        let mut chains: Vec<Chain> = (0..self.test_goals.len()).step_by(CHAIN).map(|first| Chain::new(first, &self.body, usize::MAX, self.reuse())).collect();
        let (body, memory, params, timeout, goals) = (&self.body, &self.memory, &self.params, self.eval_timeout, &self.test_goals);
        chains.par_iter_mut().for_each(|c| c.advance(goals, body, memory, params, timeout, u64::MAX));
        let reached: Vec<[f64; 2]> = chains.into_iter().flat_map(|c| c.reached).collect();
        self.evaluations.push(Evaluation::new(self.steps, &self.test_goals, &reached));
    }
}

/// An evaluation that fell due at `step` and is computed later, chain by
/// chain, on the first `samples` samples of the memory (its model at `step`).
#[derive(Serialize, Deserialize)]
struct Deferred {
    step: u64,
    samples: usize,
    /// Where the test goals before those of `chains` were reached, in goal order.
    reached: Vec<[f64; 2]>,
    /// The chains started and not yet gathered into `reached`, in goal
    /// order: those under way, and those done after a chain before them.
    chains: Vec<Chain>,
}

impl Deferred {
    /// Test goals reached so far.
    fn done(&self) -> usize {
        self.reached.len() + self.chains.iter().map(|c| c.reached.len()).sum::<usize>()
    }
}

/// A chain of test goals being reached with the model of the memory's first
/// samples only (no exploration, no learning, the arm's own state
/// untouched), one planning step after another, so that it can stop
/// anywhere and go on later. Chains share nothing but the frozen memory:
/// they run in parallel, each one sequentially, so that the result does not
/// depend on where they stop.
#[derive(Serialize, Deserialize)]
struct Chain {
    /// The index of its first test goal; the one under way is `first +
    /// reached.len()`.
    first: usize,
    /// Where its goals done so far were reached.
    reached: Vec<[f64; 2]>,
    /// Where the goal under way is at; `None` once the chain is done.
    reaching: Option<Reaching>,
}

/// The reaching of one test goal under way: the arm of the chain, the goal's
/// start, its sub-goal k (from 1) and the planning steps spent on it, and
/// the Jacobian estimator (its previous neighbours may bound the next search).
#[derive(Serialize, Deserialize)]
struct Reaching {
    theta: Vec<f64>,
    hand: [f64; 2],
    start: [f64; 2],
    subgoal: u32,
    tried: u32,
    jacobian: LocalJacobian,
    /// Joints the last moves found against a stop, and which way (see
    /// [`ReachingParams::avoid_stops`]); cleared at each sub-goal.
    blocked: Vec<i8>,
}

impl Chain {
    /// The chain starting at test goal `first`, the arm at rest, on the
    /// memory's first `samples` samples, each search gathering `candidates`
    /// that the steps after it take within `epsilon`.
    fn new(first: usize, body: &PlanarArm, samples: usize, (candidates, epsilon): (usize, f64)) -> Self {
        let theta = body.rest().to_vec();
        let hand = body.hand(&theta);
        let jacobian = LocalJacobian::new(body.dofs(), 2).among_first(samples).reusing(candidates).approximate(epsilon);
        Self {
            first,
            reached: Vec::new(),
            reaching: Some(Reaching { theta, hand, start: hand, subgoal: 1, tried: 0, jacobian, blocked: vec![0; body.dofs()] }),
        }
    }

    /// Goes on reaching the chain's goals (of `goals`, all the test goals)
    /// for at most `steps` planning steps, or to its end.
    fn advance(&mut self, goals: &[[f64; 2]], body: &PlanarArm, memory: &Memory, params: &ReachingParams, timeout: u32, mut steps: u64) {
        let end = (self.first + CHAIN).min(goals.len());
        let (mut command, mut moved) = (vec![0.0; body.dofs()], vec![0.0; body.dofs()]);
        while let Some(r) = &mut self.reaching {
            let goal = goals[self.first + self.reached.len()];
            while r.subgoal <= params.subgoals {
                let target = along(r.start, goal, r.subgoal, params.subgoals);
                if r.tried == 0 {
                    r.blocked.fill(0);
                }
                while r.tried < timeout {
                    if steps == 0 {
                        return;
                    }
                    steps -= 1;
                    r.tried += 1;
                    match plan(params, params.tolerance, 1, memory, &mut r.jacobian, &r.theta, r.hand, target, 1, &r.blocked, &mut command) {
                        Plan::Move(_) => {
                            moved.copy_from_slice(&r.theta);
                            body.actuate(&mut r.theta, &command);
                            r.hand = body.hand(&r.theta);
                            moved.iter_mut().zip(&r.theta).for_each(|(m, t)| *m = t - *m);
                            note_stops(&command, &moved, &mut r.blocked);
                        }
                        Plan::Reached | Plan::NoModel => r.tried = timeout,
                    }
                }
                r.subgoal += 1;
                r.tried = 0;
            }
            self.reached.push(r.hand);
            if self.first + self.reached.len() == end {
                self.reaching = None;
            } else {
                // The next goal starts where this one ended.
                r.hand = body.hand(&r.theta);
                r.start = r.hand;
                r.subgoal = 1;
            }
        }
    }
}

/// After a move that commanded `command` and moved the joints by `moved`
/// (what the arm feels of its own joints): a joint that moved less than
/// half its command is against a stop that way (a joint limit, the wall, or
/// a maturational range); one that moved as commanded is free again.
fn note_stops(command: &[f64], moved: &[f64], blocked: &mut [i8]) {
    for ((c, m), b) in command.iter().zip(moved).zip(blocked.iter_mut()) {
        if *c != 0.0 {
            *b = if m / c < 0.5 { if *c > 0.0 { 1 } else { -1 } } else { 0 };
        }
    }
}

fn evaluation_steps() -> u32 {
    EVALUATION_STEPS
}

#[cfg(test)]
impl ArmLearner {
    /// Whether a chain of the evaluation under way stopped within a test
    /// goal, past its first planning step.
    pub(crate) fn mid_goal(&self) -> bool {
        self.deferred.iter().flat_map(|e| &e.chains).filter_map(|c| c.reaching.as_ref()).any(|r| r.subgoal > 1 || r.tried > 0)
    }
}

/// What the controller decided for the next micro-action.
enum Plan {
    Reached,
    /// Not enough data to estimate a Jacobian at θ.
    NoModel,
    /// A command was written; this is the wanted Δx_next.
    Move([f64; 2]),
}

/// The reaching phase's next command: Δx_next = v·(x_g − x_c)/‖x_g − x_c‖ (the
/// speed bounded by the remaining distance, so that the last step does not
/// overshoot — over the `horizon` steps the command will be held), Δθ = J⁺
/// Δx_next, scaled down to the joint speed limit. Within `tolerance` the target
/// counts as reached.
#[allow(clippy::too_many_arguments)]
fn plan(
    params: &ReachingParams,
    tolerance: f64,
    horizon: u32,
    memory: &Memory,
    jacobian: &mut LocalJacobian,
    theta: &[f64],
    hand: [f64; 2],
    target: [f64; 2],
    min_samples: usize,
    blocked: &[i8],
    command: &mut [f64],
) -> Plan {
    let gap = [target[0] - hand[0], target[1] - hand[1]];
    let d = gap[0].hypot(gap[1]);
    if d <= tolerance {
        return Plan::Reached;
    }
    if !jacobian.estimate(memory, theta, params.fit(), min_samples) {
        return Plan::NoModel;
    }
    let speed = params.velocity.min(d / f64::from(horizon)) / d;
    let wanted = [gap[0] * speed, gap[1] * speed];
    if params.avoid_stops {
        jacobian.command_avoiding(&wanted, blocked, command);
    } else {
        jacobian.command(&wanted, command);
    }
    let largest = command.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    if !largest.is_finite() {
        return Plan::NoModel;
    }
    if largest > params.max_joint_step {
        let s = params.max_joint_step / largest;
        command.iter_mut().for_each(|c| *c *= s);
    }
    Plan::Move(wanted)
}

/// The k-th of l points on the straight path from `start` to `goal`:
/// x_k = x_start + (k/l)(x_g − x_start) (SPEC §3: the chapter omits x_start).
pub fn along(start: [f64; 2], goal: [f64; 2], k: u32, l: u32) -> [f64; 2] {
    let f = f64::from(k) / f64::from(l.max(1));
    [start[0] + f * (goal[0] - start[0]), start[1] + f * (goal[1] - start[1])]
}

impl Learner for ArmLearner {
    fn goal_space(&self) -> &Bounds {
        &self.goal_space
    }

    fn steps(&self) -> u64 {
        self.steps
    }

    fn budget(&self) -> u64 {
        self.budget
    }

    fn extend(&mut self, steps: u64) {
        self.budget += steps;
        self.schedule.extend(steps);
    }

    fn reach(&mut self, goal: &[f64], rng: &mut Rng, attempts: &mut Vec<Attempt>) {
        if self.goals_since_rest >= self.params.rest_every {
            self.rest();
            self.goals_since_rest = 0;
        }
        self.goals_since_rest += 1;
        let goal = [goal[0], goal[1]];
        let start = self.hand;
        let l = self.params.subgoals.max(1);
        for k in 1..=l {
            if self.exhausted() {
                return;
            }
            let target = along(start, goal, k, l);
            let from = self.hand;
            self.reach_point(target, rng);
            // Under the perception constraint a miss within ε_D is not perceived: reached.
            let perceived = self.perceived.is_some_and(|e| distance(&target, &self.hand) <= e);
            attempts.push(Attempt {
                goal: target.to_vec(),
                start: from.to_vec(),
                reached: self.hand.to_vec(),
                competence: if perceived { 0.0 } else { competence(&target, &self.hand, &from, &self.competence) },
                subgoal: (k < l).then_some(k),
                step: self.steps,
            });
        }
    }

    fn motor_space(&self) -> &MotorSpace {
        &self.motor_space
    }

    fn motor_context(&self, out: &mut Vec<f64>) {
        out.clear();
        out.extend_from_slice(&self.theta);
    }

    /// Postures: a demonstration shows where to put the arm.
    fn demonstration_space(&self) -> Bounds {
        self.body.joint_space()
    }

    /// Moves from the current posture to the demonstrated one along the
    /// straight line in joint space, by micro-actions of at most the
    /// exploration amplitude per joint, each stored as the learner's own
    /// are (a demonstration shows the way, not only where it ends). Stops
    /// at the posture, at a stop (a joint limit, the wall, a maturational
    /// range), after [`DEMONSTRATION_STEPS`] micro-actions, or when the
    /// budget is spent; the hand where it got.
    fn imitate(&mut self, command: &[f64], _rng: &mut Rng) -> Option<Vec<f64>> {
        let a = self.params.explore_amplitude;
        for done in 0..DEMONSTRATION_STEPS {
            let mut far: f64 = 0.0;
            for ((c, t), g) in self.command.iter_mut().zip(&self.theta).zip(command) {
                far = far.max((g - t).abs());
                *c = (g - t).clamp(-a, a);
            }
            if far < STILL {
                break;
            }
            if self.micro_action().is_none() {
                return (done > 0).then(|| self.hand.to_vec());
            }
            if self.moved.iter().all(|m| m.abs() <= STILL) {
                break;
            }
        }
        Some(self.hand.to_vec())
    }

    fn babble(&mut self, command: &[f64], predict: bool, _rng: &mut Rng) -> Option<f64> {
        if self.babbles_since_rest >= self.params.babble_rest_every {
            self.rest();
            self.babbles_since_rest = 0;
        }
        self.babbles_since_rest += 1;
        let mut predicted = [0.0; 2];
        if predict && self.jacobian.estimate(&self.memory, &self.theta, self.params.fit(), 1) {
            self.jacobian.predict(command, &mut predicted);
        }
        self.command.copy_from_slice(command);
        let dx = self.micro_action()?;
        predict.then(|| distance(&dx, &predicted))
    }

    fn drain_evaluations(&mut self, out: &mut Vec<Evaluation>) {
        out.append(&mut self.evaluations);
    }

    fn evaluating(&self) -> Option<(usize, usize)> {
        self.deferred.front().map(|e| (e.done(), self.test_goals.len()))
    }

    /// Advances one chain of test goals per thread by at most
    /// [`Self::set_evaluation_steps`] planning steps each, starting the next
    /// chains as those under way end. The result is the one the evaluation
    /// would have had computed when it fell due, bit for bit, however it is
    /// cut: each chain runs as it would have, and its searches read the
    /// samples of then, through a copy of the k-d tree of then
    /// ([`Memory::freeze`]; the other indexes are exact and need none), so
    /// that a capped search reads the leaves it read then.
    fn evaluate_some(&mut self) {
        let reuse = self.reuse();
        let Some(e) = self.deferred.front_mut() else { return };
        let total = self.test_goals.len();
        let mut under_way = e.chains.iter().filter(|c| c.reaching.is_some()).count();
        let mut next = e.chains.last().map_or(e.reached.len(), |c| c.first + CHAIN);
        while under_way < rayon::current_num_threads() && next < total {
            e.chains.push(Chain::new(next, &self.body, e.samples, reuse));
            under_way += 1;
            next += CHAIN;
        }
        let (body, memory, params, timeout, goals) = (&self.body, &self.memory, &self.params, self.eval_timeout, &self.test_goals);
        let steps = u64::from(self.evaluation_steps);
        e.chains.par_iter_mut().filter(|c| c.reaching.is_some()).for_each(|c| c.advance(goals, body, memory, params, timeout, steps));
        // The outcomes stay in goal order: a chain done joins them once those before it have.
        let gathered = e.chains.iter().take_while(|c| c.reaching.is_none()).count();
        for c in e.chains.drain(..gathered) {
            e.reached.extend(c.reached);
        }
        if e.reached.len() == total {
            let e = self.deferred.pop_front().expect("read above");
            self.memory.thaw(e.samples);
            self.evaluations.push(Evaluation::new(e.step, &self.test_goals, &e.reached));
        }
    }

    fn outcome(&self) -> Vec<f64> {
        self.hand.to_vec()
    }

    fn posture(&self) -> Vec<[f64; 2]> {
        self.body.joints(&self.theta)
    }

    fn memory_len(&self) -> usize {
        self.memory.len()
    }

    fn search_work(&self) -> SearchWork {
        self.memory.search_work()
    }

    fn set_motor_constraints(&mut self, c: &MotorConstraints) -> bool {
        self.period = c.period.max(1);
        self.perceived = c.tolerance;
        self.ranged = c.ranges.is_some();
        if let Some(r) = c.ranges {
            self.ranges.copy_from_slice(r);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// A joint that moved less than half its command is stopped that way, one
    /// that moved as commanded is free again, one not commanded keeps what
    /// was known of it.
    #[test]
    fn stops_are_noted_from_the_joints_own_moves() {
        let mut blocked = [0, 0, -1, 1, -1];
        note_stops(&[0.1, -0.1, 0.1, 0.0, -0.1], &[0.1, 0.0, 0.04, 0.0, -0.06], &mut blocked);
        assert_eq!(blocked, [0, -1, 1, 1, 0]);
    }

    #[test]
    fn the_neighbour_count_keeps_away_from_the_number_of_joints() {
        // |√n − √20| < 0.55 exactly for n = 16 … 25 (√20 ≈ 4.472, √15 ≈ 3.873, √16 = 4, √25 = 5, √26 ≈ 5.099).
        let counts: Vec<(usize, usize)> = [1, 3, 7, 15, 16, 18, 20, 22, 24, 25, 26, 30, 64].into_iter().map(|n| (n, neighbours_for(n))).collect();
        assert_eq!(counts, [(1, 20), (3, 20), (7, 20), (15, 20), (16, 32), (18, 36), (20, 40), (22, 44), (24, 48), (25, 50), (26, 20), (30, 20), (64, 20)]);
        let auto = ReachingParams::default();
        assert_eq!(auto.clone().for_joints(20).neighbours, 40);
        assert_eq!(ReachingParams { neighbours: 25, ..auto }.for_joints(20).neighbours, 25, "a count set by hand is kept");
        assert_eq!(learner(20, 100).params().fit().neighbours, 40, "the learner fits on the resolved count");
    }

    #[test]
    fn subgoals_lie_on_the_straight_path_from_the_start() {
        // From (50, 0) to (0, 50) with l = 5: (40, 10), (30, 20), …, (0, 50).
        let pts: Vec<[f64; 2]> = (1..=5).map(|k| along([50.0, 0.0], [0.0, 50.0], k, 5)).collect();
        assert_eq!(pts, vec![[40.0, 10.0], [30.0, 20.0], [20.0, 30.0], [10.0, 40.0], [0.0, 50.0]]);
    }

    fn learner(dofs: usize, budget: u64) -> ArmLearner {
        let arm = ArmConfig { dofs, ..ArmConfig::default() };
        let goals = vec![[30.0, 10.0], [40.0, -20.0]];
        let evaluation = EvaluationConfig { every: 500, ..EvaluationConfig::default() };
        ArmLearner::new(&arm, ReachingParams::default(), CompetenceParams::default(), &MemoryConfig::default(), budget, goals, &evaluation)
    }

    /// A reachable goal near the rest hand is reached by learning alone: the
    /// learner starts knowing nothing, explores, and closes in.
    #[test]
    fn learns_to_reach_a_near_goal() {
        let mut l = learner(7, 50_000);
        let mut rng = Rng::seed_from_u64(2);
        let mut attempts = Vec::new();
        for _ in 0..6 {
            l.reach(&[40.0, 15.0], &mut rng, &mut attempts);
        }
        assert_eq!(attempts.len(), 30);
        let last = attempts.last().unwrap();
        assert_eq!(last.subgoal, None);
        assert!(distance(&last.reached, &[40.0, 15.0]) < 1.0, "{last:?}");
        assert!(l.memory_len() > 20 && l.steps() > 20);
    }

    /// The straight arm is singular: from it the hand cannot be moved
    /// inwards, where every reachable goal lies. From the curled rest it can.
    #[test]
    fn attempts_from_a_curled_rest_reach_inwards_and_from_the_straight_arm_not() {
        let reached_from_rest = |curl: f64| {
            let arm = ArmConfig { dofs: 7, rest_curl: curl, ..ArmConfig::default() };
            let evaluation = EvaluationConfig { every: 0, ..EvaluationConfig::default() };
            let params = ReachingParams { timeout: 50, ..ReachingParams::default() };
            let mut l = ArmLearner::new(&arm, params, CompetenceParams::default(), &MemoryConfig::default(), 100_000, vec![], &evaluation);
            let rest = l.body().hand(l.body().rest());
            let mut rng = Rng::seed_from_u64(3);
            let (mut attempts, mut tried, mut reached) = (Vec::new(), 0, 0);
            for k in 0..60 {
                // Goals 30 inwards of the rest hand, within 30° of straight
                // in: the first sub-goal lies 6 from the rest hand.
                let a = (f64::from(k % 7) - 3.0) * 0.15;
                let goal = [rest[0] - 30.0 * a.cos(), rest[1] + 30.0 * a.sin()];
                attempts.clear();
                l.reach(&goal, &mut rng, &mut attempts);
                let first = &attempts[0];
                if k >= 20 && distance(&first.start, &rest) < 1e-9 {
                    tried += 1;
                    reached += usize::from(distance(&first.reached, &first.goal) <= 0.2);
                }
            }
            (reached, tried)
        };
        // Seed 3: 14 of 20 from the straight arm, all 20 from the curled rest.
        let (straight, tried) = reached_from_rest(0.0);
        assert!(tried >= 15 && straight * 4 <= tried * 3, "straight arm: {straight} of {tried} first sub-goals from rest reached");
        let (curled, tried) = reached_from_rest(std::f64::consts::PI);
        assert!(tried >= 15 && curled == tried, "curled rest: {curled} of {tried} first sub-goals from rest reached");
    }

    #[test]
    fn budget_and_evaluation_schedule() {
        let mut l = learner(3, 1_200);
        let mut rng = Rng::seed_from_u64(1);
        let mut attempts = Vec::new();
        while !l.exhausted() {
            l.reach(&[120.0, 100.0], &mut rng, &mut attempts);
        }
        assert_eq!(l.steps(), 1_200);
        // Those that fell due while learning wait to be computed.
        assert_eq!(l.evaluating(), Some((0, 2)));
        while l.evaluating().is_some() {
            l.evaluate_some();
        }
        let mut evals = Vec::new();
        l.drain_evaluations(&mut evals);
        let steps: Vec<u64> = evals.iter().map(|e| e.step).collect();
        assert_eq!(steps, vec![0, 500, 1000, 1200]);
        // Before learning the arm cannot move: the error is the distance from rest.
        let hand = l.body().hand(l.body().rest());
        let rest_err = (distance(&hand, &[30.0, 10.0]) + distance(&hand, &[40.0, -20.0])) / 2.0;
        assert!((evals[0].mean - rest_err).abs() < 1e-9);
        // An unreachable goal: the final attempts fail with low competence.
        let goals: Vec<&Attempt> = attempts.iter().filter(|a| a.subgoal.is_none()).collect();
        assert!(goals.iter().rev().take(3).all(|a| a.competence < -0.3), "{:?}", &goals[goals.len() - 3..]);
    }

    #[test]
    fn babbling_rests_every_max_steps() {
        let mut l = learner(15, 1_000);
        let mut rng = Rng::seed_from_u64(4);
        let mut cmd = vec![0.0; 15];
        cmd[0] = 0.001;
        for _ in 0..200 {
            assert!(l.babble(&cmd, true, &mut rng).is_some());
        }
        let rest = l.body().rest()[0];
        assert!((l.theta()[0] - rest - 0.2).abs() < 1e-9);
        l.babble(&cmd, false, &mut rng);
        // Back to rest before the 201st, then one move.
        assert!((l.theta()[0] - rest - 0.001).abs() < 1e-12);
        assert_eq!(l.steps(), 201);
    }

    /// Under r_i the arm never leaves [−r_i, r_i], whatever the goals ask.
    #[test]
    fn joint_ranges_bound_every_posture() {
        let mut l = learner(3, 3_000);
        let r = [0.3, 0.2, 0.1];
        let rest = l.body().rest().to_vec();
        assert!(l.set_motor_constraints(&MotorConstraints { ranges: Some(&r), ..MotorConstraints::default() }));
        let mut rng = Rng::seed_from_u64(5);
        let mut attempts = Vec::new();
        let within = |theta: &[f64]| theta.iter().zip(r).zip(&rest).all(|((t, r), o)| (t - o).abs() <= r + 1e-12);
        for goal in [[0.0, 50.0], [20.0, -40.0], [10.0, 10.0]].iter().cycle().take(30) {
            l.reach(goal, &mut rng, &mut attempts);
            assert!(within(l.theta()), "{:?}", l.theta());
        }
        // Memory keys are midpoints of moves between allowed postures.
        assert!((0..l.memory_len()).all(|i| within(l.memory().key(i))));
    }

    /// Under a period of 3 each command is held for 3 micro-actions: the stored
    /// Δθ come in runs of three equal ones (no stop is near on this arm).
    #[test]
    fn a_control_period_holds_each_command() {
        let mut l = learner(7, 600);
        assert!(l.set_motor_constraints(&MotorConstraints { period: 3, ..MotorConstraints::default() }));
        let mut rng = Rng::seed_from_u64(6);
        let mut attempts = Vec::new();
        l.reach(&[40.0, 10.0], &mut rng, &mut attempts);
        let n = l.memory_len();
        assert!(n >= 60, "{n}");
        let m = l.memory();
        // The first impulses are exploration (no model yet): q = 20 steps, a new
        // random command at steps 0, 3, 6, …, 18.
        // (Stored Δθ are measured moves, (θ + Δθ) − θ, equal up to rounding.)
        let same = |a: usize, b: usize| m.command(a).iter().zip(m.command(b)).all(|(x, y)| (x - y).abs() < 1e-12);
        for k in 0..20 {
            assert!(same(k, k - k % 3), "step {k}");
            if k % 3 == 0 && k > 0 {
                assert!(!same(k, k - 1), "a new command at step {k}");
            }
        }
    }

    /// Under ε_D a sub-goal perceived as reached ends its attempt with γ = 0,
    /// and the hand stops within ε_D of it.
    #[test]
    fn perception_tolerance_decides_reached() {
        let mut l = learner(7, 20_000);
        assert!(l.set_motor_constraints(&MotorConstraints { tolerance: Some(4.0), ..MotorConstraints::default() }));
        let mut rng = Rng::seed_from_u64(2);
        let mut attempts = Vec::new();
        // Three goals: the third starts from rest, so the next one does not.
        for _ in 0..3 {
            l.reach(&[40.0, 15.0], &mut rng, &mut attempts);
        }
        let mut perceived = 0;
        for a in &attempts {
            let miss = distance(&a.goal, &a.reached);
            if miss <= 4.0 {
                assert_eq!(a.competence, 0.0, "{a:?}");
                perceived += 1;
            } else {
                assert_eq!(a.competence, competence(&a.goal, &a.reached, &a.start, &CompetenceParams::default()));
            }
        }
        assert!(perceived > 10, "{perceived} of {}", attempts.len());
        // A sub-goal 2 units away from where the hand is: perceived reached
        // at once, no micro-action spent.
        let before = l.steps();
        let hand = l.outcome();
        l.reach(&[hand[0] - 2.0, hand[1]], &mut rng, &mut attempts);
        assert_eq!(l.steps(), before);
    }
}
