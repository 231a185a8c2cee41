//! Learners: a body together with the learner's memory and its lower level of
//! active learning. Strategies drive a learner through the [`Learner`] trait
//! and never see which body is behind it.
//!
//! - [`arm::ArmLearner`]: the planar arm moved by micro-actions, with the
//!   reaching and exploration phases of §2.3.3;
//! - [`episodic_arm::EpisodicArmLearner`]: the same arm commanded one whole
//!   posture at a time, as episodic goal-babbling libraries do;
//! - [`synergy::SynergyLearner`]: any body driven by one motor synergy per
//!   experimentation (the quadruped, the playground), with the lower level
//!   of §3.1.5.

pub mod arm;
pub mod episodic_arm;
pub mod playground;
pub mod quadruped;
pub mod synergy;

use serde::{Deserialize, Serialize};

use crate::Rng;
use crate::body::quadruped::Gait;
use crate::evaluation::Evaluation;
use crate::memory::SearchWork;
use crate::space::Bounds;

/// One reaching attempt (a sub-goal or the goal itself) and its result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    pub goal: Vec<f64>,
    pub start: Vec<f64>,
    pub reached: Vec<f64>,
    /// γ of eq. 4.
    pub competence: f64,
    /// `Some(i)` for the i-th of l sub-goals (1-based), `None` for the goal itself.
    pub subgoal: Option<u32>,
    /// The learner's step count when the attempt ended.
    pub step: u64,
}

/// The space a motor-babbling strategy explores: `context` leading coordinates
/// that the learner's state fixes (the current θ for the arm) followed by the
/// coordinates of the command it chooses (Δθ).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotorSpace {
    pub bounds: Bounds,
    pub context_dims: usize,
}

/// Maturational constraints on the lower level (McSAGG-RIAC, §3.1.2), set by
/// the strategy between goals. The default is no constraint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorConstraints<'a> {
    /// Time steps between control impulses (eq. 5): a command is held this long
    /// before feedback updates it.
    pub period: u32,
    /// ε_D (eq. 6): a (sub-)goal within this distance of the hand is perceived
    /// as reached — the attempt ends and its competence is 0.
    pub tolerance: Option<f64>,
    /// r_i (eq. 7): joint i may only be commanded within [−r_i, r_i].
    pub ranges: Option<&'a [f64]>,
    /// The control-space window of the quadruped's McSAGG-RIAC In&Out
    /// (§3.1.5): commands are drawn and clamped within this box.
    pub window: Option<&'a Bounds>,
}

impl Default for MotorConstraints<'_> {
    fn default() -> Self {
        Self { period: 1, tolerance: None, ranges: None, window: None }
    }
}

/// The learners a config can name, as one type, which a run holds so that
/// its state can be saved (see [`crate::run::Run::snapshot`]).
#[derive(Serialize, Deserialize)]
pub enum AnyLearner {
    Arm(Box<arm::ArmLearner>),
    EpisodicArm(Box<episodic_arm::EpisodicArmLearner>),
    Quadruped(Box<synergy::SynergyLearner<crate::body::Quadruped>>),
    Playground(Box<synergy::SynergyLearner<crate::body::Playground>>),
}

impl AnyLearner {
    pub fn get(&self) -> &dyn Learner {
        match self {
            Self::Arm(l) => l.as_ref(),
            Self::EpisodicArm(l) => l.as_ref(),
            Self::Quadruped(l) => l.as_ref(),
            Self::Playground(l) => l.as_ref(),
        }
    }

    pub fn get_mut(&mut self) -> &mut dyn Learner {
        match self {
            Self::Arm(l) => l.as_mut(),
            Self::EpisodicArm(l) => l.as_mut(),
            Self::Quadruped(l) => l.as_mut(),
            Self::Playground(l) => l.as_mut(),
        }
    }
}

