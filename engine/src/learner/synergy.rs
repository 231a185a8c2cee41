//! The episodic lower level of §3.1.5, for bodies driven by one motor synergy
//! per experimentation (the quadruped): a synergy 𝒴 goes in, an outcome comes
//! out, with no context and no set-point (eq. 10).
//!
//! **Reaching phase** (eqs. 11–13): the l stored outcomes nearest the goal;
//! for each, the m stored synergies nearest its synergy; of those l sets, the
//! one whose synergies spread least; from it a local linear inverse model
//! Δ𝒴 = B·Δx, with B = Δ𝒴·Δx⁺ (pseudo-inverse), gives 𝒴_g.
//!
//! **Exploration phase** (eq. 14): when the reaching attempt got no closer to
//! the goal than the closest outcome known before it, x_c, one more
//! experimentation tries 𝒴 = 𝒴_c + λ·rand(n)·D(x_g, x_c), rand uniform in [−1, 1].
//!
//! Distances, spreads and the linear model live in coordinates rescaled to
//! [0, 1] per dimension (goal space and synergy space alike), so that, as the
//! chapter puts it, an angle error of 1/(4π) weighs as much as 1/90 of u.
//! Competence is eq. 9: −D(x_g, x_f)/‖x_g − x_rest‖ in those coordinates.

use std::collections::VecDeque;

use nalgebra::DMatrix;
use rand::Rng as _;
use serde::{Deserialize, Serialize};

use super::{Attempt, Learner, MotorConstraints, MotorSpace};
use crate::Rng;
use crate::body::quadruped::Gait;
use crate::competence::{CompetenceParams, competence};
use crate::config::ConfigError;
use crate::evaluation::{Evaluation, EvaluationConfig, Schedule};
use crate::memory::{AnyIndex, IndexKind, Memory, Neighbour, NeighbourIndex};
use crate::space::Bounds;

/// A body commanded one whole motor command per experimentation.
pub trait EpisodicBody: Send {
    /// The space S of commands (synergies).
    fn command_space(&self) -> Bounds;
    /// The outcome at rest: where every experimentation starts from.
    fn rest_outcome(&self) -> Vec<f64>;
    /// Runs `command` from the rest state and writes the outcome into `out`.
    fn execute(&self, command: &[f64], out: &mut [f64]);
    /// Points to draw the body with after an experimentation that ended at `outcome`.
    fn posture(&self, outcome: &[f64]) -> Vec<[f64; 2]>;
    /// The motion `command` makes, part by part, for viewers.
    fn gait(&self, _command: &[f64]) -> Option<Gait> {
        None
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SynergyParams {
    /// l: outcomes nearest the goal whose synergies seed candidate sets (eq. 11).
    pub l: usize,
    /// m: synergies per candidate set (eq. 12); the linear model is fitted on m points.
    pub m: usize,
    /// λ of eq. 14, in rescaled units: the perturbation's half-width per unit
    /// of rescaled distance to the goal.
    pub lambda: f64,
    /// Random synergies tried before the inverse model is used.
    pub bootstrap: u64,
    /// Index over the n-dimensional synergies (the 3-D outcomes use `memory.index`).
    pub command_index: IndexKind,
}

impl Default for SynergyParams {
    /// l = 10 and m = 8: enough neighbours for a 3-input linear model to be
    /// over-determined (m > 3 + 1) while staying local; λ = 0.5: a goal a
    /// tenth of the goal space away perturbs each synergy value by up to 5 %
    /// of its range. The chapter gives no values.
    fn default() -> Self {
        Self { l: 10, m: 8, lambda: 0.5, bootstrap: 10, command_index: IndexKind::BruteForce }
    }
}

impl SynergyParams {
    /// Checks every field; the error names the first bad one, below `synergy`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(1..=1000).contains(&self.l) {
            return Err(ConfigError::new("l", format!("{} must be between 1 and 1000", self.l)));
        }
        if !(2..=1000).contains(&self.m) {
            return Err(ConfigError::new("m", format!("{} must be between 2 and 1000", self.m)));
        }
        crate::config::non_negative("lambda", self.lambda, "")
    }
}

