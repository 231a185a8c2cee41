//! SAGG-Random (§2.4.3): goals uniform in S', the same lower level as SAGG-RIAC.

use rand::Rng as _;
use serde::{Deserialize, Serialize};

use super::{Strategy, StrategyKind, Unsupported, attempt_goal};
use crate::Rng;
use crate::event::Event;
use crate::goal_selection::Mode;
use crate::learner::{Attempt, Learner};
use crate::social::island::{IslandParams, Islands};
use crate::space::Bounds;

#[derive(Serialize, Deserialize)]
pub struct SaggRandom {
    goal_space: Bounds,
    goal: Vec<f64>,
    attempts: Vec<Attempt>,
    /// Islands opened by social goals: each takes a decaying share of the goals.
    islands: Islands,
}

impl SaggRandom {
    pub fn new(goal_space: Bounds, islands: IslandParams) -> Self {
        let islands = Islands::new(islands, &goal_space);
        Self { goal_space, goal: Vec::new(), attempts: Vec::new(), islands }
    }

    fn attempt(&mut self, learner: &mut dyn Learner, mode: Mode, rng: &mut Rng, events: &mut Vec<Event>) {
        let islands = &mut self.islands;
        islands.count_goal();
        attempt_goal(learner, &self.goal, mode, None, rng, events, &mut self.attempts, |a, _| {
            islands.observe(&a.goal, a.competence);
            None
        });
    }
}

impl Strategy for SaggRandom {
    fn kind(&self) -> StrategyKind {
        StrategyKind::SaggRandom
    }

    fn explore(&mut self, learner: &mut dyn Learner, rng: &mut Rng, events: &mut Vec<Event>) {
        // No draw for the islands' turn when there are none: a run without
        // islands draws what it always did.
        let island = if self.islands.is_empty() { None } else { self.islands.pick_by_share(rng.random()) };
        let mode = match island {
            Some(k) => {
                self.islands.sample(k, &self.goal_space, rng, &mut self.goal);
                Mode::Island
            }
            None => {
                self.goal_space.sample_into(rng, &mut self.goal);
                Mode::Random
            }
        };
        self.attempt(learner, mode, rng, events);
    }

    fn pursue(&mut self, learner: &mut dyn Learner, goal: &[f64], rng: &mut Rng, events: &mut Vec<Event>) {
        self.goal.clear();
        self.goal.extend_from_slice(goal);
        self.attempt(learner, Mode::Social, rng, events);
    }

    fn open_island(&mut self, center: &[f64], step: u64, events: &mut Vec<Event>) -> Result<(), Unsupported> {
        events.push(Event::island_opened(self.islands.open(center, step)));
        Ok(())
    }

    fn remove_island(&mut self, id: u32) -> Result<bool, Unsupported> {
        Ok(self.islands.remove(id))
    }

    fn islands(&self) -> Option<&Islands> {
        Some(&self.islands)
    }
}
