//! A run: a learner, a strategy and a random stream, seen as an iterator of
//! [`Event`]s. The command line and the server consume the same events.

use std::collections::VecDeque;

use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::Rng;
use crate::body::{PlanarArm, Playground, Quadruped};
use crate::config::{BodyKind, Config, ConfigError};
use crate::developmental_stages::Development;
use crate::event::Event;
use crate::goal_selection::ModeProbabilities;
use crate::learner::arm::ArmLearner;
use crate::learner::episodic_arm::EpisodicArmLearner;
use crate::learner::synergy::{EpisodicBody, SynergyLearner};
use crate::learner::{AnyLearner, Learner};
use crate::region_tree::RegionParams;
use crate::social::{Demonstrator, ScriptedTeacher, TeacherGives};
use crate::space::Bounds;
use crate::strategy::{AnyStrategy, Strategy, StrategyKind, Unsupported};

/// A goal from outside the learner that cannot be attempted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GoalError {
    #[error("goal has {got} coordinates, the goal space has {want}")]
    Dims { got: usize, want: usize },
    #[error("goal coordinate {index} is {value}, not a finite number")]
    NotFinite { index: usize, value: f64 },
    #[error("goal {goal:?} lies outside the goal space {space:?}")]
    Outside { goal: Vec<f64>, space: Vec<[f64; 2]> },
}

/// A demonstration the run cannot take.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DemonstrationError {
    /// The command is not a point of the body's command space (the goal
    /// error's words, for a command).
    #[error("{}", .0.to_string().replace("goal space", "command space").replace("goal", "command"))]
    Command(GoalError),
}

/// Whether `goal` can be given to a learner whose goal space is `space`: the
/// right number of finite coordinates, inside the space.
pub fn check_goal(space: &Bounds, goal: &[f64]) -> Result<(), GoalError> {
    if goal.len() != space.dims() {
        return Err(GoalError::Dims { got: goal.len(), want: space.dims() });
    }
    if let Some((index, &value)) = goal.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(GoalError::NotFinite { index, value });
    }
    if !space.contains(goal) {
        return Err(GoalError::Outside { goal: goal.to_vec(), space: space.intervals().to_vec() });
    }
    Ok(())
}

pub struct Run {
    config: Config,
    test_goals: Vec<Vec<f64>>,
    learner: AnyLearner,
    strategy: AnyStrategy,
    rng: Rng,
    pending: VecDeque<Event>,
    social: VecDeque<SocialGoal>,
    /// Islands a person closed, closed at the next round.
    closing: VecDeque<u32>,
    /// Commands demonstrated by a person, done next, ahead of social goals.
    demonstrations: VecDeque<Vec<f64>>,
    /// The scripted teacher, when the config has one.
    teacher: Option<ScriptedTeacher>,
    scratch: Vec<Event>,
    evals: Vec<crate::evaluation::Evaluation>,
    /// The Playground's behaviour curves and stage detector, fed every action.
    development: Option<Development>,
    rounds: u64,
    finished: bool,
}

impl Run {
    /// Validates `config` and builds the run; `test_goals` are the evaluation
    /// set, points of the body's goal space.
    pub fn new(config: Config, test_goals: Vec<Vec<f64>>) -> Result<Self, ConfigError> {
        config.validate()?;
        let space = config.goal_space();
        if let Some((i, g)) = test_goals.iter().enumerate().find(|(_, g)| g.len() != space.dims() || g.iter().any(|v| !v.is_finite())) {
            let message = format!("test goal {i} is {g:?}: the goal space needs {} finite coordinates", space.dims());
            return Err(ConfigError { field: "evaluation.test_goals".into(), message });
        }
        let planar = || test_goals.iter().map(|g| [g[0], g[1]]).collect::<Vec<_>>();
        let learner = match config.body {
            BodyKind::Arm => AnyLearner::Arm(Box::new(ArmLearner::new(
                &config.arm,
                config.reaching.clone(),
                config.competence,
                &config.memory,
                config.steps,
                planar(),
                &config.evaluation,
            ))),
            BodyKind::EpisodicArm => AnyLearner::EpisodicArm(Box::new(EpisodicArmLearner::new(
                &config.arm,
                config.episodic.clone(),
                config.competence,
                config.memory.index,
                config.steps,
                planar(),
                &config.evaluation,
            ))),
            BodyKind::Quadruped => AnyLearner::Quadruped(synergy(Quadruped::new(config.quadruped.clone()), &config, &test_goals)),
            BodyKind::Playground => AnyLearner::Playground(synergy(Playground::new(config.playground.clone()), &config, &test_goals)),
        };
        let strategy = AnyStrategy::new(&config, learner.get());
        let rng = Rng::seed_from_u64(config.seed);
        let development = (config.body == BodyKind::Playground).then(|| Development::for_body(&Playground::new(config.playground.clone())));
        let teacher = (config.social.teacher.every > 0).then(|| ScriptedTeacher::new(config.social.teacher, config.seed));
        Ok(Self {
            config,
            test_goals,
            learner,
            strategy,
            rng,
            pending: VecDeque::new(),
            social: VecDeque::new(),
            closing: VecDeque::new(),
            demonstrations: VecDeque::new(),
            teacher,
            scratch: Vec::new(),
            evals: Vec::new(),
            development,
            rounds: 0,
            finished: false,
        })
    }

    pub fn config(&self) -> &Config {
        &self.config
    }

    pub fn learner(&self) -> &dyn Learner {
        self.learner.get()
    }

    pub fn strategy(&self) -> &dyn Strategy {
        self.strategy.get()
    }

    /// The Playground's behaviour measures and stages so far (other bodies: None).
    pub fn development(&self) -> Option<&Development> {
        self.development.as_ref()
    }

    pub fn steps(&self) -> u64 {
        self.learner().steps()
    }

    /// Rounds of exploration started so far: one goal (with its sub-goals) or one
    /// motor command each. Changes made between two rounds (a social goal, new
    /// p1/p2/p3) take effect at the next one, so `rounds()` is the clock an
    /// intervention log replays against.
    pub fn rounds(&self) -> u64 {
        self.rounds
    }

    pub fn is_finished(&self) -> bool {
        self.finished
    }

    /// Whether [`Self::extend`] would take `steps`.
    pub fn check_extend(&self, steps: u64) -> Result<(), ExtendError> {
        check_extend(self.config.steps, steps)
    }

    /// Raises the budget by `steps`: a run goes on past the end it had, a
    /// finished one included (it learns again from its next round). The
    /// evaluation due at the old end, if it fell due, stays; the last one
    /// moves to the new end. The round cut short by the old end stays cut:
    /// a continued run is not the run that had the larger budget from the
    /// start, and its config says so (`steps` is the new budget, the
    /// intervention log says when it grew).
    pub fn extend(&mut self, steps: u64) -> Result<(), ExtendError> {
        self.check_extend(steps)?;
        self.config.steps += steps;
        self.learner.get_mut().extend(steps);
        self.finished = false;
        Ok(())
    }

    /// Queues a social-guidance goal: it is attempted next, ahead of the
    /// strategy's own goals (§4, §7 of SPEC).
    pub fn inject_goal(&mut self, goal: Vec<f64>) -> Result<(), GoalError> {
        check_goal(self.learner().goal_space(), &goal)?;
        self.social.push_back(SocialGoal { goal, island: false });
        Ok(())
    }

    /// Queues a social goal that also opens an island of exploration around
    /// itself when it is pursued (see [`crate::social::island`]). Under
    /// McSAGG-RIAC every social goal plants a seed, its island, so this is
    /// [`Self::inject_goal`] there.
    pub fn inject_island(&mut self, goal: Vec<f64>) -> Result<(), IslandError> {
        self.check_island(&goal)?;
        let island = self.config.strategy != StrategyKind::McsaggRiac;
        self.social.push_back(SocialGoal { goal, island });
        Ok(())
    }

    /// Closes island `id` at the next round (its goals stop there), with an
    /// [`Event::IslandRemoved`].
    pub fn remove_island(&mut self, id: u32) -> Result<(), IslandError> {
        self.check_remove_island(id)?;
        self.closing.push_back(id);
        Ok(())
    }

    /// Whether [`Self::remove_island`] would take `id` now.
    pub fn check_remove_island(&self, id: u32) -> Result<(), IslandError> {
        let strategy = self.strategy.get();
        let islands = strategy.islands().ok_or(IslandError::Unsupported(strategy.kind().as_str()))?;
        if islands.get(id).is_none() || self.closing.contains(&id) {
            return Err(IslandError::Unknown(id));
        }
        Ok(())
    }

    /// Whether [`Self::inject_island`] would take `goal` now.
    pub fn check_island(&self, goal: &[f64]) -> Result<(), IslandError> {
        self.check_islands(1)?;
        check_goal(self.learner().goal_space(), goal).map_err(IslandError::Goal)
    }

    /// Whether `count` more islands may be opened: the strategy opens them,
    /// and with those open and queued there would be at most
    /// [`MAX_ISLANDS`] (McSAGG-RIAC's seeds are not counted).
    pub fn check_islands(&self, count: usize) -> Result<(), IslandError> {
        let strategy = self.strategy.get();
        let Some(islands) = strategy.islands() else {
            return if strategy.kind() == StrategyKind::McsaggRiac { Ok(()) } else { Err(IslandError::Unsupported(strategy.kind().as_str())) };
        };
        let open = islands.list().len() + self.social.iter().filter(|g| g.island).count();
        if open + count > MAX_ISLANDS {
            return Err(IslandError::TooMany { open, asked: count });
        }
        Ok(())
    }

