//! Exploration strategies (§2.4.3): what to try next.
//!
//! Goal-space strategies choose goals in S' and let the learner's lower level
//! reach them; motor-space strategies choose motor commands directly. All
//! implement [`Strategy`], so a new one plugs in by implementing it and adding
//! a [`StrategyKind`].

mod actuator_random;
mod actuator_riac;
pub mod iac;
mod mcsagg_riac;
mod sagg_random;
mod sagg_riac;

pub use actuator_random::ActuatorRandom;
pub use actuator_riac::ActuatorRiac;
pub use iac::{Iac, IacParams};
pub use mcsagg_riac::McSaggRiac;
pub use sagg_random::SaggRandom;
pub use sagg_riac::SaggRiac;

use serde::{Deserialize, Serialize};

use crate::Rng;
use crate::config::Config;
use crate::event::Event;
use crate::goal_selection::{Mode, ModeProbabilities};
use crate::learner::{Attempt, Learner};
use crate::maturation::Maturation;
use crate::region_tree::{RegionParams, RegionTree};
use crate::social::island::Islands;
use crate::social::{Demonstrator, MimicryParams};

/// The strategies a preset can name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StrategyKind {
    SaggRiac,
    SaggRandom,
    ActuatorRandom,
    ActuatorRiac,
    /// SAGG-RIAC with the maturational clock and the constraints of `[maturation]`.
    McsaggRiac,
    /// Intelligent Adaptive Curiosity (§1.2): knowledge-based, in the
    /// sensorimotor space, with the parameters of `[iac]`.
    Iac,
}

impl StrategyKind {
    pub const ALL: [StrategyKind; 6] = [
        StrategyKind::SaggRiac,
        StrategyKind::SaggRandom,
        StrategyKind::ActuatorRandom,
        StrategyKind::ActuatorRiac,
        StrategyKind::McsaggRiac,
        StrategyKind::Iac,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            StrategyKind::SaggRiac => "sagg-riac",
            StrategyKind::SaggRandom => "sagg-random",
            StrategyKind::ActuatorRandom => "actuator-random",
            StrategyKind::ActuatorRiac => "actuator-riac",
            StrategyKind::McsaggRiac => "mcsagg-riac",
            StrategyKind::Iac => "iac",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == s)
    }

    /// Whether the strategy explores the goal space (and so can take social goals
    /// into its own bookkeeping).
    pub fn is_goal_babbling(self) -> bool {
        matches!(self, StrategyKind::SaggRiac | StrategyKind::SaggRandom | StrategyKind::McsaggRiac)
    }
}

/// A change of a live parameter the strategy does not have.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{strategy} has no {parameter}")]
pub struct Unsupported {
    pub strategy: &'static str,
    pub parameter: &'static str,
}

pub trait Strategy: Send {
    fn kind(&self) -> StrategyKind;

    /// One unit of exploration: a goal with its sub-goals, or one motor command.
    fn explore(&mut self, learner: &mut dyn Learner, rng: &mut Rng, events: &mut Vec<Event>);

    /// Attempts a goal given from outside (social guidance) right now.
    fn pursue(&mut self, learner: &mut dyn Learner, goal: &[f64], rng: &mut Rng, events: &mut Vec<Event>) {
        attempt_goal(learner, goal, Mode::Social, None, rng, events, &mut Vec::new(), |_, _| None);
    }

    /// The region tree, for strategies that keep one.
    fn regions(&self) -> Option<&RegionTree> {
        None
    }

    /// The maturational clock and its constraints, for McSAGG-RIAC.
    fn maturation(&self) -> Option<&Maturation> {
        None
    }

    /// The goal-selection probabilities, for strategies that have them.
    fn modes(&self) -> Option<ModeProbabilities> {
        None
    }

    fn set_modes(&mut self, _modes: ModeProbabilities) -> Result<(), Unsupported> {
        Err(Unsupported { strategy: self.kind().as_str(), parameter: "p1/p2/p3" })
    }

    fn set_region_params(&mut self, _params: RegionParams) -> Result<(), Unsupported> {
        Err(Unsupported { strategy: self.kind().as_str(), parameter: "region tree (g_max, zeta)" })
    }

    /// Does a demonstrated `command` and mimics it (see [`crate::social`]).
    /// Goal-babbling strategies leave it to the learner: what it observes
    /// goes to its memory, not to the region tree.
    fn demonstrate(&mut self, learner: &mut dyn Learner, command: &[f64], mimicry: &MimicryParams, by: Demonstrator, rng: &mut Rng, events: &mut Vec<Event>) {
        crate::social::mimic(learner, command, mimicry, by, rng, events, |l, c, rng, _| l.imitate(c, rng));
    }

    /// Opens an island of exploration around `center` (a social goal about
    /// to be pursued), reporting an [`Event::IslandOpened`]; see
    /// [`crate::social::island`].
    fn open_island(&mut self, _center: &[f64], _step: u64, _events: &mut Vec<Event>) -> Result<(), Unsupported> {
        Err(Unsupported { strategy: self.kind().as_str(), parameter: "islands" })
    }

