//! What a run reports. The command line writes these to files and the server
//! streams them; neither recomputes anything from the learner's state.

use serde::Serialize;

use crate::evaluation::EvaluationPoint;
use crate::goal_selection::Mode;
use crate::learner::Attempt;
use crate::region_tree::{RegionId, Split};

/// Which space a region tree partitions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TreeSpace {
    /// The goal space S' (SAGG-RIAC).
    Goal,
    /// The motor space (θ, Δθ) (ACTUATOR-RIAC).
    Motor,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "kebab-case")]
pub enum Event {
    /// A goal was chosen (self-generated, or given by a person).
    GoalChosen { step: u64, goal: Vec<f64>, mode: Mode, region: Option<RegionId> },
    /// A reaching attempt ended; `region` is the leaf it was recorded in.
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
    },
    /// A leaf split in two.
    RegionSplit { step: u64, space: TreeSpace, parent: RegionId, dim: usize, cut: f64, children: [RegionId; 2] },
    /// A point of the test-error curve.
    Evaluation(EvaluationPoint),
}

impl Event {
    pub fn attempt(a: Attempt, mode: Mode, region: Option<RegionId>) -> Self {
        Event::AttemptFinished {
            step: a.step,
            goal: a.goal,
            start: a.start,
            reached: a.reached,
            competence: a.competence,
            subgoal: a.subgoal,
            mode,
            region,
        }
    }

    pub fn split(space: TreeSpace, parent: RegionId, s: Split) -> Self {
        Event::RegionSplit { step: s.step, space, parent, dim: s.dim, cut: s.cut, children: s.children }
    }

    /// The step the event happened at.
    pub fn step(&self) -> u64 {
        match self {
            Event::GoalChosen { step, .. } | Event::AttemptFinished { step, .. } | Event::RegionSplit { step, .. } => *step,
            Event::Evaluation(e) => e.step,
        }
    }
}