    /// Queues a demonstration by a person: a whole command of the body (a
    /// point of [`Learner::demonstration_space`]: a posture of the arm, a
    /// synergy, a playground action), done next, before any queued social
    /// goal, and mimicked (see [`crate::social`]).
    pub fn demonstrate(&mut self, command: Vec<f64>) -> Result<(), DemonstrationError> {
        check_goal(&self.learner().demonstration_space(), &command).map_err(DemonstrationError::Command)?;
        self.demonstrations.push_back(command);
        Ok(())
    }

    /// Changes p1/p2/p3 from now on.
    pub fn set_modes(&mut self, modes: ModeProbabilities) -> Result<(), Unsupported> {
        self.strategy.get_mut().set_modes(modes)?;
        self.config.modes = modes;
        Ok(())
    }

    /// Changes IAC's parameters (ε, C1, ...) from now on; the caller checks
    /// them first ([`IacParams::validate`](crate::strategy::IacParams::validate)).
    pub fn set_iac_params(&mut self, params: crate::strategy::IacParams) -> Result<(), Unsupported> {
        self.strategy.get_mut().set_iac_params(params)?;
        self.config.iac = params;
        Ok(())
    }

    /// Changes g_max and ζ from now on.
    pub fn set_region_params(&mut self, params: RegionParams) -> Result<(), Unsupported> {
        self.strategy.get_mut().set_region_params(params)?;
        self.config.regions = params;
        Ok(())
    }

    /// Runs the next round and appends its events to `out` (a round may have
    /// none: a motor command of ACTUATOR-Random), with the evaluations that
    /// fell due during it, computed; false, with nothing appended, once the
    /// run is over. Callers that change the run between rounds (a replay)
    /// use this rather than the iterator, so that each change lands exactly
    /// between two rounds; those that must stay responsive while an
    /// evaluation is computed use [`Self::work`].
    pub fn round(&mut self, out: &mut Vec<Event>) -> bool {
        if self.pending.is_empty() && !self.advance() {
            return false;
        }
        out.extend(self.pending.drain(..));
        true
    }

    /// The next short piece of the run, its events appended to `out`: the
    /// next part of an evaluation under way if there is one (an arm's
    /// evaluation takes seconds late in a long run, and is computed a few
    /// hundred planning steps per chain of test goals and call), else one
    /// round. An evaluation that falls due
    /// during a round is computed by the calls that follow it, before the
    /// next round, and the call that completes it appends its
    /// [`Event::Evaluation`]: the events and their order are those of
    /// [`Self::round`], whatever the caller does between calls. Changes made
    /// between calls (a social goal, new p1/p2/p3) take effect at the next
    /// round; an evaluation under way measures the model of the step it fell
    /// due at, which they do not change.
    pub fn work(&mut self, out: &mut Vec<Event>) -> Work {
        out.extend(self.pending.drain(..));
        if let Some((_, total)) = self.learner().evaluating() {
            self.learner.get_mut().evaluate_some();
            self.flush_evaluations();
            let done = if self.pending.is_empty() { self.learner().evaluating().map_or(total, |p| p.0) } else { total };
            out.extend(self.pending.drain(..));
            return Work::Evaluating { done, total };
        }
        if self.finished {
            return Work::Finished;
        }
        if self.learner().exhausted() {
            self.finished = true;
            self.flush_evaluations();
            out.extend(self.pending.drain(..));
            return Work::Finished;
        }
        self.learn();
        out.extend(self.pending.drain(..));
        Work::Round
    }

    /// The evaluation under way, between two calls of [`Self::work`]: test
    /// goals reached so far, and in all.
    pub fn evaluating(&self) -> Option<(usize, usize)> {
        self.learner().evaluating()
    }

    /// Runs the next round with the evaluations it makes due (and any that
    /// [`Self::work`] left under way) and queues their events. Returns false
    /// once the budget is spent and nothing is left to report.
    fn advance(&mut self) -> bool {
        if self.evaluating().is_some() {
            self.complete_evaluations();
        }
        if self.finished {
            return !self.pending.is_empty();
        }
        if self.learner().exhausted() {
            self.finished = true;
            return !self.pending.is_empty();
        }
        self.learn();
        self.complete_evaluations();
        true
    }

    /// One unit of exploration (a goal, or a motor command); its events and
    /// the evaluations completed during it are queued.
    fn learn(&mut self) {
        self.scratch.clear();
        self.rounds += 1;
        while let Some(id) = self.closing.pop_front() {
            if self.strategy.get_mut().remove_island(id) == Ok(true) {
                self.scratch.push(Event::IslandRemoved { step: self.learner().steps(), island: id });
            }
        }
        // The teacher's lesson first: it needs the learner unborrowed.
        let (mut taught, mut told) = (None, None);
        if let Some(t) = &mut self.teacher
            && self.demonstrations.is_empty()
            && t.due(self.rounds)
            && let Some((point, posture)) = t.lesson(&PlanarArm::new(&self.config.arm), &self.test_goals)
        {
            match t.gives() {
                TeacherGives::Demonstration => taught = Some(posture),
                TeacherGives::Goal => told = Some(SocialGoal { goal: point.to_vec(), island: false }),
                // The config checked that the strategy opens islands.
                TeacherGives::Island => told = Some(SocialGoal { goal: point.to_vec(), island: self.config.strategy != StrategyKind::McsaggRiac }),
            }
        }
        let (learner, strategy) = (self.learner.get_mut(), self.strategy.get_mut());
        let mimicry = &self.config.social.mimicry;
        if let Some(command) = self.demonstrations.pop_front() {
            strategy.demonstrate(learner, &command, mimicry, Demonstrator::Person, &mut self.rng, &mut self.scratch);
        } else if let Some(command) = taught {
            strategy.demonstrate(learner, &command, mimicry, Demonstrator::Teacher, &mut self.rng, &mut self.scratch);
        } else if let Some(SocialGoal { goal, island }) = told.or_else(|| self.social.pop_front()) {
            if island {
                // Checked when queued: the strategy opens islands.
                let _ = strategy.open_island(&goal, learner.steps(), &mut self.scratch);
            }
            strategy.pursue(learner, &goal, &mut self.rng, &mut self.scratch);
        } else {
            strategy.explore(learner, &mut self.rng, &mut self.scratch);
        }
        if let Some(d) = &mut self.development {
            d.observe(&mut self.scratch);
        }
        self.pending.extend(self.scratch.drain(..));
        self.flush_evaluations();
    }

    /// Computes the evaluations under way to the end, and queues them.
    fn complete_evaluations(&mut self) {
        while self.learner().evaluating().is_some() {
            self.learner.get_mut().evaluate_some();
        }
        self.flush_evaluations();
    }

    fn flush_evaluations(&mut self) {
        self.learner.get_mut().drain_evaluations(&mut self.evals);
        if let (Some(t), Some(last)) = (&mut self.teacher, self.evals.last()) {
            t.observe(last);
        }
        self.pending.extend(self.evals.drain(..).map(Event::Evaluation));
    }

    /// The run's whole state between two rounds, as compact bytes: the
    /// config (as TOML), the test goals, the learner with its memory, the
    /// strategy, the random stream, the queued social goals and the round
    /// count. [`Self::restore`] gives back a run that goes on exactly as
    /// this one would.
    ///
    /// An evaluation under way is part of the state: a snapshot taken between
    /// two calls of [`Self::work`] goes on with it.
    ///
    /// # Panics
    /// When events of the round in progress are still to be yielded (an
    /// iterator stopped in the middle of a round): take snapshots between
    /// calls of [`Self::round`] or [`Self::work`].
    pub fn snapshot(&self) -> Vec<u8> {
        assert!(self.pending.is_empty(), "a snapshot is taken between two rounds, with every event yielded");
        // The seed apart: TOML integers stop at i64::MAX.
        let mut config = self.config.clone();
        config.seed = 0;
        let saved = SavedRef {
            config: toml::to_string(&config).expect("a validated config is TOML"),
            seed: self.config.seed,
            test_goals: &self.test_goals,
            learner: &self.learner,
            strategy: &self.strategy,
            rng: &self.rng,
            social: &self.social,
            closing: &self.closing,
            demonstrations: &self.demonstrations,
            teacher: &self.teacher,
            development: &self.development,
            rounds: self.rounds,
            finished: self.finished,
        };
        let mut bytes = Vec::from(SNAPSHOT_MAGIC);
        bytes.extend_from_slice(&SNAPSHOT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&[0; 16]); // payload length and checksum, below
        let header = bytes.len();
        let mut bytes = postcard::to_extend(&saved, bytes).expect("postcard writes any run");
        let payload = (bytes.len() - header) as u64;
        let sum = checksum(&bytes[header..]);
        bytes[header - 16..header - 8].copy_from_slice(&payload.to_le_bytes());
        bytes[header - 8..header].copy_from_slice(&sum.to_le_bytes());
        bytes
    }

