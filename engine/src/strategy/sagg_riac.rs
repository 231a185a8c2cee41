//! SAGG-RIAC (§2.2): goals where competence progresses, over a region tree of S'.

use serde::{Deserialize, Serialize};

use super::{Strategy, StrategyKind, Unsupported, attempt_goal};
use crate::Rng;
use crate::event::{Event, TreeSpace};
use crate::goal_selection::{GoalSelector, Mode, ModeProbabilities};
use crate::learner::{Attempt, Learner};
use crate::region_tree::{RegionParams, RegionTree};
use crate::social::island::{IslandParams, Islands};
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
    /// Islands opened by social goals, competing with the leaves in mode 1
    /// (McSAGG-RIAC, built on this, plants seeds instead and opens none).
    pub(super) islands: Islands,
    #[serde(skip)]
    island_interests: Vec<f64>,
}

impl SaggRiac {
    pub fn new(goal_space: Bounds, modes: ModeProbabilities, regions: RegionParams, islands: IslandParams) -> Self {
        let islands = Islands::new(islands, &goal_space);
        Self {
            tree: RegionTree::new(goal_space, regions),
            selector: GoalSelector::new(modes),
            goal: Vec::new(),
            attempts: Vec::new(),
            islands,
            island_interests: Vec::new(),
        }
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
        let (tree, islands) = (&mut self.tree, &mut self.islands);
        islands.count_goal();
        attempt_goal(learner, &self.goal, mode, region, rng, events, &mut self.attempts, |a, events| {
            islands.observe(&a.goal, a.competence);
            let leaf = tree.leaf_of(&a.goal);
            if let Some(split) = tree.add(&a.goal, a.competence, a.step) {
                events.push(Event::split(TreeSpace::Goal, leaf, split));
            }
            observe(a, events);
            Some((leaf, tree.region(leaf).interest()))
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
        if !self.islands.is_empty() {
            let tree = &self.tree;
            let leaves: Vec<f64> = tree.leaves().iter().map(|&l| tree.region(l).interest()).collect();
            self.islands.interests(tree.params().zeta, &leaves, &mut self.island_interests);
        } else {
            self.island_interests.clear();
        }
        let mut choice = self.selector.choose_among(&self.tree, &crate::goal_selection::WholeSpace, &self.island_interests, rng, &mut self.goal);
        if let Some(k) = choice.island {
            self.islands.sample(k, self.tree.space(), rng, &mut self.goal);
            choice.region = self.tree.leaf_of(&self.goal);
        }
        self.attempt(learner, choice.mode, Some(choice.region), rng, events, |_, _| {});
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
