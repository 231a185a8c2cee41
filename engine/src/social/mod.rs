//! Social guidance (§4; SPEC §7): what a person, or a program standing in
//! for one, gives the learner besides its own choices. Social goals are
//! queued by [`crate::Run::inject_goal`] (under McSAGG-RIAC they also seed
//! a new sphere of goals); demonstrations by [`crate::Run::demonstrate`].
//!
//! A **demonstration**, after SGIM-D (Nguyen & Oudeyer 2012, *Active choice
//! of teachers, learning strategies and goals for a socially guided
//! intrinsic motivation learner*), is a whole command of the body: a posture
//! of the arm (the step-wise arm moves to it by micro-actions, the episodic
//! arm takes it at once), a synergy of the quadruped, an action of the
//! playground. The learner does it and stores what *it* observes — never an
//! outcome claimed by the demonstrator — then **mimics** it: a few
//! repetitions perturbed around it, each learned from too and counted
//! against the budget, so that it knows the neighbourhood of the
//! demonstration and not one point of it. Goal-babbling strategies do not
//! file demonstrations in their region tree: interest is the progress of
//! the learner's own competence, and a demonstration shows up there as the
//! better competence of its later goals nearby.
//!
//! A **teacher** ([`teacher`]) is a solver outside the learner that knows
//! the body and produces the command a demonstration of a point would give:
//! the arm's inverse kinematics, the quadruped's library of synergies. A
//! scripted teacher (`[social.teacher]`, the arm's) gives one every N rounds.
//!
//! An **island** ([`island`]) is a region of exploration a social goal
//! opens around itself.

pub mod island;
pub mod teacher;

use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::event::Event;
use crate::learner::Learner;

/// How the learner mimics a demonstration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MimicryParams {
    /// Perturbed repetitions after the demonstration itself. SGIM-D's
    /// mimicry repeats the demonstrated action "with small perturbations";
    /// the paper leaves the count to the implementation.
    pub repetitions: u32,
    /// Standard deviation of each coordinate's perturbation (uniform, of
    /// that spread), as a fraction of the coordinate's range: 0.02 of
    /// [−π, π] is 0.13 rad per joint, which moves the 15-DOF arm's hand by
    /// a few units.
    pub sigma: f64,
}

impl Default for MimicryParams {
    fn default() -> Self {
        Self { repetitions: 5, sigma: 0.02 }
    }
}

/// Where a scripted teacher demonstrates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TeacherTarget {
    /// A point drawn uniformly in the body's reachable set.
    #[default]
    Uniform,
    /// The test goal the last evaluation reached worst (uniform before the
    /// first evaluation).
    Worst,
    /// Always `social.teacher.point`.
    Point,
}

/// What a scripted teacher gives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TeacherGives {
    /// A demonstration: the posture that reaches its point.
    #[default]
    Demonstration,
    /// Only the point, as a social goal: the learner must find the way
    /// itself (the control condition of a demonstration).
    Goal,
    /// The point as a social goal that opens an island of exploration
    /// around itself ([`island`]; a seed under McSAGG-RIAC).
    Island,
}

/// A scripted teacher: a demonstration (or a goal) every `every` rounds,
/// for the arm bodies (the teacher is the arm's inverse kinematics).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TeacherParams {
    /// Rounds between two demonstrations (0: no scripted teacher).
    pub every: u64,
    pub at: TeacherTarget,
    pub gives: TeacherGives,
    /// The point of `at = "point"`, in the goal space.
    pub point: Option<[f64; 2]>,
    /// Lessons in all (0: no limit): `times = 1` gives one, at round `every`.
    pub times: u64,
}

/// `[social]`: demonstrations and the scripted teacher.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SocialConfig {
    pub mimicry: MimicryParams,
    pub teacher: TeacherParams,
    pub island: island::IslandParams,
}

impl SocialConfig {
    /// Checks every field; the error names the first bad one, below `social`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let m = &self.mimicry;
        if m.repetitions > 1000 {
            return Err(ConfigError::new("mimicry.repetitions", format!("{} must be at most 1000", m.repetitions)));
        }
        if !(0.0..=1.0).contains(&m.sigma) {
            return Err(ConfigError::new("mimicry.sigma", format!("{} must be a fraction of the range, in [0, 1]", m.sigma)));
        }
        self.island.validate().map_err(|e| e.within("island"))?;
        let t = &self.teacher;
        if t.every > crate::config::limits::STEPS {
            return Err(ConfigError::new("teacher.every", format!("{} is past the step limit", t.every)));
        }
        match (t.at, t.point) {
            (TeacherTarget::Point, None) => return Err(ConfigError::new("teacher.point", "at = \"point\" needs the point, as [x, y]")),
            (TeacherTarget::Point, Some(p)) if !p.iter().all(|v| v.is_finite()) => {
                return Err(ConfigError::new("teacher.point", format!("{p:?} must be finite")));
            }
            (TeacherTarget::Uniform | TeacherTarget::Worst, Some(_)) => return Err(ConfigError::new("teacher.point", "is only read with at = \"point\"")),
            _ => {}
        }
        Ok(())
    }
}