    /// The run that [`Self::snapshot`] saved. `test_goals` are those given to
    /// [`Self::new`]: they must be the snapshot's, value for value (they are
    /// the yardstick of the evaluations still to come).
    pub fn restore(bytes: &[u8], test_goals: Vec<Vec<f64>>) -> Result<Run, SnapshotError> {
        let header = SNAPSHOT_MAGIC.len() + 4 + 16;
        if !bytes.starts_with(SNAPSHOT_MAGIC) {
            return Err(SnapshotError::NotASnapshot);
        }
        if bytes.len() < header {
            return Err(SnapshotError::Corrupt("truncated header".into()));
        }
        let word = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"));
        let version = u32::from_le_bytes(bytes[SNAPSHOT_MAGIC.len()..SNAPSHOT_MAGIC.len() + 4].try_into().expect("4 bytes"));
        if version != SNAPSHOT_VERSION {
            return Err(SnapshotError::Version { found: version, supported: SNAPSHOT_VERSION });
        }
        let (length, sum) = (word(header - 16), word(header - 8));
        let payload = &bytes[header..];
        if payload.len() as u64 != length {
            return Err(SnapshotError::Corrupt(format!("{} bytes of data, the header says {length}", payload.len())));
        }
        if checksum(payload) != sum {
            return Err(SnapshotError::Corrupt("checksum mismatch".into()));
        }
        let saved: Saved = postcard::from_bytes(payload).map_err(|e| SnapshotError::Corrupt(e.to_string()))?;
        let mut config: Config = toml::from_str(&saved.config).map_err(|e| SnapshotError::Corrupt(format!("config: {e}")))?;
        config.seed = saved.seed;
        config.validate().map_err(SnapshotError::Config)?;
        let body = match saved.learner {
            AnyLearner::Arm(_) => BodyKind::Arm,
            AnyLearner::EpisodicArm(_) => BodyKind::EpisodicArm,
            AnyLearner::Quadruped(_) => BodyKind::Quadruped,
            AnyLearner::Playground(_) => BodyKind::Playground,
        };
        if body != config.body || saved.strategy.get().kind() != config.strategy {
            return Err(SnapshotError::Corrupt("the learner or strategy is not the config's".into()));
        }
        if test_goals != saved.test_goals {
            return Err(SnapshotError::TestGoals { given: test_goals.len(), saved: saved.test_goals.len() });
        }
        Ok(Self {
            config,
            test_goals,
            learner: saved.learner,
            strategy: saved.strategy,
            rng: saved.rng,
            pending: VecDeque::new(),
            social: saved.social,
            closing: saved.closing,
            demonstrations: saved.demonstrations,
            teacher: saved.teacher,
            scratch: Vec::new(),
            evals: Vec::new(),
            development: saved.development,
            rounds: saved.rounds,
            finished: saved.finished,
        })
    }
}

/// The learner of a body driven one whole command per experimentation (§3.1.5).
fn synergy<B: EpisodicBody>(body: B, config: &Config, test_goals: &[Vec<f64>]) -> Box<SynergyLearner<B>> {
    Box::new(SynergyLearner::new(
        body,
        config.goal_space().clone(),
        config.synergy.clone(),
        config.competence,
        config.memory.index,
        config.steps,
        test_goals.to_vec(),
        &config.evaluation,
    ))
}

/// What one call of [`Run::work`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Work {
    /// One round of exploration.
    Round,
    /// A part of the evaluation under way: `done` of its `total` test goals
    /// are reached (all of them on the call that appended its event).
    Evaluating { done: usize, total: usize },
    /// The run is over.
    Finished,
}

/// What [`Run::snapshot`] bytes begin with, before the format's version.
const SNAPSHOT_MAGIC: &[u8] = b"BABBLESNAP";
/// Changes with anything that changes the bytes of a snapshot.
const SNAPSHOT_VERSION: u32 = 15;

/// Islands open (or queued to open) at once: each goal choice weighs every
/// one, and viewers are sent them all with each status.
pub const MAX_ISLANDS: usize = 64;

/// A queued social goal, and whether it opens an island.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct SocialGoal {
    goal: Vec<f64>,
    island: bool,
}

/// Why an island cannot be opened or closed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IslandError {
    #[error("{0} opens no islands: islands are for the goal-babbling strategies sagg-riac, sagg-random and mcsagg-riac (whose islands are its seeds)")]
    Unsupported(&'static str),
    #[error("no open island has id {0}")]
    Unknown(u32),
    #[error("{open} islands are open or queued, and {asked} more would pass the limit of {MAX_ISLANDS}: remove some first")]
    TooMany { open: usize, asked: usize },
    #[error(transparent)]
    Goal(GoalError),
}

/// Whether a budget of `budget` steps can grow by `steps`: by one at least,
/// and to the configs' limit at most.
pub fn check_extend(budget: u64, steps: u64) -> Result<(), ExtendError> {
    if steps == 0 {
        return Err(ExtendError::Zero);
    }
    match budget.checked_add(steps) {
        Some(total) if total <= crate::config::limits::STEPS => Ok(()),
        _ => Err(ExtendError::TooMany { steps, budget }),
    }
}

/// Why a run's budget cannot grow by so many steps.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ExtendError {
    #[error("steps must be at least 1")]
    Zero,
    #[error("{steps} more steps would take the budget of {budget} past {} steps", crate::config::limits::STEPS)]
    TooMany { steps: u64, budget: u64 },
}

/// Why bytes are not a run [`Run::restore`] can give back.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SnapshotError {
    #[error("not a babble run snapshot (it does not begin with BABBLESNAP)")]
    NotASnapshot,
    #[error("snapshot format version {found}; this build reads version {supported}")]
    Version { found: u32, supported: u32 },
    #[error("corrupt or truncated snapshot: {0}")]
    Corrupt(String),
    #[error("the test goals given ({given}) are not the snapshot's ({saved}), value for value")]
    TestGoals { given: usize, saved: usize },
    #[error("the snapshot's config is no longer valid: {0}")]
    Config(ConfigError),
}

/// The run's state as [`Run::snapshot`] writes it ...
#[derive(Serialize)]
struct SavedRef<'a> {
    config: String,
    seed: u64,
    test_goals: &'a [Vec<f64>],
    learner: &'a AnyLearner,
    strategy: &'a AnyStrategy,
    rng: &'a Rng,
    social: &'a VecDeque<SocialGoal>,
    closing: &'a VecDeque<u32>,
    demonstrations: &'a VecDeque<Vec<f64>>,
    teacher: &'a Option<ScriptedTeacher>,
    development: &'a Option<Development>,
    rounds: u64,
    finished: bool,
}

/// ... and as [`Run::restore`] reads it back: the same fields, in the same order.
#[derive(Deserialize)]
struct Saved {
    config: String,
    seed: u64,
    test_goals: Vec<Vec<f64>>,
    learner: AnyLearner,
    strategy: AnyStrategy,
    rng: Rng,
    social: VecDeque<SocialGoal>,
    closing: VecDeque<u32>,
    demonstrations: VecDeque<Vec<f64>>,
    teacher: Option<ScriptedTeacher>,
    development: Option<Development>,
    rounds: u64,
    finished: bool,
}

/// A 64-bit FNV-1a-style hash over little-endian words: not cryptographic,
/// it only tells a damaged snapshot from an intact one, fast.
fn checksum(bytes: &[u8]) -> u64 {
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ bytes.len() as u64;
    let mut words = bytes.chunks_exact(8);
    for w in &mut words {
        h = (h ^ u64::from_le_bytes(w.try_into().expect("8 bytes"))).wrapping_mul(PRIME);
        h ^= h >> 29;
    }
    for &b in words.remainder() {
        h = (h ^ u64::from(b)).wrapping_mul(PRIME);
    }
    h
}

impl Iterator for Run {
    type Item = Event;

