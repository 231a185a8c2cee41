//! The planar arm commanded episodically: a motor command is a whole posture θ,
//! its outcome the hand position it puts the hand at, one experimentation per
//! step. This is how episodic goal-babbling libraries (explauto and the like)
//! pose the arm task, so babble's strategies can be compared with theirs.
//!
//! The inverse model is nearest-neighbour: for a goal, the posture whose stored
//! outcome is nearest. While learning, that posture is perturbed by random
//! noise of a scale fitted to how far its outcome misses the goal, and the
//! result stored (see [`EpisodicParams`]).

use rand::Rng as _;
use serde::{Deserialize, Serialize};

use super::{Attempt, Learner, MotorSpace};
use crate::Rng;
use crate::body::{ArmConfig, PlanarArm};
use crate::competence::{CompetenceParams, competence};
use crate::evaluation::{Evaluation, EvaluationConfig, Schedule};
use crate::memory::{AnyIndex, IndexKind, Memory, Neighbour, NeighbourIndex};
use crate::space::{Bounds, distance};

/// The distribution of each joint's exploration perturbation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Noise {
    /// Gaussian.
    Gaussian,
    /// Uniform on [−√3 σ, √3 σ] (standard deviation σ).
    Uniform,
}

/// The episodic lower level: bootstrap, then the inverse model's posture
/// perturbed by noise. Each joint j's perturbation has standard deviation
/// σ_j = f · range_j / √n (n joints), so that the whole posture moves by
/// f times the joint range (RMS over joints) in root mean square, whatever n:
/// per-joint noise of a fixed σ would move the hand of a longer chain
/// farther (by ~√n), and no one σ would suit 7 and 30 joints. The fraction is
///
/// f = min(`explore`, `miss_factor` · miss / (gain · range_rms)),
///
/// where miss is the distance from the goal to the nearest stored outcome and
/// gain the hand's displacement per radian of posture displacement, averaged
/// over the explorations so far (the learner's estimate of its own
/// sensitivity, from its memory). Far from every outcome (an unreachable goal,
/// a region not explored yet) the noise is `explore`, wide; near one the
/// perturbation is sized to move the hand about `miss_factor` times the miss,
/// so that refining a goal reached roughly does not throw the posture away:
/// the step-size rule of random search (a step proportional to the distance
/// still to go).
///
/// The defaults (bootstrap 1000, Gaussian, `explore` 2, `miss_factor` 1.5)
/// were chosen on 7-, 15- and 30-joint arms with `examples/episodic_compare.rs`
/// and serve all three. With `explore` 2 the widest perturbation (σ_j of half
/// the range or more up to 16 joints) sends many joints to their stops: far
/// from every outcome the learner tries nearly random, often folded,
/// postures, which measured better than `explore` 1 (and folded postures
/// are how the hand gets near the base).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EpisodicParams {
    /// Random postures (uniform in the joint box) tried before the inverse
    /// model is used.
    pub bootstrap: u64,
    pub noise: Noise,
    /// f of the widest perturbation: the posture's displacement, in root mean
    /// square, as a fraction of the joint range.
    pub explore: f64,
    /// The perturbation sized to move the hand this many times the miss
    /// (0: always `explore`).
    pub miss_factor: f64,
}

impl Default for EpisodicParams {
    fn default() -> Self {
        Self { bootstrap: 1000, noise: Noise::Gaussian, explore: 2.0, miss_factor: 1.5 }
    }
}

impl EpisodicParams {
    /// f of the type's docs, for a goal missed by `miss`, a sensitivity
    /// `gain` (None before any exploration: then `explore`) and joint ranges
    /// of root mean square `range_rms`.
    pub fn fraction(&self, miss: f64, gain: Option<f64>, range_rms: f64) -> f64 {
        match gain {
            Some(g) if self.miss_factor > 0.0 && g > 0.0 && range_rms > 0.0 => self.explore.min(self.miss_factor * miss / (g * range_rms)),
            _ => self.explore,
        }
    }
}

/// The running mean of the hand's displacement per radian of posture
/// displacement over the learner's explorations (posture from the inverse
/// model's, to the one the stops let it take).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sensitivity {
    sum: f64,
    count: u64,
}

