//! McSAGG-RIAC (§3.1): SAGG-RIAC under maturational constraints. An adaptive
//! clock ψ, fed with the competence of every attempt over the whole goal space,
//! lifts the constraints — the control period, the perception tolerance and
//! the joint ranges the learner obeys, and the spheres goals are drawn in.
//! Which constraints act is the config's `[maturation]` section; with only the
//! goal-space one it is the chapter's "McSAGG-RIAC Out", with only control
//! constraints the control-space variant.
//!
//! ψ moves after each attempt; the learner's constraints change between goals
//! (a goal with its sub-goals runs under one setting).

use serde::{Deserialize, Serialize};

use super::sagg_riac::SaggRiac;
use super::{Strategy, StrategyKind, Unsupported};
use crate::Rng;
use crate::event::Event;
use crate::goal_selection::{Mode, ModeProbabilities};
use crate::learner::Learner;
use crate::maturation::{Maturation, MaturationConfig};
use crate::region_tree::{RegionParams, RegionTree};
use crate::space::Bounds;

#[derive(Serialize, Deserialize)]
pub struct McSaggRiac {
    /// The region tree, goal selection and attempts, as SAGG-RIAC's.
    sagg: SaggRiac,
    maturation: Maturation,
    /// The first seed's event is still to be reported.
    announce_first_seed: bool,
}

impl McSaggRiac {
    /// `rest` is the outcome observed at the rest posture: the first seed.
    pub fn new(
        goal_space: Bounds,
        modes: ModeProbabilities,
        regions: RegionParams,
        maturation: MaturationConfig,
        dofs: usize,
        rest: Vec<f64>,
        budget: u64,
    ) -> Self {
        Self {
            sagg: SaggRiac::new(goal_space, modes, regions, Default::default()),
            maturation: Maturation::new(maturation, dofs, rest, budget),
            announce_first_seed: true,
        }
    }

    pub fn maturation(&self) -> &Maturation {
        &self.maturation
    }

    fn start(&mut self, learner: &mut dyn Learner, events: &mut Vec<Event>) {
        if self.announce_first_seed {
            self.announce_first_seed = false;
            if let (Some(s), Some(r)) = (self.maturation.spheres(), self.maturation.radius()) {
                events.push(Event::SeedAdded { step: learner.steps(), point: s.seeds()[0].point.clone(), radius: r, social: false });
            }
        }
        if self.maturation.config().constrains_control() {
            learner.set_motor_constraints(&self.maturation.motor_constraints());
        }
    }

    /// SAGG-RIAC's attempt, each (sub-)goal's competence also fed to the clock.
    fn run(&mut self, learner: &mut dyn Learner, mode: Mode, region: Option<usize>, rng: &mut Rng, events: &mut Vec<Event>) {
        let maturation = &mut self.maturation;
        self.sagg.attempt(learner, mode, region, rng, events, |a, events| {
            let stage = maturation.observe(a.competence, a.step);
            events.push(Event::Maturation {
                step: a.step,
                psi: maturation.psi(),
                period: maturation.period(),
                tolerance: maturation.tolerance(),
                radius: maturation.radius(),
                ranges: maturation.ranges().map(<[f64]>::to_vec),
                sigma: maturation.sigma(),
            });
            if let Some(s) = stage {
                events.push(Event::stage(a.step, s));
            }
        });
    }
}

impl Strategy for McSaggRiac {
    fn kind(&self) -> StrategyKind {
        StrategyKind::McsaggRiac
    }

    fn explore(&mut self, learner: &mut dyn Learner, rng: &mut Rng, events: &mut Vec<Event>) {
        self.start(learner, events);
        let s = &mut self.sagg;
        let choice = match self.maturation.spheres() {
            Some(spheres) => s.selector.choose_within(&s.tree, spheres, rng, &mut s.goal),
            None => s.selector.choose(&s.tree, rng, &mut s.goal),
        };
        self.run(learner, choice.mode, Some(choice.region), rng, events);
    }

    /// A social goal is attempted as it is, and plants a seed there: a new
    /// sphere of goals that grows with the clock from now on (§4).
    fn pursue(&mut self, learner: &mut dyn Learner, goal: &[f64], rng: &mut Rng, events: &mut Vec<Event>) {
        self.start(learner, events);
        if self.maturation.add_seed(goal) {
            let r = self.maturation.spheres().map_or(0.0, |s| s.radius_of(s.seeds().last().expect("just planted")));
            events.push(Event::SeedAdded { step: learner.steps(), point: goal.to_vec(), radius: r, social: true });
        }
        let region = self.sagg.set_goal(goal);
        self.run(learner, Mode::Social, Some(region), rng, events);
    }

    fn regions(&self) -> Option<&RegionTree> {
        self.sagg.regions()
    }

    fn maturation(&self) -> Option<&Maturation> {
        Some(&self.maturation)
    }

    fn modes(&self) -> Option<ModeProbabilities> {
        self.sagg.modes()
    }

    fn set_modes(&mut self, modes: ModeProbabilities) -> Result<(), Unsupported> {
        self.sagg.set_modes(modes)
    }

    fn set_region_params(&mut self, params: RegionParams) -> Result<(), Unsupported> {
        self.sagg.set_region_params(params)
    }
}