    fn next(&mut self) -> Option<Event> {
        loop {
            if let Some(e) = self.pending.pop_front() {
                return Some(e);
            }
            if !self.advance() {
                return None;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::goal_selection::Mode;
    use crate::learner::arm::ReachingParams;
    use crate::memory::{IndexKind, SearchOrder};
    use crate::strategy::StrategyKind;

    fn config(strategy: &str, steps: u64, seed: u64) -> Config {
        Config::new(StrategyKind::parse(strategy).expect("a strategy"), steps).with_seed(seed).with_dofs(7).with_evaluation_every(1000)
    }

    /// SAGG-RIAC on the 15-DOF arm, 6 000 steps, evaluated every 2 000.
    fn arm15(seed: u64) -> Config {
        Config::new(StrategyKind::SaggRiac, 6000).with_seed(seed).with_dofs(15).with_evaluation_every(2000)
    }

    /// An exact, uncapped neighbour search.
    fn exact(r: &mut ReachingParams) {
        (r.approximation, r.max_leaves) = (0.0, 0);
    }

    fn goals() -> Vec<Vec<f64>> {
        vec![vec![30.0, 10.0], vec![20.0, -30.0], vec![45.0, 5.0], vec![10.0, 40.0]]
    }

    #[test]
    fn rounds_give_the_iterator_s_events() {
        let all: Vec<Event> = Run::new(config("sagg-riac", 3000, 1), goals()).unwrap().collect();
        let mut run = Run::new(config("sagg-riac", 3000, 1), goals()).unwrap();
        let mut by_round = Vec::new();
        let mut goals_chosen = 0;
        while run.round(&mut by_round) {
            goals_chosen = by_round.iter().filter(|e| matches!(e, Event::GoalChosen { .. })).count();
            assert_eq!(goals_chosen as u64, run.rounds(), "one goal per round");
        }
        assert!(goals_chosen > 3);
        assert_eq!(all, by_round);
        assert!(!run.round(&mut by_round), "a finished run stays finished");
    }

    /// A finished run, extended, learns on to its new end on every body,
    /// evaluates there (and keeps the evaluation its old end made), and a
    /// snapshot carries the new budget.
    #[test]
    fn an_extended_run_goes_on_to_its_new_end() {
        let bodies = [
            config("sagg-riac", 2500, 1),
            toml::from_str("strategy = \"sagg-riac\"\nsteps = 250\nseed = 3\nbody = \"episodic-arm\"\n[arm]\ndofs = 7\n[episodic]\nbootstrap = 100\n[evaluation]\nevery = 100\n").unwrap(),
            toml::from_str("strategy = \"iac\"\nsteps = 250\nseed = 3\nbody = \"playground\"\n[iac]\nc1 = 20\n[evaluation]\nevery = 100\n").unwrap(),
        ];
        for c in bodies {
            let (old, every) = (c.steps, c.evaluation.every);
            let test_goals = if c.body == BodyKind::Playground { vec![vec![0.0, 1.0, 0.0, 0.5], vec![0.0, 1.0 / 3.0, 1.0, 0.05]] } else { goals() };
            let mut run = Run::new(c, test_goals.clone()).unwrap();
            let mut events = Vec::new();
            while run.round(&mut events) {}
            assert!(run.is_finished() && run.steps() == old);
            assert_eq!(run.check_extend(0), Err(ExtendError::Zero));
            assert!(matches!(run.check_extend(u64::MAX), Err(ExtendError::TooMany { .. })));
            run.extend(1000).unwrap();
            assert!(!run.is_finished());
            assert_eq!(run.config().steps, old + 1000);
            let restored = Run::restore(&run.snapshot(), test_goals).unwrap();
            assert_eq!(restored.config().steps, old + 1000);
            while run.round(&mut events) {}
            assert_eq!(run.steps(), old + 1000, "{:?}", run.config().body);
            let evaluated: Vec<u64> = events.iter().filter_map(|e| if let Event::Evaluation(p) = e { Some(p.step) } else { None }).collect();
            let expected: Vec<u64> = (0..=old + 1000).filter(|s| s % every == 0 || *s == old || *s == old + 1000).collect();
            assert_eq!(evaluated, expected, "{:?}", run.config().body);
        }
    }

    /// `round` goes on while the run does, through rounds that report
    /// nothing (most motor commands of the ACTUATOR strategies).
    #[test]
    fn rounds_without_events_do_not_end_the_run() {
        for s in ["actuator-random", "actuator-riac"] {
            let mut iterated = Run::new(config(s, 3000, 1), goals()).unwrap();
            let all: Vec<Event> = iterated.by_ref().collect();
            let mut run = Run::new(config(s, 3000, 1), goals()).unwrap();
            let mut by_round = Vec::new();
            while run.round(&mut by_round) {}
            assert_eq!((run.steps(), run.rounds()), (3000, iterated.rounds()), "{s}");
            assert!(run.is_finished());
            assert_eq!(by_round, all, "{s}");
            assert!(!run.round(&mut by_round), "a finished run stays finished");
        }
    }

    #[test]
    fn same_seed_same_events_other_seed_other_events() {
        for s in ["sagg-riac", "sagg-random", "actuator-random", "actuator-riac"] {
            let a: Vec<Event> = Run::new(config(s, 3000, 1), goals()).unwrap().collect();
            let b: Vec<Event> = Run::new(config(s, 3000, 1), goals()).unwrap().collect();
            let c: Vec<Event> = Run::new(config(s, 3000, 2), goals()).unwrap().collect();
            assert_eq!(a, b, "{s}");
            assert_ne!(a, c, "{s}");
            let evals: Vec<u64> = a.iter().filter(|e| matches!(e, Event::Evaluation(_))).map(|e| e.step()).collect();
            assert_eq!(evals, vec![0, 1000, 2000, 3000], "{s}");
        }
    }

    /// The same for the episodic arm, past its bootstrap (Gaussian draws,
    /// noise sized by the miss).
    #[test]
    fn the_episodic_arm_is_deterministic() {
        for s in ["sagg-riac", "sagg-random", "actuator-random"] {
            let episodic = |seed: u64| {
                let mut c = config(s, 3000, seed);
                c.body = BodyKind::EpisodicArm;
                c.episodic.bootstrap = 300;
                Run::new(c, goals()).unwrap().collect::<Vec<Event>>()
            };
            let (a, b, c) = (episodic(1), episodic(1), episodic(2));
            assert_eq!(a, b, "{s}");
            assert_ne!(a, c, "{s}");
        }
    }

    /// `memory.capacity` bounds the arm's memory; a run within its capacity
    /// is the unbounded run, event for event.
    #[test]
    fn a_bounded_memory_holds_its_capacity() {
        let mut c = config("sagg-riac", 4000, 3);
        c.memory.capacity = 1000;
        let mut run = Run::new(c.clone(), goals()).unwrap();
        run.by_ref().for_each(drop);
        assert_eq!(run.learner().memory_len(), 1000);
        c.memory.capacity = 4000;
        let within: Vec<Event> = Run::new(c, goals()).unwrap().collect();
        assert_eq!(within, Run::new(config("sagg-riac", 4000, 3), goals()).unwrap().collect::<Vec<_>>());
    }

    /// `reaching.search = "best-first"` is read from a config, runs
    /// deterministically, and, with the leaf cap, reads other leaves than
    /// depth first, so the run differs; uncapped and exact, both find the
    /// exact neighbours, and this run is the same.
    #[test]
    fn the_search_order_is_a_config_field() {
        let with = |order: SearchOrder, extra: fn(&mut ReachingParams)| -> Vec<Event> {
            let config = arm15(2).with(|c| {
                c.reaching.search = order;
                extra(&mut c.reaching);
            });
            Run::new(config, goals()).unwrap().collect()
        };
        let capped = |r: &mut ReachingParams| (r.approximation, r.max_leaves, r.bound_by_previous) = (1.0, 32, true);
        let best = with(SearchOrder::BestFirst, capped);
        assert_eq!(best, with(SearchOrder::BestFirst, capped));
        assert_ne!(best, with(SearchOrder::DepthFirst, capped));
        assert_eq!(with(SearchOrder::BestFirst, exact), with(SearchOrder::DepthFirst, exact));
        assert!(toml::from_str::<Config>("[reaching]\nsearch = \"sideways\"\n").is_err());
    }

    /// `reaching.bound_by_previous` is read, with a search at every estimate
    /// (no candidates): when the search is exact the bound only saves work
    /// (the same run without it); with a leaf cap it decides which leaves
    /// the cap counts (a different run).
    #[test]
    fn the_previous_answers_bound_is_a_config_field() {
        let with = |set: &dyn Fn(&mut ReachingParams)| -> Vec<Event> {
            Run::new(
                arm15(2).with(|c| {
                    c.reaching.candidates = 0;
                    set(&mut c.reaching);
                }),
                goals(),
            )
            .unwrap()
            .collect()
        };
        let exact_unbounded = |r: &mut ReachingParams| {
            exact(r);
            r.bound_by_previous = false;
        };
        assert_eq!(with(&exact_unbounded), with(&exact));
        let budgeted = |r: &mut ReachingParams| (r.search, r.approximation, r.max_leaves) = (SearchOrder::BestFirst, 0.0, 2);
        let unbounded = with(&|r| {
            budgeted(r);
            r.bound_by_previous = false;
        });
        assert_eq!(unbounded, with(&budgeted), "unbounded is the default");
        assert_ne!(
            unbounded,
            with(&|r| {
                budgeted(r);
                r.bound_by_previous = true;
            })
        );
        assert!(toml::from_str::<Config>("[reaching]\nbound_by_previous = 3\n").is_err());
    }

    /// `reaching.candidates` is read: with an exact search the candidates
    /// give every estimate the neighbours a search would (the same run,
    /// with fewer searches); with a search capped at 2 leaves the estimates
    /// get as near as the search finds the candidates (a different run).
    #[test]
    fn the_learning_candidates_are_a_config_field() {
        let run = |candidates: u32, exact_search: bool| {
            let set = if exact_search { exact } else { |r: &mut ReachingParams| r.max_leaves = 2 };
            let mut run = Run::new(
                arm15(2).with(|c| {
                    c.reaching.candidates = candidates;
                    c.evaluation.every = 6000; // and the searches of one evaluation
                    set(&mut c.reaching);
                }),
                goals(),
            )
            .unwrap();
            let events: Vec<Event> = run.by_ref().collect();
            (events, run.learner().search_work().searches)
        };
        let ((every, searched), (reusing, fewer)) = (run(0, true), run(6, true));
        assert_eq!(every, reusing);
        assert!(fewer * 3 < searched * 2, "{fewer} searches with candidates, {searched} without");
        assert_ne!(run(0, false).0, run(6, false).0);
        assert!(toml::from_str::<Config>("[reaching]\ncandidates = -1\n").is_err());
    }

    /// `evaluation.approximation` is read: the evaluations take their
    /// candidates within ε and search less, and the learning is the same.
    #[test]
    fn the_evaluations_approximation_is_a_config_field() {
        let run = |approximation: f64| {
            let mut run = Run::new(
                arm15(2).with(|c| {
                    c.evaluation.every = 3000;
                    c.evaluation.approximation = approximation;
                }),
                goals(),
            )
            .unwrap();
            let events: Vec<Event> = run.by_ref().collect();
            let learning: Vec<Event> = events.into_iter().filter(|e| !matches!(e, Event::Evaluation(_))).collect();
            (learning, run.learner().search_work().searches)
        };
        let ((exact, searched), (within, fewer)) = (run(0.0), run(0.5));
        assert_eq!(exact, within);
        assert!(fewer < searched, "{fewer} searches within ε = 0.5, {searched} with ε = 0");
        assert!(toml::from_str::<Config>("[evaluation]\napproximation = \"half\"\n").is_err());
    }

    /// `reaching.avoid_stops` is read, and it is what reaches along the
    /// wall: on a 3-joint arm, test goals near the wall (70–85° from the x
    /// axis) end nearer with it than without, where J⁺ keeps giving most of
    /// each move to the joints the wall stops.
    #[test]
    fn joints_against_a_stop_are_left_out() {
        let wall: Vec<Vec<f64>> = [70.0f64, 75.0, 80.0, 85.0, -70.0, -75.0, -80.0, -85.0]
            .iter()
            .flat_map(|a| [30.0, 40.0].map(|r| vec![r * a.to_radians().cos(), r * a.to_radians().sin()]))
            .collect();
        let error = |avoid: bool| {
            let c =
                Config::new(StrategyKind::SaggRandom, 20_000).with_seed(1).with_dofs(3).with_evaluation_every(20_000).with(|c| c.reaching.avoid_stops = avoid);
            let mut run = Run::new(c, wall.clone()).unwrap();
            let last = run.by_ref().filter_map(|e| if let Event::Evaluation(e) = e { Some(e.mean) } else { None }).last();
            last.expect("an evaluation at the end")
        };
        let (with, without) = (error(true), error(false));
        assert!(with < 0.8 * without, "mean error along the wall {with:.2} with avoid_stops, {without:.2} without");
        assert!(toml::from_str::<Config>("[reaching]\navoid_stops = 1\n").is_err());
    }

    /// Every attempt carries eq. 2 over the competences its region held just
    /// after it: those of every attempt so far whose goal lies in the region.
    #[test]
    fn an_attempt_carries_its_region_s_interest_after_it() {
        let mut c = config("sagg-riac", 12000, 3);
        c.regions.g_max = 20;
        let mut run = Run::new(c, goals()).unwrap();
        let events: Vec<Event> = run.by_ref().collect();
        let tree = run.strategy().regions().expect("SAGG-RIAC has a region tree");
        let zeta = tree.params().zeta;
        // Whether `goal` descends through region `r` of the final tree.
        let within = |r: usize, goal: &[f64]| {
            let mut id = 0;
            loop {
                if id == r {
                    return true;
                }
                match &tree.region(id).split {
                    Some(s) => id = s.children[usize::from(goal[s.dim] >= s.cut)],
                    None => return false,
                }
            }
        };
        let mut seen: Vec<(&[f64], f64)> = Vec::new();
        for e in &events {
            if let Event::AttemptFinished { goal, competence, region, interest, .. } = e {
                seen.push((goal, *competence));
                let (Some(r), Some(interest)) = (*region, *interest) else { panic!("SAGG-RIAC files every attempt: {e:?}") };
                let values: Vec<f64> = seen.iter().filter(|(g, _)| within(r, g)).map(|&(_, c)| c).collect();
                assert_eq!(interest, crate::region_tree::interest(&values, zeta), "{e:?}");
            }
        }
        assert!(seen.len() > 100 && tree.leaves().len() > 3, "{} attempts, {} leaves", seen.len(), tree.leaves().len());
        assert!(seen.iter().any(|&(_, c)| c != seen[0].1), "a test of one competence");
    }

    /// With every constraint off, McSAGG-RIAC is SAGG-RIAC plus a clock: the
    /// same goals, attempts and splits, and one clock event per attempt.
    #[test]
    fn mcsagg_without_constraints_is_sagg_riac() {
        let mut c = config("mcsagg-riac", 4000, 5);
        c.maturation.period.enabled = false;
        c.maturation.tolerance.enabled = false;
        c.maturation.ranges.enabled = false;
        c.maturation.goal_space.enabled = false;
        let mc: Vec<Event> = Run::new(c, goals()).unwrap().collect();
        let sagg: Vec<Event> = Run::new(config("sagg-riac", 4000, 5), goals()).unwrap().collect();
        let clockless: Vec<&Event> = mc.iter().filter(|e| !matches!(e, Event::Maturation { .. } | Event::Stage { .. })).collect();
        assert_eq!(clockless, sagg.iter().collect::<Vec<_>>());
        let attempts = sagg.iter().filter(|e| matches!(e, Event::AttemptFinished { .. })).count();
        let ticks = mc.iter().filter(|e| matches!(e, Event::Maturation { .. })).count();
        assert_eq!(ticks, attempts);
    }

    /// Under the goal-space constraint every self-chosen goal lies in a sphere;
    /// a social goal plants a seed, after which goals are drawn around it too.
    #[test]
    fn mcsagg_goals_stay_in_the_spheres_and_a_social_goal_seeds_an_island() {
        let mut c = config("mcsagg-riac", 8000, 2);
        c.maturation.goal_space.initial_radius = 8.0;
        c.maturation.goal_space.g_const = 2.0;
        let arm = crate::body::planar_arm::PlanarArm::new(&c.arm);
        let rest = arm.hand(arm.rest());
        let mut run = Run::new(c, goals()).unwrap();
        let mut events = Vec::new();
        for _ in 0..40 {
            run.round(&mut events);
        }
        let psi_max_radius = 8.0 + 2.0 * 10.0;
        let island = [100.0, 100.0];
        let near_island = |g: &[f64]| crate::space::distance(g, &island) <= psi_max_radius;
        let mut own_before = 0;
        for e in &events {
            if let Event::GoalChosen { goal, mode, .. } = e {
                assert_ne!(*mode, Mode::Social);
                assert!(crate::space::distance(goal, &rest) <= psi_max_radius, "{goal:?}");
                own_before += 1;
            }
        }
        assert_eq!(own_before, 40);
        run.inject_goal(island.to_vec()).unwrap();
        events.clear();
        while run.round(&mut events) {}
        let seeds: Vec<&Event> = events.iter().filter(|e| matches!(e, Event::SeedAdded { .. })).collect();
        assert!(matches!(seeds[..], [Event::SeedAdded { social: true, radius: 8.0, .. }]), "{seeds:?}");
        let own: Vec<&Vec<f64>> = events
            .iter()
            .filter_map(|e| match e {
                Event::GoalChosen { goal, mode, .. } if *mode != Mode::Social => Some(goal),
                _ => None,
            })
            .collect();
        let around = own.iter().filter(|g| near_island(g)).count();
        assert!(around > 0, "no goal near the new seed among {}", own.len());
        assert!(own.iter().all(|g| near_island(g) || crate::space::distance(g, &rest) <= psi_max_radius));
    }

    #[test]
    fn an_injected_goal_is_attempted_next() {
        let mut run = Run::new(config("sagg-riac", 5000, 3), goals()).unwrap();
        // Let it choose a few goals of its own first.
        let mut own = 0;
        for e in run.by_ref() {
            if matches!(e, Event::GoalChosen { .. }) {
                own += 1;
                if own == 3 {
                    break;
                }
            }
        }
        run.inject_goal(vec![12.5, -20.0]).unwrap();
        let mut after = run.by_ref().filter_map(|e| match e {
            Event::GoalChosen { goal, mode, .. } => Some((goal, mode)),
            _ => None,
        });
        // The goal in flight finishes first; the next one chosen is the social
        // goal, then the strategy goes on with its own.
        assert_eq!(after.next(), Some((vec![12.5, -20.0], Mode::Social)));
        assert_ne!(after.next().map(|g| g.1), Some(Mode::Social));
    }

    #[test]
    fn bad_goals_are_refused_with_the_reason() {
        let mut run = Run::new(config("sagg-riac", 100, 1), goals()).unwrap();
        assert_eq!(run.inject_goal(vec![1.0]), Err(GoalError::Dims { got: 1, want: 2 }));
        assert!(matches!(run.inject_goal(vec![f64::NAN, 0.0]), Err(GoalError::NotFinite { index: 0, .. })));
        assert!(matches!(run.inject_goal(vec![200.0, 0.0]), Err(GoalError::Outside { .. })));
        assert!(matches!(run.inject_goal(vec![-1.0, 0.0]), Err(GoalError::Outside { .. })));
        assert!(run.inject_goal(vec![150.0, -150.0]).is_ok());
    }

    #[test]
    fn live_modes_change_the_strategy_or_say_why_not() {
        let mut run = Run::new(config("sagg-riac", 100, 1), goals()).unwrap();
        let m = ModeProbabilities { p1: 0.1, p2: 0.8, p3: 0.1 };
        run.set_modes(m).unwrap();
        assert_eq!(run.strategy().modes(), Some(m));
        let mut random = Run::new(config("sagg-random", 100, 1), goals()).unwrap();
        assert!(random.set_modes(m).unwrap_err().to_string().contains("sagg-random"));
    }

    /// Drives `config` by rounds to the end, calling `change` before each
    /// round; at each round number in `at` the run is snapshotted (after
    /// `change`) and replaced by its restored copy, which must save the same
    /// bytes again. Returns the events and the rounds run.
    fn by_rounds(config: &Config, goals: &[Vec<f64>], at: &[u64], change: &dyn Fn(u64, &mut Run)) -> (Vec<Event>, u64) {
        let mut run = Run::new(config.clone(), goals.to_vec()).unwrap();
        let mut events = Vec::new();
        loop {
            change(run.rounds(), &mut run);
            if at.contains(&run.rounds()) {
                let bytes = run.snapshot();
                run = Run::restore(&bytes, goals.to_vec()).unwrap();
                assert_eq!(run.snapshot(), bytes, "round {}: restored, the run saves other bytes", run.rounds());
            }
            run.round(&mut events);
            if run.is_finished() {
                return (events, run.rounds());
            }
        }
    }

    /// Social guidance and new parameters before round 30 (strategies that
    /// have no modes or tree refuse those).
    fn guided(round: u64, run: &mut Run) {
        if round == 30 {
            for at in [[0.2, 0.45, 0.5, 0.3], [0.15, 0.55, 0.6, 0.7]] {
                let goal = run.learner().goal_space().intervals().iter().zip(at).map(|([lo, hi], f)| lo + f * (hi - lo)).collect();
                run.inject_goal(goal).unwrap();
            }
            let _ = run.set_modes(ModeProbabilities { p1: 0.2, p2: 0.5, p3: 0.3 });
            let _ = run.set_region_params(RegionParams { g_max: 20, zeta: 10, candidate_cuts: 3, mean_weight: 1.0 });
            // A person's demonstration, done next: a point of each body's command space.
            let command = run
                .learner()
                .demonstration_space()
                .intervals()
                .iter()
                .enumerate()
                .map(|(i, [lo, hi])| lo + (0.3 + 0.05 * i as f64).min(0.9) * (hi - lo))
                .collect();
            run.demonstrate(command).unwrap();
            // An island, for the strategies that open them, closed later.
            let centre: Vec<f64> = run.learner().goal_space().intervals().iter().map(|[lo, hi]| lo + 0.4 * (hi - lo)).collect();
            let _ = run.inject_island(centre);
        }
        if round == 45
            && let Some(id) = run.strategy().islands().and_then(|i| i.list().first()).map(|i| i.id)
        {
            run.remove_island(id).unwrap();
        }
    }

    /// A social goal that opens an island: the goals near it rise well above
    /// what the same run draws there without it, and the island's goals stop
    /// once a person removes it; the events and the refusals are as documented. SAGG-RIAC
    /// and SAGG-Random, on the episodic arm.
    #[test]
    fn an_island_draws_goals_around_its_point_until_it_is_removed() {
        let near = [25.0, -40.0];
        for strategy in ["sagg-riac", "sagg-random"] {
            let text = format!(
                "strategy = \"{strategy}\"\nsteps = 3000\nseed = 5\nbody = \"episodic-arm\"\n[arm]\ndofs = 7\n[episodic]\nbootstrap = 100\n[evaluation]\nevery = 1000\n"
            );
            let config: Config = toml::from_str(&text).unwrap();
            let goals_near = |island: bool| {
                let mut run = Run::new(config.clone(), goals()).unwrap();
                let mut events = Vec::new();
                while run.rounds() < 1200 {
                    run.round(&mut events);
                }
                if island {
                    run.inject_island(near.to_vec()).unwrap();
                }
                let from = events.len();
                for _ in 0..400 {
                    run.round(&mut events);
                }
                let opened: Vec<Event> = events[from..].iter().filter(|e| matches!(e, Event::IslandOpened { .. })).cloned().collect();
                let count = |evs: &[Event]| {
                    evs.iter()
                        .filter(|e| matches!(e, Event::GoalChosen { goal, mode, .. } if *mode != Mode::Social && crate::space::distance(goal, &near) <= 15.0))
                        .count()
                };
                let during = count(&events[from..]);
                if !island {
                    assert!(opened.is_empty() && run.strategy().islands().unwrap().is_empty());
                    return during;
                }
                let [Event::IslandOpened { island: id, center, radius, share, .. }] = &opened[..] else { panic!("{strategy}: {opened:?}") };
                assert_eq!((center.as_slice(), *radius), (near.as_slice(), 15.0), "{strategy}");
                assert_eq!(*share, 0.33, "{strategy}");
                let id = *id;
                run.remove_island(id).unwrap();
                assert_eq!(run.remove_island(id), Err(IslandError::Unknown(id)), "already closing");
                let from = events.len();
                for _ in 0..200 {
                    run.round(&mut events);
                }
                assert!(matches!(events[from], Event::IslandRemoved { island, .. } if island == id), "{strategy}: {:?}", events[from]);
                assert!(!events[from..].iter().any(|e| matches!(e, Event::GoalChosen { mode: Mode::Island, .. })), "{strategy}");
                assert!(run.strategy().islands().unwrap().is_empty());
                during
            };
            let without = goals_near(false);
            let with = goals_near(true);
            // SAGG-Random draws 0.33 of its goals there at first, SAGG-RIAC a
            // third of its mode-1 goals (p1 = 0.7), both halving every 200
            // goals: over 400 goals 0.54 of that, 71 and 50 goals.
            assert!(with >= without + 40 && with >= 3 * without, "{strategy}: {with} goals near the island against {without} without it");
            // After the removal no goal is the island's (asserted above), though
            // SAGG-RIAC's tree may keep some interest there from what was
            // learned in it: seed 5 drew 9 / 64 / 16 goals there without the
            // island, with it, and in the 200 after; SAGG-Random 3 / 55 / 3.
        }
        let mut actuator = Run::new(config("actuator-random", 100, 1), goals()).unwrap();
        assert_eq!(actuator.inject_island(vec![30.0, 0.0]), Err(IslandError::Unsupported("actuator-random")));
        assert_eq!(actuator.remove_island(0), Err(IslandError::Unsupported("actuator-random")));
        let mut sagg = Run::new(config("sagg-riac", 100, 1), goals()).unwrap();
        assert!(matches!(sagg.inject_island(vec![f64::NAN, 0.0]), Err(IslandError::Goal(GoalError::NotFinite { .. }))));
        assert_eq!(sagg.remove_island(3), Err(IslandError::Unknown(3)));
        // At most MAX_ISLANDS open or queued at once.
        for _ in 0..MAX_ISLANDS - 1 {
            sagg.inject_island(vec![30.0, 0.0]).unwrap();
        }
        assert_eq!(sagg.check_islands(2), Err(IslandError::TooMany { open: MAX_ISLANDS - 1, asked: 2 }));
        sagg.inject_island(vec![30.0, 0.0]).unwrap();
        assert_eq!(sagg.inject_island(vec![30.0, 0.0]), Err(IslandError::TooMany { open: MAX_ISLANDS, asked: 1 }));
        let mut bad = config("actuator-random", 100, 1);
        (bad.social.teacher.every, bad.social.teacher.gives) = (5, crate::social::TeacherGives::Island);
        assert_eq!(bad.validate().unwrap_err().field, "social.teacher.gives");
    }

    /// A demonstration is done at the next round, ahead of a social goal,
    /// with its mimicry, logged as social and filed in IAC's regions; bad
    /// ones are refused.
    #[test]
    fn a_demonstration_is_done_next_and_learned_from() {
        let text = "strategy = \"iac\"\nsteps = 50\nseed = 2\nbody = \"playground\"\n";
        let mut run = Run::new(toml::from_str(text).unwrap(), vec![vec![0.0; 4]]).unwrap();
        let mut events = Vec::new();
        run.round(&mut events);
        let bite_the_ear = vec![-1.0, 0.0, 0.7, 0.656, -0.643, -1.0];
        run.inject_goal(vec![0.0, 1.0, 0.0, 0.5]).unwrap();
        run.demonstrate(bite_the_ear.clone()).unwrap();
        events.clear();
        run.round(&mut events);
        let Some(Event::Action { command, outcome, mode: Mode::Social, .. }) = events.iter().find(|e| matches!(e, Event::Action { .. })) else {
            panic!("{events:?}")
        };
        assert_eq!((command, outcome.as_slice()), (&bite_the_ear, [0.0, 1.0 / 3.0, 1.0, outcome[3]].as_slice()), "the ear is held");
        // Then five perturbed repetitions, and the demonstration reported after them.
        let actions = events.iter().filter(|e| matches!(e, Event::Action { mode: Mode::Social, .. })).count();
        let Some(Event::Demonstration { by: Demonstrator::Person, command, reached, mimicry, step, .. }) = events.last() else { panic!("{events:?}") };
        assert_eq!((actions, mimicry.len(), *step), (6, 5, 7));
        assert_eq!((command, reached[2]), (&bite_the_ear, 1.0));
        events.clear();
        run.round(&mut events);
        assert!(events.iter().any(|e| matches!(e, Event::GoalChosen { mode: Mode::Social, .. })), "then the social goal: {events:?}");
        let e = run.demonstrate(vec![0.0; 5]).unwrap_err().to_string();
        assert_eq!(e, "command has 5 coordinates, the command space has 6");
        assert!(run.demonstrate(vec![0.0, 0.0, 0.0, 2.0, 0.0, 0.0]).unwrap_err().to_string().contains("outside the command space"));
        // The arm takes postures, within its joint limits.
        let mut arm = Run::new(config("sagg-riac", 100, 1), goals()).unwrap();
        assert!(arm.demonstrate(vec![4.0; 7]).unwrap_err().to_string().contains("outside the command space"));
        assert!(arm.demonstrate(vec![f64::NAN; 7]).unwrap_err().to_string().contains("not a finite number"));
        arm.demonstrate(vec![0.1; 7]).unwrap();
    }

    /// The config's demonstration space (what the server checks requests
    /// against) is the learner's (what the run checks), for every body.
    #[test]
    fn the_config_and_the_learner_agree_on_what_a_demonstration_is() {
        for body in ["arm", "episodic-arm", "quadruped", "playground"] {
            let strategy = if body == "playground" { "iac" } else { "sagg-riac" };
            let c: Config = toml::from_str(&format!("strategy = \"{strategy}\"\nsteps = 10\nbody = \"{body}\"\n")).unwrap();
            let goals = vec![vec![0.0; c.goal_space().dims()]];
            assert_eq!(Run::new(c.clone(), goals).unwrap().learner().demonstration_space(), c.demonstration_space(), "{body}");
        }
    }

    /// The arm moves to a demonstrated posture by micro-actions and observes
    /// where its hand got: for a posture from the teacher, its point.
    #[test]
    fn the_arm_moves_to_a_demonstrated_posture_and_observes_its_hand() {
        let mut c = config("sagg-riac", 5000, 1);
        c.social.mimicry.repetitions = 2;
        let arm = PlanarArm::new(&c.arm);
        let posture = crate::social::teacher::arm_posture(&arm, [20.0, 25.0]).unwrap();
        let mut run = Run::new(c, goals()).unwrap();
        run.demonstrate(posture.clone()).unwrap();
        let mut events = Vec::new();
        run.round(&mut events);
        let Some(Event::Demonstration { reached, mimicry, posture: drawn, step, .. }) = events.iter().find(|e| matches!(e, Event::Demonstration { .. })) else {
            panic!("{events:?}")
        };
        assert!((reached[0] - 20.0).hypot(reached[1] - 25.0) < 1e-6, "{reached:?}");
        let joints = arm.joints(&posture);
        assert!(drawn.iter().zip(&joints).all(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9), "the body drawn at the posture");
        assert_eq!(mimicry.len(), 2);
        // The move took ⌈max |θ| / 0.01⌉ micro-actions from rest, each stored.
        let first = (posture.iter().map(|t| t.abs()).fold(0.0, f64::max) / 0.01).ceil() as u64;
        assert!(*step > first && run.learner().memory_len() as u64 >= first, "{step} steps, {first} for the move");
    }

    /// A demonstration at a test goal makes the next evaluation there better
    /// than without it (the episodic arm, one seed, hand-checked numbers).
    #[test]
    fn a_demonstration_at_a_point_improves_the_evaluation_there() {
        let text = "strategy = \"sagg-riac\"\nsteps = 400\nseed = 5\nbody = \"episodic-arm\"\n[arm]\ndofs = 15\n[episodic]\nbootstrap = 100\n[evaluation]\nevery = 400\n";
        let config: Config = toml::from_str(text).unwrap();
        let goal = [12.0, -38.0];
        let error_at_goal = |demonstrate: bool| {
            let mut run = Run::new(config.clone(), vec![goal.to_vec()]).unwrap();
            if demonstrate {
                run.demonstrate(crate::social::teacher::arm_posture(&PlanarArm::new(&config.arm), goal).unwrap()).unwrap();
            }
            let last = run.by_ref().filter_map(|e| if let Event::Evaluation(e) = e { Some(e) } else { None }).last().unwrap();
            assert_eq!(last.step, 400);
            last.errors[0]
        };
        let (without, with) = (error_at_goal(false), error_at_goal(true));
        eprintln!("error at the goal: {without} without, {with} with the demonstration");
        assert!(with < 0.5 * without && with < 1.0, "error at the goal: {without} without, {with} with the demonstration");
    }

    /// A scripted teacher demonstrates every N rounds, the same way for the
    /// same seed; at "worst" it aims at the test goal reached worst.
    #[test]
    fn a_scripted_teacher_demonstrates_every_n_rounds() {
        let text = "strategy = \"sagg-riac\"\nsteps = 600\nseed = 2\nbody = \"episodic-arm\"\n[arm]\ndofs = 7\n[episodic]\nbootstrap = 100\n[evaluation]\nevery = 50\n[social.teacher]\nevery = 10\nat = \"worst\"\n";
        let config: Config = toml::from_str(text).unwrap();
        let mut run = Run::new(config.clone(), goals()).unwrap();
        let events: Vec<Event> = run.by_ref().collect();
        let taught: Vec<&Event> = events.iter().filter(|e| matches!(e, Event::Demonstration { by: Demonstrator::Teacher, .. })).collect();
        assert!(!taught.is_empty() && taught.len() as u64 <= run.rounds() / 10, "{} of {} rounds", taught.len(), run.rounds());
        assert_eq!(events, Run::new(config.clone(), goals()).unwrap().collect::<Vec<_>>());
        // Each aimed at a test goal (the worst then): its hand gets there.
        for e in &taught[1..] {
            let Event::Demonstration { reached, .. } = e else { unreachable!() };
            assert!(goals().iter().any(|g| (g[0] - reached[0]).hypot(g[1] - reached[1]) < 1e-6), "{reached:?}");
        }
        // The control condition: the same points as social goals, no demonstration.
        let mut told = config.clone();
        told.social.teacher.gives = crate::social::TeacherGives::Goal;
        let events: Vec<Event> = Run::new(told, goals()).unwrap().collect();
        let social = events.iter().filter(|e| matches!(e, Event::GoalChosen { mode: Mode::Social, .. })).count();
        assert!(!events.iter().any(|e| matches!(e, Event::Demonstration { .. })));
        assert!(social >= taught.len(), "{social} social goals, {} demonstrations", taught.len());
        let mut bad = Config::new(StrategyKind::SaggRiac, 100);
        bad.body = BodyKind::Quadruped;
        bad.social.teacher.every = 5;
        assert_eq!(bad.validate().unwrap_err().field, "social.teacher.every");
        // One island at a fixed point, at round 10 only.
        let mut once = config.clone();
        let t = &mut once.social.teacher;
        (t.at, t.point, t.times, t.gives) = (crate::social::TeacherTarget::Point, Some([20.0, -40.0]), 1, crate::social::TeacherGives::Island);
        let events: Vec<Event> = Run::new(once.clone(), goals()).unwrap().collect();
        let opened: Vec<&Event> = events.iter().filter(|e| matches!(e, Event::IslandOpened { .. })).collect();
        assert!(matches!(opened[..], [Event::IslandOpened { center, .. }] if center == &[20.0, -40.0]), "{opened:?}");
        let social: Vec<&Event> = events.iter().filter(|e| matches!(e, Event::GoalChosen { mode: Mode::Social, .. })).collect();
        assert!(matches!(social[..], [Event::GoalChosen { goal, .. }] if goal == &[20.0, -40.0]), "{social:?}");
        assert!(events.iter().any(|e| matches!(e, Event::GoalChosen { mode: Mode::Island, .. })));
        for (point, field) in [(None, "social.teacher.point"), (Some([f64::NAN, 0.0]), "social.teacher.point"), (Some([-5.0, 0.0]), "social.teacher.point")] {
            once.social.teacher.point = point;
            assert_eq!(once.validate().unwrap_err().field, field, "{point:?}");
        }
    }

    /// A restored run goes on as the run it was saved from would have, event
    /// for event, for each strategy on the arm, with a bounded memory, on
    /// the episodic arm, on the quadruped and IAC on the playground; snapshots are taken at the
    /// start, mid-run (social goals queued, modes and tree parameters
    /// changed just before) and near the end.
    #[test]
    fn a_restored_run_goes_on_as_the_original() {
        let mut cases: Vec<(String, Config, Vec<Vec<f64>>)> = Vec::new();
        // IAC needs a body commanded one whole action at a time: the playground, below.
        for s in StrategyKind::ALL.into_iter().filter(|&s| s != StrategyKind::Iac) {
            let mut c = config(s.as_str(), 3000, 4);
            // Short attempts, so that the run has many rounds.
            c.reaching.timeout = 10;
            c.evaluation.every = 500;
            cases.push((s.as_str().into(), c, goals()));
        }
        let mut bounded = config("sagg-riac", 4000, 4);
        bounded.reaching.timeout = 10;
        bounded.memory.capacity = 1000;
        cases.push(("bounded memory".into(), bounded.clone(), goals()));
        bounded.memory.index = IndexKind::BruteForce;
        cases.push(("bounded memory, linear scan".into(), bounded, goals()));
        for index in [IndexKind::BruteForce, IndexKind::KdtreeCrate] {
            let mut c = config("sagg-riac", 3000, 4);
            c.reaching.timeout = 10;
            c.memory.index = index;
            cases.push((format!("{index:?}"), c, goals()));
        }
        // Past its bootstrap: the perturbation and the sensitivity it learns are in the snapshots.
        let episodic = "strategy = \"sagg-riac\"\nsteps = 600\nseed = 3\nbody = \"episodic-arm\"\n[arm]\ndofs = 7\n[episodic]\nbootstrap = 100\n[evaluation]\nevery = 100\n";
        cases.push(("episodic arm".into(), toml::from_str(episodic).unwrap(), goals()));
        let quadruped = "strategy = \"sagg-riac\"\nsteps = 60\nseed = 3\nbody = \"quadruped\"\n[evaluation]\nevery = 10\n";
        let legs = vec![vec![5.0, 0.0, 0.0], vec![-3.0, 2.0, 0.5]];
        cases.push(("quadruped".into(), toml::from_str(quadruped).unwrap(), legs));
        // Past a few splits (C1 = 20): the regions, their exemplars and errors are in the snapshots.
        // A scripted teacher: its random stream and the worst test goal are in the snapshots.
        let taught = format!("{episodic}[social.teacher]\nevery = 7\nat = \"worst\"\n");
        cases.push(("episodic arm, taught".into(), toml::from_str(&taught).unwrap(), goals()));
        let mut taught = config("sagg-riac", 3000, 4);
        (taught.reaching.timeout, taught.social.teacher.every) = (10, 9);
        cases.push(("arm, taught".into(), taught, goals()));
        let playground = "strategy = \"iac\"\nsteps = 400\nseed = 3\nbody = \"playground\"\n[iac]\nc1 = 20\n[evaluation]\nevery = 100\n";
        let effects = vec![vec![0.0, 1.0, 0.0, 0.5], vec![0.0, 1.0 / 3.0, 1.0, 0.05]];
        cases.push(("playground".into(), toml::from_str(playground).unwrap(), effects));
        for (name, c, goals) in &cases {
            let (straight, rounds) = by_rounds(c, goals, &[], &guided);
            assert!(rounds > 31, "{name}: {rounds} rounds");
            let at = [0, 1, 17, 30, rounds / 2, rounds - 1];
            assert_eq!(by_rounds(c, goals, &at, &guided), (straight.clone(), rounds), "{name}");
            assert!(straight.iter().any(|e| matches!(e, Event::Evaluation(p) if p.step > 0 && p.step < c.steps)), "{name}: no evaluation mid-run");
        }
    }

    #[test]
    fn a_snapshot_restores_only_what_it_was() {
        let mut run = Run::new(config("mcsagg-riac", 2000, 1), goals()).unwrap();
        let mut events = Vec::new();
        for _ in 0..10 {
            run.round(&mut events);
        }
        let bytes = run.snapshot();
        let restored = Run::restore(&bytes, goals()).unwrap();
        assert_eq!((restored.rounds(), restored.steps(), restored.config()), (run.rounds(), run.steps(), run.config()));
        // Every prefix is a truncated snapshot; a flipped byte is a damaged one.
        for len in (0..bytes.len()).step_by(bytes.len() / 97 + 1).chain([bytes.len() - 1]) {
            assert!(Run::restore(&bytes[..len], goals()).is_err(), "{len} bytes");
        }
        for at in (0..bytes.len()).step_by(bytes.len() / 31 + 1) {
            let mut bad = bytes.clone();
            bad[at] ^= 0x40;
            assert!(Run::restore(&bad, goals()).is_err(), "byte {at} flipped");
        }
        assert_eq!(Run::restore(b"not a snapshot at all", goals()).err(), Some(SnapshotError::NotASnapshot));
        let mut later = bytes.clone();
        later[SNAPSHOT_MAGIC.len()] = SNAPSHOT_VERSION as u8 + 1;
        assert!(matches!(Run::restore(&later, goals()), Err(SnapshotError::Version { found, .. }) if found == SNAPSHOT_VERSION + 1));
        // Random bytes behind a valid header: the checksum, or else the
        // decoder, refuses them.
        let mut rng = Rng::seed_from_u64(3);
        let mut noise = bytes[..SNAPSHOT_MAGIC.len() + 4].to_vec();
        noise.extend((0..4000).map(|_| rand::Rng::random::<u8>(&mut rng)));
        assert!(matches!(Run::restore(&noise, goals()), Err(SnapshotError::Corrupt(_))));
        let mut other = goals();
        other[2][1] += 1e-9;
        assert!(matches!(Run::restore(&bytes, other), Err(SnapshotError::TestGoals { .. })));
        assert!(matches!(Run::restore(&bytes, goals()[..3].to_vec()), Err(SnapshotError::TestGoals { given: 3, saved: 4 })));
    }

    /// A config's TOML text reads back as the same config, for every preset
    /// (the snapshot keeps its config so).
    #[test]
    fn presets_survive_toml() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/presets");
        let mut n = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let text = std::fs::read_to_string(entry.unwrap().path()).unwrap();
            let c: Config = toml::from_str(&text).unwrap();
            assert_eq!(toml::from_str::<Config>(&toml::to_string(&c).unwrap()).unwrap(), c);
            n += 1;
        }
        assert!(n > 10);
    }

    /// 20 test goals: evaluations of several parts.
    fn many_goals() -> Vec<Vec<f64>> {
        crate::evaluation::half_disc_goals(20, 50.0, &mut Rng::seed_from_u64(7)).into_iter().map(Vec::from).collect()
    }

    /// Drives a run by [`Run::work`] to the end; `between` sees each result
    /// and may change the run, or replace it (by a snapshot's restored copy).
    /// On two threads, whatever the machine's: an evaluation's parts are
    /// two chains of test goals each.
    fn by_work(run: Run, mut between: impl FnMut(Work, Run) -> Run + Send) -> Vec<Event> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        pool.install(move || {
            let (mut run, mut events) = (run, Vec::new());
            loop {
                let w = run.work(&mut events);
                if w == Work::Finished {
                    assert_eq!(run.work(&mut events), Work::Finished, "a finished run stays finished");
                    return events;
                }
                run = between(w, run);
            }
        })
    }