impl Sensitivity {
    /// Adds one exploration: the posture moved by `dtheta` (radians, Euclidean)
    /// and the hand by `dx`. A posture that did not move says nothing.
    pub fn add(&mut self, dtheta: f64, dx: f64) {
        if dtheta > 0.0 {
            self.sum += dx / dtheta;
            self.count += 1;
        }
    }

    pub fn gain(&self) -> Option<f64> {
        (self.count > 0).then(|| self.sum / self.count as f64)
    }
}

/// A draw of zero mean and unit variance from `noise`.
fn unit_draw(noise: Noise, rng: &mut Rng) -> f64 {
    match noise {
        Noise::Gaussian => {
            // Box–Muller, one of the pair; 1 − u ∈ (0, 1] keeps the logarithm finite.
            let u: f64 = 1.0 - rng.random::<f64>();
            let v: f64 = rng.random();
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        }
        Noise::Uniform => rng.random_range(-3f64.sqrt()..=3f64.sqrt()),
    }
}

/// Adds to each joint j of `theta` a draw from `noise` of standard deviation `sigma[j]`.
fn perturb(theta: &mut [f64], sigma: &[f64], noise: Noise, rng: &mut Rng) {
    for (t, s) in theta.iter_mut().zip(sigma) {
        *t += s * unit_draw(noise, rng);
    }
}

#[derive(Serialize, Deserialize)]
pub struct EpisodicArmLearner {
    body: PlanarArm,
    goal_space: Bounds,
    motor_space: MotorSpace,
    params: EpisodicParams,
    competence: CompetenceParams,
    /// Keyed by outcome (hand position): the inverse model's memory.
    inverse: Memory,
    /// Keyed by posture, same ids: the forward model ACTUATOR-RIAC predicts with.
    forward: AnyIndex,
    rest_hand: [f64; 2],
    theta: Vec<f64>,
    hand: [f64; 2],
    steps: u64,
    budget: u64,
    test_goals: Vec<[f64; 2]>,
    schedule: Schedule,
    evaluations: Vec<Evaluation>,
    neighbours: Vec<Neighbour>,
    /// range_j / √n for each joint j (see [`EpisodicParams`]).
    spread: Vec<f64>,
    /// √(mean of range_j²).
    range_rms: f64,
    sensitivity: Sensitivity,
    /// σ_j of the perturbation being drawn.
    #[serde(skip)]
    sigma: Vec<f64>,
}

impl EpisodicArmLearner {
    pub fn new(
        arm: &ArmConfig,
        params: EpisodicParams,
        competence: CompetenceParams,
        index_kind: IndexKind,
        budget: u64,
        test_goals: Vec<[f64; 2]>,
        evaluation: &EvaluationConfig,
    ) -> Self {
        let body = PlanarArm::new(arm);
        let n = body.dofs();
        // Every experimentation's competence is measured from the straight
        // arm's hand, as this learner was tuned and measured: the curled rest
        // (`arm.rest_curl`) is the micro-action arm's, whose moves start there.
        let theta = vec![0.0; n];
        let hand = body.hand(&theta);
        let ranges: Vec<f64> = body.joint_space().intervals().iter().map(|[lo, hi]| hi - lo).collect();
        let spread = ranges.iter().map(|r| r / (n as f64).sqrt()).collect();
        let range_rms = (ranges.iter().map(|r| r * r).sum::<f64>() / n as f64).sqrt();
        let mut learner = Self {
            goal_space: arm.goal_space.clone(),
            motor_space: MotorSpace { bounds: body.joint_space(), context_dims: 0 },
            inverse: Memory::new(index_kind, 2, n, 2),
            forward: AnyIndex::new(index_kind, n),
            rest_hand: hand,
            theta,
            hand,
            steps: 0,
            budget,
            test_goals,
            schedule: Schedule::new(evaluation.every, budget),
            evaluations: Vec::new(),
            neighbours: Vec::new(),
            spread,
            range_rms,
            sensitivity: Sensitivity::default(),
            sigma: Vec::new(),
            body,
            params,
            competence,
        };
        if learner.schedule.take(0) {
            learner.evaluate();
        }
        learner
    }

