//! SAGG-RIAC (§2.2): goals where competence progresses, over a region tree of S'.

use serde::{Deserialize, Serialize};

use super::{Strategy, StrategyKind, Unsupported, attempt_goal};
use crate::Rng;
use crate::event::{Event, TreeSpace};
use crate::goal_selection::{GoalSelector, Mode, ModeProbabilities};
use crate::learner::{Attempt, Learner};
use crate::region_tree::{RegionParams, RegionTree};
use crate::space::Bounds;

/// SAGG-RIAC's region tree, goal selection and attempts: also the core of
/// [`super::mcsagg_riac::McSaggRiac`], which adds its clock.
#[derive(Serialize, Deserialize)]
pub struct SaggRiac {
    #[serde(with = "crate::region_tree::whole")]
    pub(super) tree: RegionTree,
    pub(super) selector: GoalSelector,
    /// The goal being attempted.
    pub(super) goal: Vec<f64>,
    attempts: Vec<Attempt>,
}

impl SaggRiac {
    pub fn new(goal_space: Bounds, modes: ModeProbabilities, regions: RegionParams) -> Self {
        Self { tree: RegionTree::new(goal_space, regions), selector: GoalSelector::new(modes), goal: Vec::new(), attempts: Vec::new() }
    }

    /// Attempts [`Self::goal`]. Every attempt, sub-goals included, is a
    /// competence measure of the region its (sub-)goal lies in (§2.3.2);
    /// `observe` then sees it too.
    pub(super) fn attempt(
        &mut self,
        learner: &mut dyn Learner,
        mode: Mode,
        region: Option<usize>,
        rng: &mut Rng,
        events: &mut Vec<Event>,
        mut observe: impl FnMut(&Attempt, &mut Vec<Event>),
    ) {
        let tree = &mut self.tree;
        attempt_goal(learner, &self.goal, mode, region, rng, events, &mut self.attempts, |a, events| {
            let leaf = tree.leaf_of(&a.goal);
            if let Some(split) = tree.add(&a.goal, a.competence, a.step) {
                events.push(Event::split(TreeSpace::Goal, leaf, split));
            }
            observe(a, events);
            Some(leaf)
        });
    }

    /// Makes `goal` the one to attempt; returns its region.
    pub(super) fn set_goal(&mut self, goal: &[f64]) -> usize {
        self.goal.clear();
        self.goal.extend_from_slice(goal);
        self.tree.leaf_of(goal)
    }
}

impl Strategy for SaggRiac {
    fn kind(&self) -> StrategyKind {
        StrategyKind::SaggRiac
    }

    fn explore(&mut self, learner: &mut dyn Learner, rng: &mut Rng, events: &mut Vec<Event>) {
        let choice = self.selector.choose(&self.tree, rng, &mut self.goal);
        self.attempt(learner, choice.mode, Some(choice.region), rng, events, |_, _| {});
    }

    fn pursue(&mut self, learner: &mut dyn Learner, goal: &[f64], rng: &mut Rng, events: &mut Vec<Event>) {
        let region = self.set_goal(goal);
        self.attempt(learner, Mode::Social, Some(region), rng, events, |_, _| {});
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
