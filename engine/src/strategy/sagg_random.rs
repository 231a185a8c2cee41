//! SAGG-Random (§2.4.3): goals uniform in S', the same lower level as SAGG-RIAC.

use serde::{Deserialize, Serialize};

use super::{Strategy, StrategyKind, attempt_goal};
use crate::Rng;
use crate::event::Event;
use crate::goal_selection::Mode;
use crate::learner::{Attempt, Learner};
use crate::space::Bounds;

#[derive(Serialize, Deserialize)]
pub struct SaggRandom {
    goal_space: Bounds,
    goal: Vec<f64>,
    attempts: Vec<Attempt>,
}

impl SaggRandom {
    pub fn new(goal_space: Bounds) -> Self {
        Self { goal_space, goal: Vec::new(), attempts: Vec::new() }
    }
}

impl Strategy for SaggRandom {
    fn kind(&self) -> StrategyKind {
        StrategyKind::SaggRandom
    }

    fn explore(&mut self, learner: &mut dyn Learner, rng: &mut Rng, events: &mut Vec<Event>) {
        self.goal_space.sample_into(rng, &mut self.goal);
        attempt_goal(learner, &self.goal, Mode::Random, None, rng, events, &mut self.attempts, |_, _| None);
    }
}