    /// One experimentation: pose θ (clamped by the stops), observe the hand, store.
    fn experiment(&mut self, theta: &[f64]) -> Option<[f64; 2]> {
        if self.steps >= self.budget {
            return None;
        }
        self.theta.copy_from_slice(theta);
        self.body.pose(&mut self.theta);
        self.hand = self.body.hand(&self.theta);
        self.inverse.push(&self.hand, &self.theta, &self.hand);
        self.forward.insert(&self.theta);
        self.steps += 1;
        if self.schedule.take(self.steps) {
            self.evaluate();
        }
        Some(self.hand)
    }

    /// The inverse model: the id of the stored sample whose outcome is
    /// nearest `goal`, its posture written into `out`.
    fn inverse_posture(&mut self, goal: &[f64], out: &mut Vec<f64>) -> Option<usize> {
        self.inverse.nearest(goal, 1, &mut self.neighbours);
        let id = self.neighbours.first()?.id;
        out.clear();
        out.extend_from_slice(self.inverse.command(id));
        Some(id)
    }

    fn evaluate(&mut self) {
        let mut outcomes = Vec::with_capacity(self.test_goals.len());
        let mut neighbours = Vec::new();
        for goal in &self.test_goals {
            self.inverse.nearest(goal, 1, &mut neighbours);
            let reached = match neighbours.first() {
                Some(n) => {
                    let mut theta = self.inverse.command(n.id).to_vec();
                    self.body.pose(&mut theta);
                    self.body.hand(&theta)
                }
                None => self.rest_hand,
            };
            outcomes.push(reached);
        }
        self.evaluations.push(Evaluation::new(self.steps, &self.test_goals, &outcomes));
    }
}

