//! SAGG-RIAC (§2.2): goals where competence progresses, over a region tree of S'.

use serde::{Deserialize, Serialize};

use super::{Strategy, StrategyKind, Unsupported, attempt_goal};
use crate::Rng;
use crate::event::{Event, TreeSpace};
use crate::goal_selection::{GoalSelector, Mode, ModeProbabilities};
use crate::learner::{Attempt, Learner};
use crate::region_tree::{RegionParams, RegionTree};
use crate::space::Bounds;

#[derive(Serialize, Deserialize)]
pub struct SaggRiac {
    #[serde(with = "crate::region_tree::whole")]
    tree: RegionTree,
    selector: GoalSelector,
    goal: Vec<f64>,
    attempts: Vec<Attempt>,
}

impl SaggRiac {
    pub fn new(goal_space: Bounds, modes: ModeProbabilities, regions: RegionParams) -> Self {
        Self { tree: RegionTree::new(goal_space, regions), selector: GoalSelector::new(modes), goal: Vec::new(), attempts: Vec::new() }
    }

    fn run(&mut self, learner: &mut dyn Learner, mode: Mode, region: Option<usize>, rng: &mut Rng, events: &mut Vec<Event>) {
        let tree = &mut self.tree;
        attempt_goal(learner, &self.goal, mode, region, rng, events, &mut self.attempts, |a, events| {
            // Every attempt, sub-goals included, is a competence measure of the
            // region its (sub-)goal lies in (§2.3.2).
            let leaf = tree.leaf_of(&a.goal);
            if let Some(split) = tree.add(&a.goal, a.competence, a.step) {
                events.push(Event::split(TreeSpace::Goal, leaf, split));
            }
            Some(leaf)
        });
    }
}

impl Strategy for SaggRiac {
    fn kind(&self) -> StrategyKind {
        StrategyKind::SaggRiac
    }

    fn explore(&mut self, learner: &mut dyn Learner, rng: &mut Rng, events: &mut Vec<Event>) {
        let choice = self.selector.choose(&self.tree, rng, &mut self.goal);
        self.run(learner, choice.mode, Some(choice.region), rng, events);
    }

    fn pursue(&mut self, learner: &mut dyn Learner, goal: &[f64], rng: &mut Rng, events: &mut Vec<Event>) {
        self.goal.clear();
        self.goal.extend_from_slice(goal);
        let region = self.tree.leaf_of(goal);
        self.run(learner, Mode::Social, Some(region), rng, events);
    }

    fn regions(&self) -> Option<&RegionTree> {
        Some(&self.tree)
    }

    fn modes(&self) -> Option<ModeProbabilities> {
        Some(self.selector.modes)
    }

    fn set_modes(&mut self, modes: ModeProbabilities) -> Result<(), Unsupported> {
        self.selector.modes = modes;
        Ok(())
    }

    fn set_region_params(&mut self, params: RegionParams) -> Result<(), Unsupported> {
        self.tree.set_params(params);
        Ok(())
    }
}