    /// Closes island `id`; false if it has none of that id.
    fn remove_island(&mut self, _id: u32) -> Result<bool, Unsupported> {
        Err(Unsupported { strategy: self.kind().as_str(), parameter: "islands" })
    }

    /// The islands opened so far, for strategies that open them.
    fn islands(&self) -> Option<&Islands> {
        None
    }

    /// IAC's regions of the sensorimotor space and their learning progress.
    fn iac(&self) -> Option<&Iac> {
        None
    }

    fn set_iac_params(&mut self, _params: IacParams) -> Result<(), Unsupported> {
        Err(Unsupported { strategy: self.kind().as_str(), parameter: "IAC's parameters (epsilon, c1, ...)" })
    }
}

/// The flow every goal-space strategy shares: report the goal, let the learner
/// reach it, report each attempt; `record` files an attempt (in a region tree,
/// say), reports any split it caused and returns the region it went to with
/// that region's interest after it.
#[allow(clippy::too_many_arguments)]
pub(crate) fn attempt_goal(
    learner: &mut dyn Learner,
    goal: &[f64],
    mode: Mode,
    region: Option<usize>,
    rng: &mut Rng,
    events: &mut Vec<Event>,
    attempts: &mut Vec<Attempt>,
    mut record: impl FnMut(&Attempt, &mut Vec<Event>) -> Option<(usize, f64)>,
) {
    events.push(Event::GoalChosen { step: learner.steps(), goal: goal.to_vec(), mode, region });
    attempts.clear();
    learner.reach(goal, rng, attempts);
    for a in attempts.drain(..) {
        let region = record(&a, events);
        events.push(Event::attempt(a, mode, region));
    }
}

/// Builds the strategy `config` names, sized for `learner` (which must be
/// fresh: McSAGG-RIAC takes its current outcome as the rest position's).
pub fn build(config: &Config, learner: &dyn Learner) -> Box<dyn Strategy> {
    match AnyStrategy::new(config, learner) {
        AnyStrategy::SaggRiac(s) => s,
        AnyStrategy::SaggRandom(s) => s,
        AnyStrategy::ActuatorRandom(s) => s,
        AnyStrategy::ActuatorRiac(s) => s,
        AnyStrategy::McsaggRiac(s) => s,
        AnyStrategy::Iac(s) => s,
    }
}

/// Any of the strategies as one type, which a run holds so that its state
/// can be saved (see [`crate::run::Run::snapshot`]).
#[derive(Serialize, Deserialize)]
pub enum AnyStrategy {
    SaggRiac(Box<SaggRiac>),
    SaggRandom(Box<SaggRandom>),
    ActuatorRandom(Box<ActuatorRandom>),
    ActuatorRiac(Box<ActuatorRiac>),
    McsaggRiac(Box<McSaggRiac>),
    Iac(Box<Iac>),
}

impl AnyStrategy {
    /// See [`build`].
    pub fn new(config: &Config, learner: &dyn Learner) -> Self {
        let (modes, regions) = (config.modes, config.regions);
        match config.strategy {
            StrategyKind::SaggRiac => Self::SaggRiac(Box::new(SaggRiac::new(learner.goal_space().clone(), modes, regions, config.social.island))),
            StrategyKind::SaggRandom => Self::SaggRandom(Box::new(SaggRandom::new(learner.goal_space().clone(), config.social.island))),
            StrategyKind::ActuatorRandom => Self::ActuatorRandom(Box::new(ActuatorRandom::new(learner.motor_space().clone()))),
            StrategyKind::ActuatorRiac => Self::ActuatorRiac(Box::new(ActuatorRiac::new(learner.motor_space().clone(), modes, regions))),
            StrategyKind::McsaggRiac => Self::McsaggRiac(Box::new(McSaggRiac::new(
                learner.goal_space().clone(),
                modes,
                regions,
                config.maturation.clone(),
                config.arm.dofs,
                learner.outcome(),
                learner.budget(),
            ))),
            StrategyKind::Iac => Self::Iac(Box::new(Iac::new(learner.motor_space().bounds.clone(), learner.goal_space().dims(), config.iac))),
        }
    }

    pub fn get(&self) -> &dyn Strategy {
        match self {
            Self::SaggRiac(s) => s.as_ref(),
            Self::SaggRandom(s) => s.as_ref(),
            Self::ActuatorRandom(s) => s.as_ref(),
            Self::ActuatorRiac(s) => s.as_ref(),
            Self::McsaggRiac(s) => s.as_ref(),
            Self::Iac(s) => s.as_ref(),
        }
    }

    pub fn get_mut(&mut self) -> &mut dyn Strategy {
        match self {
            Self::SaggRiac(s) => s.as_mut(),
            Self::SaggRandom(s) => s.as_mut(),
            Self::ActuatorRandom(s) => s.as_mut(),
            Self::ActuatorRiac(s) => s.as_mut(),
            Self::McsaggRiac(s) => s.as_mut(),
            Self::Iac(s) => s.as_mut(),
        }
    }
}