/// Who gave a demonstration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Demonstrator {
    /// A person, through the API or the dashboard (logged, replayed from the log).
    Person,
    /// The run's scripted teacher (from the config, replayed from it).
    Teacher,
}

/// `command` moved by a uniform perturbation of standard deviation
/// `sigma` × each coordinate's range, kept inside `space`.
pub fn perturbed(command: &[f64], space: &crate::space::Bounds, sigma: f64, rng: &mut crate::Rng) -> Vec<f64> {
    use rand::Rng as _;
    // A uniform variable on [−h, h] has standard deviation h/√3.
    let spread = sigma * 3f64.sqrt();
    command.iter().zip(space.intervals()).map(|(&c, &[lo, hi])| (c + spread * (hi - lo) * (2.0 * rng.random::<f64>() - 1.0)).clamp(lo, hi)).collect()
}

/// A demonstration and its mimicry: `command` done by `each` (which does a
/// command, learns from it and gives the outcome observed, None once the
/// budget is spent), then `params.repetitions` perturbed copies of it
/// within the learner's demonstration space; reports one
/// [`Event::Demonstration`] after them.
#[allow(clippy::too_many_arguments)]
pub fn mimic(
    learner: &mut dyn Learner,
    command: &[f64],
    params: &MimicryParams,
    by: Demonstrator,
    rng: &mut crate::Rng,
    events: &mut Vec<Event>,
    mut each: impl FnMut(&mut dyn Learner, &[f64], &mut crate::Rng, &mut Vec<Event>) -> Option<Vec<f64>>,
) {
    let before = learner.steps();
    let Some(reached) = each(learner, command, rng, events) else { return };
    let posture = learner.posture();
    let space = learner.demonstration_space();
    let mut mimicry = Vec::with_capacity(params.repetitions as usize);
    for _ in 0..params.repetitions {
        let c = perturbed(command, &space, params.sigma, rng);
        let Some(outcome) = each(learner, &c, rng, events) else { break };
        mimicry.push(outcome);
    }
    let step = learner.steps();
    events.push(Event::Demonstration { step, steps: step - before, by, command: command.to_vec(), reached, posture, mimicry });
}

/// The scripted teacher of a run (`[social.teacher]`): when a demonstration
/// is due and where. Its draws come from a random stream of its own, so
/// that it does not shift the learner's.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ScriptedTeacher {
    params: TeacherParams,
    rng: crate::Rng,
    /// The index of the test goal the last evaluation reached worst.
    worst: Option<usize>,
    /// Lessons given so far.
    given: u64,
}

impl ScriptedTeacher {
    pub fn new(params: TeacherParams, seed: u64) -> Self {
        use rand::SeedableRng as _;
        // Any fixed change of the seed gives a stream apart from the learner's.
        Self { params, rng: crate::Rng::seed_from_u64(seed ^ 0x7e ^ (0x5eed << 32)), worst: None, given: 0 }
    }

    /// Whether round `round` (1-based) is one for a demonstration.
    pub fn due(&self, round: u64) -> bool {
        let p = &self.params;
        p.every > 0 && round.is_multiple_of(p.every) && (p.times == 0 || self.given < p.times)
    }

    /// Takes note of an evaluation, for [`TeacherTarget::Worst`].
    pub fn observe(&mut self, evaluation: &crate::evaluation::Evaluation) {
        self.worst = evaluation.errors.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).map(|(i, _)| i);
    }

    pub fn gives(&self) -> TeacherGives {
        self.params.gives
    }

    /// The next point to teach for `arm` and the posture that reaches it:
    /// the fixed point (None when no posture reaches it), the worst test
    /// goal, or (before any evaluation, or when no posture reaches it) a
    /// point drawn uniformly in the reachable half disc. A lesson counts
    /// against `times` even when there is none to give.
    pub fn lesson(&mut self, arm: &crate::body::PlanarArm, test_goals: &[Vec<f64>]) -> Option<([f64; 2], Vec<f64>)> {
        use rand::Rng as _;
        self.given += 1;
        if let (TeacherTarget::Point, Some(p)) = (self.params.at, self.params.point) {
            return teacher::arm_posture(arm, p).map(|posture| (p, posture));
        }
        if self.params.at == TeacherTarget::Worst
            && let Some(g) = self.worst.and_then(|i| test_goals.get(i))
            && let Some(p) = teacher::arm_posture(arm, [g[0], g[1]])
        {
            return Some(([g[0], g[1]], p));
        }
        let reach = arm.total_length();
        (0..100).find_map(|_| {
            let (r, a) = (reach * self.rng.random::<f64>().sqrt(), (self.rng.random::<f64>() - 0.5) * std::f64::consts::PI);
            let point = [r * a.cos(), r * a.sin()];
            teacher::arm_posture(arm, point).map(|p| (point, p))
        })
    }
}
