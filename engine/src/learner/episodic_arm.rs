//! The planar arm commanded episodically: a motor command is a whole posture θ,
//! its outcome the hand position it puts the hand at, one experimentation per
//! step. This is how episodic goal-babbling libraries (explauto and the like)
//! pose the arm task, so babble's strategies can be compared with theirs.
//!
//! The inverse model is nearest-neighbour: for a goal, the posture whose stored
//! outcome is nearest; while learning, that posture is perturbed by a uniform
//! local exploration of half-width σ, and the result stored.

use rand::Rng as _;
use serde::{Deserialize, Serialize};

use super::{Attempt, Learner, MotorSpace};
use crate::Rng;
use crate::body::{ArmConfig, PlanarArm};
use crate::competence::{CompetenceParams, competence};
use crate::evaluation::{Evaluation, EvaluationConfig, Schedule};
use crate::memory::{AnyIndex, IndexKind, Memory, Neighbour, NeighbourIndex};
use crate::space::{Bounds, distance};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EpisodicParams {
    /// σ: half-width (rad) of the uniform perturbation of the inverse model's posture.
    pub explore_amplitude: f64,
    /// Random postures tried before the inverse model is used.
    pub bootstrap: u64,
}

impl Default for EpisodicParams {
    fn default() -> Self {
        Self { explore_amplitude: 0.05, bootstrap: 10 }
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
        let theta = body.rest();
        let hand = body.hand(&theta);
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

    /// The inverse model: the stored posture whose outcome is nearest `goal`.
    fn inverse_posture(&mut self, goal: &[f64], out: &mut Vec<f64>) -> bool {
        self.inverse.nearest(goal, 1, &mut self.neighbours);
        let Some(n) = self.neighbours.first() else { return false };
        out.clear();
        out.extend_from_slice(self.inverse.command(n.id));
        true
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

    fn reach(&mut self, goal: &[f64], rng: &mut Rng, attempts: &mut Vec<Attempt>) {
        let mut theta = Vec::with_capacity(self.body.dofs());
        if self.steps < self.params.bootstrap || !self.inverse_posture(goal, &mut theta) {
            theta = self.motor_space.bounds.sample(rng);
        } else {
            let a = self.params.explore_amplitude;
            theta.iter_mut().for_each(|t| *t += rng.random_range(-a..=a));
        }
        let Some(reached) = self.experiment(&theta) else { return };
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