    /// An evaluation computed after it fell due, on the memory's samples of
    /// then, is the one computed when it fell due: a memory with room for
    /// every sample (which evaluates at once) gives the same run, event for
    /// event, with the default search (capped: the copy of the k-d tree of
    /// then is read) and, exact, whichever index the others use.
    #[test]
    fn deferred_evaluations_measure_the_model_they_fell_due_on() {
        let run = |reaching: fn(&mut ReachingParams), index: IndexKind, capacity: u64| {
            let config = config("sagg-riac", 6000, 5).with(|c| {
                reaching(&mut c.reaching);
                (c.memory.index, c.memory.capacity) = (index, capacity);
            });
            Run::new(config, many_goals()).unwrap()
        };
        let capped: fn(&mut ReachingParams) = |r| r.max_leaves = 2;
        let at_once: Vec<Event> = run(capped, IndexKind::KdTree, 10_000).collect();
        assert_eq!(run(capped, IndexKind::KdTree, 0).collect::<Vec<_>>(), at_once);
        let at_once: Vec<Event> = run(exact, IndexKind::KdTree, 10_000).collect();
        assert_eq!(at_once.iter().filter(|e| matches!(e, Event::Evaluation(_))).count(), 7);
        for index in [IndexKind::KdTree, IndexKind::BruteForce, IndexKind::KdtreeCrate] {
            let run = run(exact, index, 0);
            assert_eq!(run.evaluating(), None, "step 0 is evaluated at once");
            assert_eq!(run.collect::<Vec<_>>(), at_once, "{index:?}");
        }
        let mut parts = 0;
        let worked = by_work(run(exact, IndexKind::KdTree, 0), |w, run| {
            if let Work::Evaluating { done, total } = w {
                assert!(done <= total && total == 20);
                parts += 1;
            }
            run
        });
        assert_eq!(worked, at_once);
        assert!(parts >= 12, "{parts} parts for six evaluations");
        // However short the parts: one planning step per chain and call.
        for (label, reaching, capacity) in [("capped", capped, 10_000), ("capped", capped, 0), ("exact", exact as fn(&mut ReachingParams), 0)] {
            let at_once: Vec<Event> = run(reaching, IndexKind::KdTree, capacity).collect();
            let (mut parts, mut last) = (0, 0);
            let worked = by_work(evaluation_steps(run(reaching, IndexKind::KdTree, 0), 1), |w, run| {
                if let Work::Evaluating { done, total } = w {
                    assert!(done <= total && total == 20);
                    assert!((last..=last + 2).contains(&done) || done == total, "{last} then {done}: at most a goal per chain and call");
                    last = if done == total { 0 } else { done };
                    parts += 1;
                }
                run
            });
            assert_eq!(worked, at_once, "{label} {capacity}");
            assert!(parts > 1000, "{parts} parts");
        }
    }