/// Rescaling of a box to [0, 1] per dimension.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Unit {
    lo: Vec<f64>,
    width: Vec<f64>,
}

impl Unit {
    fn new(b: &Bounds) -> Self {
        Self { lo: (0..b.dims()).map(|d| b.lo(d)).collect(), width: (0..b.dims()).map(|d| b.width(d).max(f64::MIN_POSITIVE)).collect() }
    }

    fn to_unit(&self, x: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = (x[i] - self.lo[i]) / self.width[i];
        }
    }

    fn unit_to(&self, u: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.lo[i] + u[i] * self.width[i];
        }
    }
}

#[derive(Serialize, Deserialize)]
pub struct SynergyLearner<B: EpisodicBody> {
    body: B,
    goal_space: Bounds,
    motor_space: MotorSpace,
    /// The command box in force: S, or its intersection with a maturational window.
    window: Bounds,
    params: SynergyParams,
    competence: CompetenceParams,
    goal_unit: Unit,
    command_unit: Unit,
    /// Keyed by rescaled outcome; commands and outcomes stored raw.
    memory: Memory,
    /// Keyed by rescaled command, same ids.
    commands: AnyIndex,
    rest: Vec<f64>,
    rest_unit: Vec<f64>,
    last_command: Option<Vec<f64>>,
    last_outcome: Vec<f64>,
    steps: u64,
    budget: u64,
    test_goals: Vec<Vec<f64>>,
    schedule: Schedule,
    evaluations: Vec<Evaluation>,
    /// Evaluations that fell due and still have experimentations to run.
    deferred: VecDeque<Deferred>,
    near: Vec<Neighbour>,
    set: Vec<Neighbour>,
    best: Vec<usize>,
}

impl<B: EpisodicBody> SynergyLearner<B> {
    #[allow(clippy::too_many_arguments)] // the body and the parts of a Config it uses, as the other learners take them
    pub fn new(
        body: B,
        goal_space: Bounds,
        params: SynergyParams,
        competence: CompetenceParams,
        outcome_index: IndexKind,
        budget: u64,
        test_goals: Vec<Vec<f64>>,
        evaluation: &EvaluationConfig,
    ) -> Self {
        let space = body.command_space();
        let (n, d) = (space.dims(), goal_space.dims());
        let rest = body.rest_outcome();
        let goal_unit = Unit::new(&goal_space);
        let mut rest_unit = vec![0.0; d];
        goal_unit.to_unit(&rest, &mut rest_unit);
        let mut learner = Self {
            motor_space: MotorSpace { bounds: space.clone(), context_dims: 0 },
            window: space.clone(),
            command_unit: Unit::new(&space),
            goal_unit,
            memory: Memory::new(outcome_index, d, n, d),
            commands: AnyIndex::new(params.command_index, n),
            last_outcome: rest.clone(),
            rest,
            rest_unit,
            last_command: None,
            steps: 0,
            budget,
            test_goals,
            schedule: Schedule::new(evaluation.every, budget),
            evaluations: Vec::new(),
            deferred: VecDeque::new(),
            near: Vec::new(),
            set: Vec::new(),
            best: Vec::new(),
            body,
            goal_space,
            params,
            competence,
        };
        if learner.schedule.take(0) {
            // Nothing learned yet: no experimentation to wait for.
            learner.fall_due();
            while learner.evaluating().is_some() {
                learner.evaluate_some();
            }
        }
        learner
    }

    pub fn body(&self) -> &B {
        &self.body
    }

