//! ACTUATOR-Random (§2.4.3): small random motor commands.

use serde::{Deserialize, Serialize};

use super::{Strategy, StrategyKind};
use crate::Rng;
use crate::event::Event;
use crate::learner::{Learner, MotorSpace};
use crate::space::uniform;

#[derive(Serialize, Deserialize)]
pub struct ActuatorRandom {
    space: MotorSpace,
    command: Vec<f64>,
}

impl ActuatorRandom {
    pub fn new(space: MotorSpace) -> Self {
        Self { space, command: Vec::new() }
    }
}

impl Strategy for ActuatorRandom {
    fn kind(&self) -> StrategyKind {
        StrategyKind::ActuatorRandom
    }

    fn explore(&mut self, learner: &mut dyn Learner, rng: &mut Rng, _events: &mut Vec<Event>) {
        let command_box = &self.space.bounds.intervals()[self.space.context_dims..];
        self.command.clear();
        self.command.extend(command_box.iter().map(|&[lo, hi]| uniform(rng, lo, hi)));
        learner.babble(&self.command, false, rng);
    }
}