impl Learner for EpisodicArmLearner {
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
        let mut theta = Vec::with_capacity(self.body.dofs());
        let from = if self.steps < self.params.bootstrap { None } else { self.inverse_posture(goal, &mut theta) };
        match from {
            None => theta = self.motor_space.bounds.sample(rng),
            Some(id) => {
                let miss = distance(goal, self.inverse.outcome(id));
                let f = self.params.fraction(miss, self.sensitivity.gain(), self.range_rms);
                self.sigma.clear();
                self.sigma.extend(self.spread.iter().map(|s| f * s));
                perturb(&mut theta, &self.sigma, self.params.noise, rng);
            }
        }
        let Some(reached) = self.experiment(&theta) else { return };
        if let Some(id) = from {
            let moved = distance(&self.theta, self.inverse.command(id));
            self.sensitivity.add(moved, distance(&reached, self.inverse.outcome(id)));
        }
        attempts.push(Attempt {
            goal: goal.to_vec(),
            start: self.rest_hand.to_vec(),
            reached: reached.to_vec(),
            competence: competence(goal, &reached, &self.rest_hand, &self.competence),
            subgoal: None,
            step: self.steps,
        });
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
            self.forward.nearest(command, 1, &mut self.neighbours);
            predicted = self.neighbours.first().map(|n| self.inverse.outcome(n.id).to_vec());
        }
        let reached = self.experiment(command)?;
        predict.then(|| predicted.map_or(distance(&reached, &self.rest_hand), |p| distance(&reached, &p)))
    }

    fn drain_evaluations(&mut self, out: &mut Vec<Evaluation>) {
        out.append(&mut self.evaluations);
    }

    fn outcome(&self) -> Vec<f64> {
        self.hand.to_vec()
    }

    fn posture(&self) -> Vec<[f64; 2]> {
        self.body.joints(&self.theta)
    }

    fn memory_len(&self) -> usize {
        self.inverse.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Mean, standard deviation and largest magnitude of 20 000 draws of
    /// `noise` scaled by `sigma`.
    fn moments(noise: Noise, sigma: f64) -> (f64, f64, f64) {
        let mut rng = Rng::seed_from_u64(1);
        let draws: Vec<f64> = (0..20_000)
            .map(|_| {
                let mut t = [0.0];
                perturb(&mut t, &[sigma], noise, &mut rng);
                t[0]
            })
            .collect();
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        let sd = (draws.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / draws.len() as f64).sqrt();
        (mean, sd, draws.iter().fold(0.0, |m: f64, d| m.max(d.abs())))
    }

    /// Both noises have the standard deviation asked for; the uniform one
    /// stays within ±√3 σ, the Gaussian one passes it (beyond ±√3 σ lie 8 %
    /// of its draws).
    #[test]
    fn noise_has_the_sigma_asked_for() {
        let (mean, sd, max) = moments(Noise::Uniform, 0.5);
        assert!(mean.abs() < 0.01 && (sd - 0.5).abs() < 0.01 && max <= 0.5 * 3f64.sqrt(), "{mean} {sd} {max}");
        let (mean, sd, max) = moments(Noise::Gaussian, 0.5);
        assert!(mean.abs() < 0.01 && (sd - 0.5).abs() < 0.01 && max > 0.5 * 3f64.sqrt(), "{mean} {sd} {max}");
        let mut t = [1.0, 2.0];
        perturb(&mut t, &[0.0, 0.0], Noise::Gaussian, &mut Rng::seed_from_u64(2));
        assert_eq!(t, [1.0, 2.0]);
    }

    /// f = min(explore, miss_factor · miss / (gain · range_rms)), by hand:
    /// miss 3, gain 10 per radian, factor 1.5, range 2: 1.5 · 3 / 20 = 0.225;
    /// a miss of 100 asks 7.5, capped at explore = 2; no gain yet, or a
    /// factor of 0, is explore.
    #[test]
    fn the_noise_fraction_by_hand() {
        let p = EpisodicParams { explore: 2.0, miss_factor: 1.5, ..EpisodicParams::default() };
        assert!((p.fraction(3.0, Some(10.0), 2.0) - 0.225).abs() < 1e-15);
        assert_eq!(p.fraction(100.0, Some(10.0), 2.0), 2.0);
        assert_eq!(p.fraction(3.0, None, 2.0), 2.0);
        let fixed = EpisodicParams { miss_factor: 0.0, ..p };
        assert_eq!(fixed.fraction(3.0, Some(10.0), 2.0), 2.0);
    }

    /// The gain is the mean of the ratios; a posture that did not move is not counted.
    #[test]
    fn sensitivity_is_the_mean_ratio() {
        let mut s = Sensitivity::default();
        assert_eq!(s.gain(), None);
        s.add(0.5, 10.0); // 20 per radian
        s.add(2.0, 20.0); // 10 per radian
        s.add(0.0, 5.0);
        assert_eq!(s.gain(), Some(15.0));
    }

    /// Each joint's σ is f · range / √n: a 4-joint arm of range 2π has spread
    /// π each, and its RMS range is 2π.
    #[test]
    fn spread_and_rms_range() {
        let arm = ArmConfig { dofs: 4, ..ArmConfig::default() };
        let l =
            EpisodicArmLearner::new(&arm, EpisodicParams::default(), CompetenceParams::default(), IndexKind::KdTree, 10, vec![], &EvaluationConfig::default());
        assert!(l.spread.iter().all(|s| (s - std::f64::consts::PI).abs() < 1e-15));
        assert!((l.range_rms - std::f64::consts::TAU).abs() < 1e-15);
    }

    #[test]
    fn goal_babbling_closes_in_on_a_reachable_goal() {
        let arm = ArmConfig { dofs: 7, ..ArmConfig::default() };
        let mut l = EpisodicArmLearner::new(
            &arm,
            EpisodicParams::default(),
            CompetenceParams::default(),
            IndexKind::KdTree,
            2_000,
            vec![[20.0, 20.0]],
            &EvaluationConfig { every: 1_000, ..EvaluationConfig::default() },
        );
        let mut rng = Rng::seed_from_u64(3);
        let mut attempts = Vec::new();
        while !l.exhausted() {
            l.reach(&[20.0, 20.0], &mut rng, &mut attempts);
        }
        assert_eq!(attempts.len(), 2_000);
        let mut evals = Vec::new();
        l.drain_evaluations(&mut evals);
        assert_eq!(evals.iter().map(|e| e.step).collect::<Vec<_>>(), vec![0, 1000, 2000]);
        assert!(evals[2].mean < 0.5, "{evals:?}");
        assert!(evals[2].mean < evals[0].mean);
    }
}