    /// `run`, its arm's deferred evaluations computed `steps` planning steps
    /// per chain and call.
    fn evaluation_steps(mut run: Run, steps: u32) -> Run {
        if let AnyLearner::Arm(l) = &mut run.learner {
            l.set_evaluation_steps(steps);
        }
        run
    }

    /// Driven by `work`, a run reports what the iterator reports; between
    /// two parts of an evaluation it can be snapshotted and restored, and
    /// goes on the same.
    #[test]
    fn work_gives_the_iterator_s_events_through_snapshots_mid_evaluation() {
        let mut cases: Vec<(&str, Config, Vec<Vec<f64>>)> =
            ["sagg-riac", "actuator-riac", "mcsagg-riac"].into_iter().map(|s| (s, config(s, 3000, 2), many_goals())).collect();
        let quadruped = "strategy = \"sagg-riac\"\nsteps = 30\nseed = 3\nbody = \"quadruped\"\n[evaluation]\nevery = 10\n";
        let legs = (0..5).map(|i| vec![2.0 * f64::from(i), -1.0, 0.1]).collect();
        cases.push(("quadruped", toml::from_str(quadruped).unwrap(), legs));
        for (name, c, goals) in cases {
            let all: Vec<Event> = Run::new(c.clone(), goals.clone()).unwrap().collect();
            assert_eq!(by_work(Run::new(c.clone(), goals.clone()).unwrap(), |_, run| run), all, "{name}");
            let mut restored = 0;
            let through = by_work(Run::new(c.clone(), goals.clone()).unwrap(), |w, run| {
                if !matches!(w, Work::Evaluating { done, total } if done < total) {
                    return run;
                }
                assert_eq!(run.evaluating().map(|p| p.1), Some(goals.len()));
                let bytes = run.snapshot();
                let run = Run::restore(&bytes, goals.clone()).unwrap();
                assert_eq!(run.snapshot(), bytes);
                restored += 1;
                run
            });
            assert_eq!(through, all, "{name}");
            assert!(restored >= 3, "{name}: {restored} snapshots mid-evaluation");
            if name == "quadruped" {
                continue;
            }
            // Parts of three planning steps: snapshots in the middle of a
            // test goal (its sub-goal, step, posture and Jacobian saved).
            let (mut calls, mut restored) = (0, 0);
            let through = by_work(evaluation_steps(Run::new(c, goals.clone()).unwrap(), 3), |w, run| {
                calls += 1;
                if !matches!(w, Work::Evaluating { done, total } if done < total) || calls % 50 != 0 {
                    return run;
                }
                let AnyLearner::Arm(l) = &run.learner else { unreachable!() };
                restored += usize::from(l.mid_goal());
                let bytes = run.snapshot();
                let run = Run::restore(&bytes, goals.clone()).unwrap();
                assert_eq!(run.snapshot(), bytes);
                evaluation_steps(run, 3)
            });
            assert_eq!(through, all, "{name}");
            assert!(restored >= 3, "{name}: {restored} snapshots mid-goal");
        }
    }