/// What a strategy can ask of a body and its lower level.
pub trait Learner: Send {
    /// The goal space S'.
    fn goal_space(&self) -> &Bounds;
    /// Steps done so far (micro-actions, or experimentations for episodic bodies).
    fn steps(&self) -> u64;
    /// The step budget of the run.
    fn budget(&self) -> u64;
    /// Raises the budget by `steps` (a run continued past its end); the
    /// last evaluation moves to the new end.
    fn extend(&mut self, steps: u64);
    fn exhausted(&self) -> bool {
        self.steps() >= self.budget()
    }
    /// Tries to reach `goal`, learning on the way; pushes one [`Attempt`] per
    /// reaching attempt, sub-goals first and the goal last.
    fn reach(&mut self, goal: &[f64], rng: &mut Rng, attempts: &mut Vec<Attempt>);
    /// The motor space of the ACTUATOR strategies.
    fn motor_space(&self) -> &MotorSpace;
    /// The current context (see [`MotorSpace`]), written into `out`.
    fn motor_context(&self, out: &mut Vec<f64>);
    /// Executes one motor command, learning from it. With `predict`, returns the
    /// error of the prediction the learner's model made beforehand.
    fn babble(&mut self, command: &[f64], predict: bool, rng: &mut Rng) -> Option<f64>;
    /// The space of whole commands a demonstration gives: a posture of the
    /// arm, the episodic bodies' motor space.
    fn demonstration_space(&self) -> Bounds {
        self.motor_space().bounds.clone()
    }
    /// Does a whole command given by a demonstrator (a point of
    /// [`demonstration_space`](Self::demonstration_space)), learning from
    /// what it observes as from its own experimentations; the outcome it
    /// observed, or None once the budget is spent. Episodic bodies do it
    /// as one experimentation.
    fn imitate(&mut self, command: &[f64], rng: &mut Rng) -> Option<Vec<f64>> {
        let before = self.steps();
        self.babble(command, false, rng);
        (self.steps() > before).then(|| self.outcome())
    }
    /// Evaluations completed since the last call, in the order they fell due.
    fn drain_evaluations(&mut self, out: &mut Vec<Evaluation>);
    /// The evaluation under way, for learners that defer theirs (the arm's
    /// reaching of the test goals, the quadruped's experimentations): test
    /// goals done so far, and in all. Always `None` for learners that
    /// compute each evaluation when it falls due: the episodic arm, whose
    /// evaluation is one neighbour search and one posture per test goal
    /// (milliseconds), and the arm with a bounded memory.
    fn evaluating(&self) -> Option<(usize, usize)> {
        None
    }
    /// Computes the next part of the evaluation under way, on the model as
    /// it was when it fell due: the arm advances one chain of test goals per
    /// thread (a chain: the goals that share a start) by a bounded number
    /// of planning steps, the quadruped runs one experimentation per
    /// thread. The call that completes it makes it drainable. Later
    /// evaluations wait their turn.
    fn evaluate_some(&mut self) {}
    /// The hand (outcome) position now.
    fn outcome(&self) -> Vec<f64>;
    /// Points to draw the body's current posture with (base, joints, hand).
    fn posture(&self) -> Vec<[f64; 2]>;
    /// Samples in memory.
    fn memory_len(&self) -> usize;
    /// The work of the memory's neighbour searches so far (zeros for learners
    /// whose index does not count it): what the `growth` bench reports.
    fn search_work(&self) -> SearchWork {
        SearchWork::default()
    }
    /// Applies maturational constraints to learning from now on (evaluations
    /// stay unconstrained: the yardstick does not mature). Returns false, and
    /// changes nothing, for a body without a control space to constrain.
    fn set_motor_constraints(&mut self, _constraints: &MotorConstraints) -> bool {
        false
    }
    /// The motion of the last experimentation, part by part, for bodies that
    /// have one to show (the quadruped's gait); replayed, so it costs nothing
    /// until asked for.
    fn gait(&self) -> Option<Gait> {
        None
    }
    /// Every whole motor command tried so far, for episodic bodies whose
    /// commands are worth a histogram (the quadruped's synergies); empty otherwise.
    fn commands(&self) -> Vec<&[f64]> {
        Vec::new()
    }
    /// The outcome of each of [`commands`](Self::commands), in the same order.
    fn outcomes(&self) -> Vec<&[f64]> {
        Vec::new()
    }
}