    /// One experimentation, stored in memory; None once the budget is spent.
    fn experiment(&mut self, command: &[f64]) -> Option<Vec<f64>> {
        if self.steps >= self.budget {
            return None;
        }
        let mut outcome = vec![0.0; self.goal_space.dims()];
        self.body.execute(command, &mut outcome);
        let mut key = vec![0.0; outcome.len()];
        self.goal_unit.to_unit(&outcome, &mut key);
        let mut ckey = vec![0.0; command.len()];
        self.command_unit.to_unit(command, &mut ckey);
        self.memory.push(&key, command, &outcome);
        self.commands.insert(&ckey);
        self.last_command = Some(command.to_vec());
        self.last_outcome.clone_from(&outcome);
        self.steps += 1;
        if self.schedule.take(self.steps) {
            self.fall_due();
        }
        Some(outcome)
    }

    /// The reaching phase (eqs. 11–13): the synergy the local inverse model
    /// gives for `goal`, clamped into the command box; false with no memory.
    pub fn inverse(&mut self, goal: &[f64], out: &mut Vec<f64>) -> bool {
        let (l, m) = (self.params.l, self.params.m);
        let mut g = vec![0.0; goal.len()];
        self.goal_unit.to_unit(goal, &mut g);
        self.memory.nearest(&g, l, &mut self.near);
        if self.near.is_empty() {
            return false;
        }
        // Eqs. 12–13: among the l candidate sets, the one of smallest spread.
        let n = self.motor_space.bounds.dims();
        let mut ckey = vec![0.0; n];
        let mut best_spread = f64::INFINITY;
        for i in 0..self.near.len() {
            let id = self.near[i].id;
            self.command_unit.to_unit(self.memory.command(id), &mut ckey);
            self.commands.nearest(&ckey, m, &mut self.set);
            let spread = self.spread(&self.set);
            if spread < best_spread {
                best_spread = spread;
                self.best.clear();
                self.best.extend(self.set.iter().map(|s| s.id));
            }
        }
        let unit = self.fit(&g);
        out.resize(n, 0.0);
        self.command_unit.unit_to(&unit, out);
        self.window.clamp(out);
        true
    }

    /// σ of a set's synergies (rescaled): the mean over dimensions of the standard deviation.
    fn spread(&self, set: &[Neighbour]) -> f64 {
        let n = self.motor_space.bounds.dims();
        let k = set.len() as f64;
        let mut total = 0.0;
        for d in 0..n {
            let (mut s, mut s2) = (0.0, 0.0);
            for nb in set {
                let c = self.memory.command(nb.id)[d];
                let u = (c - self.command_unit.lo[d]) / self.command_unit.width[d];
                s += u;
                s2 += u * u;
            }
            let mean = s / k;
            total += (s2 / k - mean * mean).max(0.0).sqrt();
        }
        total / n as f64
    }

    /// The linear inverse model on the chosen set, evaluated at the goal `g`
    /// (rescaled): 𝒴 = Ȳ + Δ𝒴·Δx⁺·(g − x̄), in rescaled command coordinates.
    fn fit(&self, g: &[f64]) -> Vec<f64> {
        let (n, d, k) = (self.motor_space.bounds.dims(), g.len(), self.best.len());
        let mut y = DMatrix::<f64>::zeros(n, k);
        let mut x = DMatrix::<f64>::zeros(d, k);
        let (mut ck, mut ok) = (vec![0.0; n], vec![0.0; d]);
        for (j, &id) in self.best.iter().enumerate() {
            self.command_unit.to_unit(self.memory.command(id), &mut ck);
            ok.copy_from_slice(self.memory.key(id));
            y.column_mut(j).copy_from_slice(&ck);
            x.column_mut(j).copy_from_slice(&ok);
        }
        let y_mean = y.column_mean();
        let x_mean = x.column_mean();
        for j in 0..k {
            let mut c = y.column_mut(j);
            c -= &y_mean;
            let mut c = x.column_mut(j);
            c -= &x_mean;
        }
        let mut out: Vec<f64> = y_mean.iter().copied().collect();
        if let Ok(pinv) = x.pseudo_inverse(1e-9) {
            let dx = nalgebra::DVector::from_iterator(d, g.iter().zip(x_mean.iter()).map(|(a, b)| a - b));
            let dy = &y * pinv * dx;
            out.iter_mut().zip(dy.iter()).for_each(|(o, v)| *o += v);
        }
        out
    }