    /// A social goal and new modes given while an evaluation is under way
    /// change the rounds after it, not the evaluation.
    #[test]
    fn an_intervention_mid_evaluation_does_not_change_it() {
        let evaluation = |events: &[Event], step: u64| events.iter().find(|e| matches!(e, Event::Evaluation(p) if p.step == step)).cloned();
        let plain = by_work(Run::new(config("sagg-riac", 3000, 6), many_goals()).unwrap(), |_, run| run);
        // The evaluation under way is the last one due by now: it fell due
        // within the round that ended, which may have gone on past it.
        let due: Vec<u64> = plain.iter().filter_map(|e| if let Event::Evaluation(p) = e { Some(p.step) } else { None }).collect();
        let mut at = None;
        let guided = by_work(Run::new(config("sagg-riac", 3000, 6), many_goals()).unwrap(), |w, mut run| {
            if at.is_none() && matches!(w, Work::Evaluating { done, total } if done < total) {
                at = due.iter().copied().filter(|&s| s <= run.steps()).max();
                run.inject_goal(vec![25.0, 30.0]).unwrap();
                run.set_modes(ModeProbabilities { p1: 0.0, p2: 1.0, p3: 0.0 }).unwrap();
            }
            run
        });
        let at = at.expect("an evaluation in parts");
        assert!(evaluation(&plain, at).is_some());
        assert_eq!(evaluation(&guided, at), evaluation(&plain, at));
        assert_ne!(guided, plain, "the goal was pursued");
        let social = guided.iter().position(|e| matches!(e, Event::GoalChosen { mode: Mode::Social, .. })).unwrap();
        let measured = guided.iter().position(|e| matches!(e, Event::Evaluation(p) if p.step == at)).unwrap();
        assert!(measured < social, "the evaluation is reported before the next round");
    }
}
