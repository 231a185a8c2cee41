//! What a run reports. The command line writes these to files and the server
//! streams them; neither recomputes anything from the learner's state.

use serde::{Deserialize, Serialize};

use crate::developmental_stages::{Frequencies, StageOnset};
use crate::evaluation::Evaluation;
use crate::goal_selection::Mode;
use crate::learner::Attempt;
use crate::maturation::{StageChange, StageKind};
use crate::region_tree::{RegionId, Split};
use crate::social::Demonstrator;

/// Which space a region tree partitions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TreeSpace {
    /// The goal space S' (SAGG-RIAC).
    Goal,
    /// The motor space (θ, Δθ) (ACTUATOR-RIAC).
    Motor,
    /// The sensorimotor space SM(t) (IAC).
    Sensorimotor,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum Event {
    /// A goal was chosen (self-generated, or given by a person).
    GoalChosen { step: u64, goal: Vec<f64>, mode: Mode, region: Option<RegionId> },
    /// A reaching attempt ended; `region` is the leaf it was recorded in and
    /// `interest` that region's interest (eq. 2) once the attempt's
    /// competence was added, so that its curve can be drawn from the events.
    AttemptFinished {
        step: u64,
        goal: Vec<f64>,
        start: Vec<f64>,
        reached: Vec<f64>,
        competence: f64,
        /// 1-based sub-goal index, absent for the goal itself.
        subgoal: Option<u32>,
        mode: Mode,
        region: Option<RegionId>,
        interest: Option<f64>,
    },
    /// An action chosen by IAC: the motor command, the sensory outcome, the
    /// error of the prediction made before it, and the leaf it was filed in.
    Action { step: u64, command: Vec<f64>, outcome: Vec<f64>, error: f64, mode: Mode, region: RegionId },
    /// A demonstration was done and mimicked: the command given, the outcome
    /// the learner observed, its posture then (for drawing), and the
    /// outcomes of its perturbed repetitions; `step` is the step after the
    /// last of them, `steps` the steps they all took.
    Demonstration { step: u64, steps: u64, by: Demonstrator, command: Vec<f64>, reached: Vec<f64>, posture: Vec<[f64; 2]>, mimicry: Vec<Vec<f64>> },
    /// The Playground's behaviour (Fig. 2) over the windows ending at its
    /// step, every 100 actions.
    Behaviour(Frequencies),
    /// A developmental stage of Table 1 began (detected at `step`).
    DevelopmentalStage(StageOnset),
    /// A leaf split in two.
    RegionSplit { step: u64, space: TreeSpace, parent: RegionId, dim: usize, cut: f64, children: [RegionId; 2] },
    /// An evaluation: a point of the test-error curve, with each test goal's outcome.
    Evaluation(Evaluation),
    /// The maturational clock after a reaching attempt (McSAGG-RIAC), with
    /// each constraint's value; a constraint that is off is absent.
    Maturation {
        step: u64,
        psi: f64,
        /// f⁻¹: time steps between control impulses (eq. 5).
        #[serde(skip_serializing_if = "Option::is_none")]
        period: Option<f64>,
        /// ε_D (eq. 6).
        #[serde(skip_serializing_if = "Option::is_none")]
        tolerance: Option<f64>,
        /// R_goal of the first seed's sphere (eq. 8).
        #[serde(skip_serializing_if = "Option::is_none")]
        radius: Option<f64>,
        /// r_i per joint (eq. 7).
        #[serde(skip_serializing_if = "Option::is_none")]
        ranges: Option<Vec<f64>>,
        /// σ of the control-space window (§3.1.5).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        sigma: Option<f64>,
    },
    /// A maturational stage began at step `from` (estimated; detected at `step`).
    Stage { step: u64, from: u64, index: u32, kind: StageKind, psi: f64 },
    /// A goal-space seed was planted: a new sphere of goals grows from `point`.
    SeedAdded { step: u64, point: Vec<f64>, radius: f64, social: bool },
    /// A social goal opened an island of exploration around `center`
    /// ([`crate::social::island`]): `share` is the share of the goals its
    /// raised interest (SAGG-RIAC) or its turn (SAGG-Random) gives it now,
    /// halved every half life.
    IslandOpened { step: u64, island: u32, center: Vec<f64>, radius: f64, share: f64 },
    /// A person closed island `island`.
    IslandRemoved { step: u64, island: u32 },
}

impl Event {
    /// The event of attempt `a`, filed in `region` (with its interest then) if any.
    pub fn attempt(a: Attempt, mode: Mode, region: Option<(RegionId, f64)>) -> Self {
        let (region, interest) = region.unzip();
        Event::AttemptFinished {
            step: a.step,
            goal: a.goal,
            start: a.start,
            reached: a.reached,
            competence: a.competence,
            subgoal: a.subgoal,
            mode,
            region,
            interest,
        }
    }

    pub fn split(space: TreeSpace, parent: RegionId, s: Split) -> Self {
        Event::RegionSplit { step: s.step, space, parent, dim: s.dim, cut: s.cut, children: s.children }
    }

    pub fn island_opened(i: &crate::social::island::Island) -> Self {
        Event::IslandOpened { step: i.opened_at, island: i.id, center: i.center.clone(), radius: i.radius, share: i.share }
    }

    pub fn stage(step: u64, s: StageChange) -> Self {
        Event::Stage { step, from: s.from, index: s.index, kind: s.kind, psi: s.psi }
    }

    /// The step the event happened at.
    pub fn step(&self) -> u64 {
        match self {
            Event::GoalChosen { step, .. }
            | Event::AttemptFinished { step, .. }
            | Event::RegionSplit { step, .. }
            | Event::Maturation { step, .. }
            | Event::Stage { step, .. }
            | Event::SeedAdded { step, .. }
            | Event::IslandOpened { step, .. }
            | Event::IslandRemoved { step, .. }
            | Event::Action { step, .. }
            | Event::Demonstration { step, .. } => *step,
            Event::Evaluation(e) => e.step,
            Event::Behaviour(f) => f.step,
            Event::DevelopmentalStage(s) => s.step,
        }
    }
}