    /// The stored outcome nearest `goal` (x_c) and its synergy (𝒴_c).
    fn closest(&mut self, goal: &[f64]) -> Option<(f64, Vec<f64>)> {
        let mut g = vec![0.0; goal.len()];
        self.goal_unit.to_unit(goal, &mut g);
        self.memory.nearest(&g, 1, &mut self.near);
        self.near.first().map(|n| (n.dist2.sqrt(), self.memory.command(n.id).to_vec()))
    }

    /// Distance between two outcomes in rescaled coordinates.
    fn unit_distance(&self, a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).zip(&self.goal_unit.width).map(|((x, y), w)| ((x - y) / w).powi(2)).sum::<f64>().sqrt()
    }

    fn attempt(&self, goal: &[f64], reached: &[f64]) -> Attempt {
        let (mut g, mut r) = (vec![0.0; goal.len()], vec![0.0; goal.len()]);
        self.goal_unit.to_unit(goal, &mut g);
        self.goal_unit.to_unit(reached, &mut r);
        Attempt {
            goal: goal.to_vec(),
            start: self.rest.clone(),
            reached: reached.to_vec(),
            competence: competence(&g, &r, &self.rest_unit, &self.competence),
            subgoal: None,
            step: self.steps,
        }
    }

    fn random_command(&self, rng: &mut Rng) -> Vec<f64> {
        self.window.sample(rng)
    }

    /// An evaluation falls due: the inverse model's command for each test
    /// goal is chosen now, from the model as it is; the experimentations
    /// that measure them, the slow part (one simulation each for the
    /// quadruped), are left to [`Learner::evaluate_some`].
    fn fall_due(&mut self) {
        let mut commands = Vec::with_capacity(self.test_goals.len());
        let mut command = Vec::new();
        for i in 0..self.test_goals.len() {
            let goal = self.test_goals[i].clone();
            // The yardstick does not mature: evaluate over the whole of S.
            let window = std::mem::replace(&mut self.window, self.motor_space.bounds.clone());
            let ok = self.inverse(&goal, &mut command);
            self.window = window;
            commands.push(ok.then(|| command.clone()));
        }
        self.deferred.push_back(Deferred { step: self.steps, commands, reached: Vec::new() });
    }
}

/// An evaluation that fell due at `step`: the command chosen for each test
/// goal (`None`: no model yet, the outcome is the rest), and the outcomes
/// of those run so far, in goal order.
#[derive(Serialize, Deserialize)]
struct Deferred {
    step: u64,
    commands: Vec<Option<Vec<f64>>>,
    reached: Vec<Vec<f64>>,
}

