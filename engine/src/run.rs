//! A run: a learner, a strategy and a random stream, seen as an iterator of
//! [`Event`]s. The command line and the server consume the same events.

use std::collections::VecDeque;

use rand::SeedableRng;

use crate::Rng;
use crate::config::{BodyKind, Config, ConfigError};
use crate::event::Event;
use crate::goal_selection::ModeProbabilities;
use crate::learner::Learner;
use crate::learner::arm::ArmLearner;
use crate::body::Quadruped;
use crate::learner::episodic_arm::EpisodicArmLearner;
use crate::learner::synergy::SynergyLearner;
use crate::region_tree::RegionParams;
use crate::space::Bounds;
use crate::strategy::{self, Strategy, Unsupported};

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
    learner: Box<dyn Learner>,
    strategy: Box<dyn Strategy>,
    rng: Rng,
    pending: VecDeque<Event>,
    social: VecDeque<Vec<f64>>,
    scratch: Vec<Event>,
    evals: Vec<crate::evaluation::EvaluationPoint>,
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
        let learner: Box<dyn Learner> = match config.body {
            BodyKind::Arm => Box::new(ArmLearner::new(
                &config.arm,
                config.reaching.clone(),
                config.competence,
                &config.memory,
                config.steps,
                planar(),
                &config.evaluation,
            )),
            BodyKind::EpisodicArm => Box::new(EpisodicArmLearner::new(
                &config.arm,
                config.episodic.clone(),
                config.competence,
                config.memory.index,
                config.steps,
                planar(),
                &config.evaluation,
            )),
            BodyKind::Quadruped => Box::new(SynergyLearner::new(
                Quadruped::new(config.quadruped.clone()),
                config.quadruped.goal_space.clone(),
                config.synergy.clone(),
                config.competence,
                config.memory.index,
                config.steps,
                test_goals,
                &config.evaluation,
            )),
        };
        let strategy = strategy::build(&config, learner.as_ref());
        let rng = Rng::seed_from_u64(config.seed);
        Ok(Self {
            config,
            learner,
            strategy,
            rng,
            pending: VecDeque::new(),
            social: VecDeque::new(),
            scratch: Vec::new(),
            evals: Vec::new(),
            rounds: 0,
            finished: false,
        })
    }

    pub fn config(&self) -> &Config {
        &self.config
    }

    pub fn learner(&self) -> &dyn Learner {
        self.learner.as_ref()
    }

    pub fn strategy(&self) -> &dyn Strategy {
        self.strategy.as_ref()
    }

    pub fn steps(&self) -> u64 {
        self.learner.steps()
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

    /// Queues a social-guidance goal: it is attempted next, ahead of the
    /// strategy's own goals (§4, §7 of SPEC).
    pub fn inject_goal(&mut self, goal: Vec<f64>) -> Result<(), GoalError> {
        check_goal(self.learner.goal_space(), &goal)?;
        self.social.push_back(goal);
        Ok(())
    }

    /// Changes p1/p2/p3 from now on.
    pub fn set_modes(&mut self, modes: ModeProbabilities) -> Result<(), Unsupported> {
        self.strategy.set_modes(modes)?;
        self.config.modes = modes;
        Ok(())
    }

    /// Changes g_max and ζ from now on.
    pub fn set_region_params(&mut self, params: RegionParams) -> Result<(), Unsupported> {
        self.strategy.set_region_params(params)?;
        self.config.regions = params;
        Ok(())
    }

    /// Runs the next round and appends its events to `out`; false, with nothing
    /// appended, once the run is over. Callers that change the run between
    /// rounds (the server, a replay) use this rather than the iterator, so that
    /// each change lands exactly between two rounds.
    pub fn round(&mut self, out: &mut Vec<Event>) -> bool {
        if self.pending.is_empty() {
            self.advance();
        }
        let any = !self.pending.is_empty();
        out.extend(self.pending.drain(..));
        any
    }

    /// Runs one unit of exploration (a goal, or a motor command) and queues its
    /// events. Returns false once the budget is spent.
    fn advance(&mut self) -> bool {
        if self.finished {
            return false;
        }
        if self.learner.exhausted() {
            self.finished = true;
            self.flush_evaluations();
            return !self.pending.is_empty();
        }
        self.scratch.clear();
        self.rounds += 1;
        let learner = self.learner.as_mut();
        match self.social.pop_front() {
            Some(goal) => self.strategy.pursue(learner, &goal, &mut self.rng, &mut self.scratch),
            None => self.strategy.explore(learner, &mut self.rng, &mut self.scratch),
        }
        self.pending.extend(self.scratch.drain(..));
        self.flush_evaluations();
        true
    }

    fn flush_evaluations(&mut self) {
        self.learner.drain_evaluations(&mut self.evals);
        self.pending.extend(self.evals.drain(..).map(Event::Evaluation));
    }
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

    fn config(strategy: &str, steps: u64, seed: u64) -> Config {
        let text = format!("strategy = \"{strategy}\"\nsteps = {steps}\nseed = {seed}\n[arm]\ndofs = 7\n[evaluation]\nevery = 1000\n");
        toml::from_str(&text).unwrap()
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
        let with = |order: &str, extra: &str| -> Vec<Event> {
            let text = format!("strategy = \"sagg-riac\"\nsteps = 6000\nseed = 2\n[arm]\ndofs = 15\n[reaching]\nsearch = \"{order}\"\n{extra}[evaluation]\nevery = 2000\n");
            Run::new(toml::from_str(&text).unwrap(), goals()).unwrap().collect()
        };
        let capped = "approximation = 1.0\nmax_leaves = 32\nbound_by_previous = true\n";
        let best = with("best-first", capped);
        assert_eq!(best, with("best-first", capped));
        assert_ne!(best, with("depth-first", capped));
        let exact = "approximation = 0.0\nmax_leaves = 0\n";
        assert_eq!(with("best-first", exact), with("depth-first", exact));
        assert!(toml::from_str::<Config>("[reaching]\nsearch = \"sideways\"\n").is_err());
    }

    /// `reaching.bound_by_previous` is read: when the search is exact the
    /// bound only saves work (the same run without it); with a leaf cap it
    /// decides which leaves the cap counts (a different run).
    #[test]
    fn the_previous_answers_bound_is_a_config_field() {
        let with = |extra: &str| -> Vec<Event> {
            let text = format!("strategy = \"sagg-riac\"\nsteps = 6000\nseed = 2\n[arm]\ndofs = 15\n[reaching]\n{extra}[evaluation]\nevery = 2000\n");
            Run::new(toml::from_str(&text).unwrap(), goals()).unwrap().collect()
        };
        let exact = "approximation = 0.0\nmax_leaves = 0\n";
        assert_eq!(with(&format!("{exact}bound_by_previous = false\n")), with(exact));
        let budgeted = "search = \"best-first\"\napproximation = 0.0\nmax_leaves = 2\n";
        let unbounded = with(&format!("{budgeted}bound_by_previous = false\n"));
        assert_eq!(unbounded, with(budgeted), "unbounded is the default");
        assert_ne!(unbounded, with(&format!("{budgeted}bound_by_previous = true\n")));
        assert!(toml::from_str::<Config>("[reaching]\nbound_by_previous = 3\n").is_err());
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
        let clockless: Vec<&Event> =
            mc.iter().filter(|e| !matches!(e, Event::Maturation { .. } | Event::Stage { .. })).collect();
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
                assert!(crate::space::distance(goal, &[50.0, 0.0]) <= psi_max_radius, "{goal:?}");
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
        assert!(own.iter().all(|g| near_island(g) || crate::space::distance(g, &[50.0, 0.0]) <= psi_max_radius));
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
}
