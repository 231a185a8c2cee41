//! ACTUATOR-RIAC (§2.4.3): R-IAC in the motor space (θ, Δθ), with interest the
//! decrease of the error of the prediction (θ, Δθ) → Δx.
//!
//! The tree partitions (context, command) space. The context (θ) is the arm's
//! state, not a choice, so a command is chosen among the leaves whose box holds
//! the current context, with the three modes of SAGG-RIAC: mode 1 by eq. 3 on
//! those leaves' interests, mode 2 uniform, mode 3 in the one of highest mean
//! prediction error. Each command's point records minus its prediction error,
//! so that "lowest mean value" means "worst predicted" as it does for competence.

use rand::Rng as _;
use serde::{Deserialize, Serialize};

use super::{Strategy, StrategyKind, Unsupported};
use crate::Rng;
use crate::event::{Event, TreeSpace};
use crate::goal_selection::{Mode, ModeProbabilities, draw_index, region_probabilities};
use crate::learner::{Learner, MotorSpace};
use crate::region_tree::{RegionId, RegionParams, RegionTree};
use crate::space::uniform;

#[derive(Serialize, Deserialize)]
pub struct ActuatorRiac {
    context_dims: usize,
    #[serde(with = "crate::region_tree::whole")]
    tree: RegionTree,
    modes: ModeProbabilities,
    point: Vec<f64>,
    candidates: Vec<RegionId>,
    interests: Vec<f64>,
    probabilities: Vec<f64>,
}

impl ActuatorRiac {
    pub fn new(space: MotorSpace, modes: ModeProbabilities, regions: RegionParams) -> Self {
        Self {
            context_dims: space.context_dims,
            tree: RegionTree::new(space.bounds, regions),
            modes,
            point: Vec::new(),
            candidates: Vec::new(),
            interests: Vec::new(),
            probabilities: Vec::new(),
        }
    }

    /// The leaf to draw the next command from, among those at the current context.
    fn choose_leaf(&mut self, rng: &mut Rng) -> Option<RegionId> {
        let c = &self.candidates;
        if c.len() < 2 {
            return c.first().copied();
        }
        match self.modes.pick(rng.random()) {
            Mode::Interest => {
                self.interests.clear();
                self.interests.extend(c.iter().map(|&l| self.tree.region(l).interest()));
                region_probabilities(&self.interests, &mut self.probabilities);
                Some(c[draw_index(&self.probabilities, rng.random())])
            }
            Mode::LowestCompetence => c.iter().filter_map(|&l| self.tree.region(l).mean().map(|m| (l, m))).min_by(|a, b| a.1.total_cmp(&b.1)).map(|(l, _)| l),
            _ => None,
        }
    }
}

impl Strategy for ActuatorRiac {
    fn kind(&self) -> StrategyKind {
        StrategyKind::ActuatorRiac
    }

    fn explore(&mut self, learner: &mut dyn Learner, rng: &mut Rng, events: &mut Vec<Event>) {
        learner.motor_context(&mut self.point);
        self.tree.leaves_at(&self.point, &mut self.candidates);
        let leaf = self.choose_leaf(rng);
        let space = self.tree.space();
        let bounds = leaf.map_or(space, |l| &self.tree.region(l).bounds);
        for d in self.context_dims..space.dims() {
            self.point.push(uniform(rng, bounds.lo(d), bounds.hi(d)));
        }
        let Some(error) = learner.babble(&self.point[self.context_dims..], true, rng) else { return };
        let at = self.tree.leaf_of(&self.point);
        if let Some(split) = self.tree.add(&self.point, -error, learner.steps()) {
            events.push(Event::split(TreeSpace::Motor, at, split));
        }
    }

    fn regions(&self) -> Option<&RegionTree> {
        Some(&self.tree)
    }

    fn modes(&self) -> Option<ModeProbabilities> {
        Some(self.modes)
    }

    fn set_modes(&mut self, modes: ModeProbabilities) -> Result<(), Unsupported> {
        self.modes = modes;
        Ok(())
    }

    fn set_region_params(&mut self, params: RegionParams) -> Result<(), Unsupported> {
        self.tree.set_params(params);
        Ok(())
    }
}