impl<B: EpisodicBody> Learner for SynergyLearner<B> {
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
        let mut command = Vec::new();
        let known = self.closest(goal);
        if self.steps < self.params.bootstrap || !self.inverse(goal, &mut command) {
            command = self.random_command(rng);
        }
        let Some(reached) = self.experiment(&command) else { return };
        attempts.push(self.attempt(goal, &reached));
        // Eq. 14: no closer than x_c — explore around 𝒴_c.
        let Some((d_c, y_c)) = known else { return };
        if self.steps <= self.params.bootstrap || self.unit_distance(goal, &reached) <= d_c {
            return;
        }
        let mut u = vec![0.0; y_c.len()];
        self.command_unit.to_unit(&y_c, &mut u);
        let a = self.params.lambda * d_c;
        for v in &mut u {
            *v += a * rng.random_range(-1.0..=1.0);
        }
        self.command_unit.unit_to(&u, &mut command);
        self.window.clamp(&mut command);
        let Some(reached) = self.experiment(&command) else { return };
        attempts.push(self.attempt(goal, &reached));
    }

    fn motor_space(&self) -> &MotorSpace {
        &self.motor_space
    }

    fn motor_context(&self, out: &mut Vec<f64>) {
        out.clear();
    }

    fn babble(&mut self, command: &[f64], predict: bool, _rng: &mut Rng) -> Option<f64> {
        let mut predicted = None;
        if predict {
            let mut ckey = vec![0.0; command.len()];
            self.command_unit.to_unit(command, &mut ckey);
            self.commands.nearest(&ckey, 1, &mut self.near);
            predicted = self.near.first().map(|n| self.memory.outcome(n.id).to_vec());
        }
        let reached = self.experiment(command)?;
        predict.then(|| self.unit_distance(&reached, predicted.as_deref().unwrap_or(&self.rest)))
    }

    fn drain_evaluations(&mut self, out: &mut Vec<Evaluation>) {
        out.append(&mut self.evaluations);
    }

    fn evaluating(&self) -> Option<(usize, usize)> {
        self.deferred.front().map(|e| (e.reached.len(), e.commands.len()))
    }

    /// Runs as many of the evaluation's experimentations as there are
    /// threads (one after the other, as a whole evaluation ran them): the
    /// result is the one of running them all when it fell due.
    fn evaluate_some(&mut self) {
        let Some(e) = self.deferred.front_mut() else { return };
        let mut reached = vec![0.0; self.goal_space.dims()];
        for _ in 0..rayon::current_num_threads() {
            let i = e.reached.len();
            let Some(command) = e.commands.get(i) else { break };
            match command {
                Some(c) => self.body.execute(c, &mut reached),
                None => reached.clone_from(&self.rest),
            }
            e.reached.push(reached.clone());
        }
        if e.reached.len() == e.commands.len() {
            let e = self.deferred.pop_front().expect("read above");
            self.evaluations.push(Evaluation::new(e.step, &self.test_goals, &e.reached));
        }
    }

    fn outcome(&self) -> Vec<f64> {
        self.last_outcome.clone()
    }

    fn posture(&self) -> Vec<[f64; 2]> {
        self.body.posture(&self.last_outcome)
    }

    fn memory_len(&self) -> usize {
        self.memory.len()
    }

    /// The control-space window of McSAGG-RIAC In&Out; other constraints
    /// (period, tolerance, ranges) belong to the micro-action arm.
    fn set_motor_constraints(&mut self, constraints: &MotorConstraints) -> bool {
        let Some(w) = constraints.window else { return false };
        let s = &self.motor_space.bounds;
        let clipped = (0..s.dims()).map(|d| {
            let (lo, hi) = (w.lo(d).max(s.lo(d)), w.hi(d).min(s.hi(d)));
            // A window wholly outside S shrinks to S's nearest point.
            if lo <= hi { [lo, hi] } else { [w.lo(d).clamp(s.lo(d), s.hi(d)); 2] }
        });
        self.window = Bounds::new(clipped.collect());
        true
    }

    fn gait(&self) -> Option<Gait> {
        self.body.gait(self.last_command.as_deref()?)
    }

    fn commands(&self) -> Vec<&[f64]> {
        (0..self.memory.len()).map(|i| self.memory.command(i)).collect()
    }

    fn outcomes(&self) -> Vec<&[f64]> {
        (0..self.memory.len()).map(|i| self.memory.outcome(i)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::distance;
    use rand::SeedableRng;

    /// A synthetic body: outcome = A·𝒴 + b, on a 6-D command and a 2-D outcome.
    struct Linear;

    const A: [[f64; 6]; 2] = [[2.0, -1.0, 0.5, 0.0, 0.0, 1.0], [0.0, 1.0, 1.0, -2.0, 0.5, 0.0]];

    impl EpisodicBody for Linear {
        fn command_space(&self) -> Bounds {
            Bounds::symmetric(6, 1.0)
        }
        fn rest_outcome(&self) -> Vec<f64> {
            vec![0.0, 0.0]
        }
        fn execute(&self, c: &[f64], out: &mut [f64]) {
            for (o, row) in out.iter_mut().zip(&A) {
                *o = row.iter().zip(c).map(|(a, y)| a * y).sum::<f64>() + 0.25;
            }
        }
        fn posture(&self, o: &[f64]) -> Vec<[f64; 2]> {
            vec![[o[0], o[1]]]
        }
    }

    fn learner(budget: u64) -> SynergyLearner<Linear> {
        SynergyLearner::new(
            Linear,
            Bounds::symmetric(2, 8.0),
            SynergyParams::default(),
            CompetenceParams::default(),
            IndexKind::KdTree,
            budget,
            vec![vec![1.0, -2.0], vec![-3.0, 0.5]],
            &EvaluationConfig { every: 0, ..EvaluationConfig::default() },
        )
    }

    /// On a linear body the local model is exact: from random samples the
    /// inverse model's synergy lands on the goal.
    #[test]
    fn the_inverse_model_recovers_a_linear_map() {
        let mut l = learner(500);
        let mut rng = Rng::seed_from_u64(1);
        for _ in 0..200 {
            let c = l.motor_space().bounds.sample(&mut rng);
            l.babble(&c, false, &mut rng);
        }
        let mut c = Vec::new();
        let mut out = [0.0; 2];
        for goal in [[1.0, -2.0], [-1.5, 0.5], [0.3, 0.3]] {
            assert!(l.inverse(&goal, &mut c));
            Linear.execute(&c, &mut out);
            assert!(distance(&out, &goal) < 1e-6, "{goal:?} → {out:?}");
        }
    }

    #[test]
    fn competence_is_eq_9_in_rescaled_coordinates() {
        let l = learner(10);
        // Goal space [−8, 8]²: width 16. Goal (4, 0), reached (2, 0): rescaled
        // miss 2/16 over a rescaled span of 4/16: C = −1/2.
        let a = l.attempt(&[4.0, 0.0], &[2.0, 0.0]);
        assert!((a.competence + 0.5).abs() < 1e-12);
        // ‖x_g − x_rest‖ = 0 and reached elsewhere: min_C.
        assert_eq!(l.attempt(&[0.0, 0.0], &[1.0, 0.0]).competence, -1.0);
    }

    #[test]
    fn an_attempt_that_gets_no_closer_explores_around_the_closest_synergy() {
        let mut l = learner(1000);
        let mut rng = Rng::seed_from_u64(2);
        let mut attempts = Vec::new();
        // A goal outside what the body can reach (|x| ≤ 4.75): the model's
        // synergy is clamped into S and misses; the learner then explores.
        for _ in 0..60 {
            l.reach(&[7.9, 7.9], &mut rng, &mut attempts);
        }
        assert!(attempts.len() > 60, "exploration adds experimentations: {}", attempts.len());
        assert_eq!(l.steps(), attempts.len() as u64);
        // Every reachable goal is eventually reached closely.
        attempts.clear();
        for _ in 0..30 {
            l.reach(&[2.0, -1.0], &mut rng, &mut attempts);
        }
        let last = attempts.last().unwrap();
        assert!(distance(&last.reached, &[2.0, -1.0]) < 0.05, "{last:?}");
    }

    #[test]
    fn a_window_keeps_commands_inside() {
        let mut l = learner(300);
        let w = Bounds::new(vec![[0.0, 0.2], [-0.1, 0.1], [-1.0, 1.0], [0.5, 2.0], [-3.0, -2.0], [-1.0, 1.0]]);
        assert!(l.set_motor_constraints(&MotorConstraints { window: Some(&w), ..MotorConstraints::default() }));
        let mut rng = Rng::seed_from_u64(3);
        let mut attempts = Vec::new();
        while !l.exhausted() {
            l.reach(&[3.0, 3.0], &mut rng, &mut attempts);
        }
        let inside = Bounds::new(vec![[0.0, 0.2], [-0.1, 0.1], [-1.0, 1.0], [0.5, 1.0], [-1.0, -1.0], [-1.0, 1.0]]);
        for i in 0..l.memory.len() {
            assert!(inside.contains(l.memory.command(i)), "{:?}", l.memory.command(i));
        }
    }
}
