//! IAC, Intelligent Adaptive Curiosity (§1.2; Oudeyer, Kaplan & Hafner 2007,
//! *Intrinsic Motivation Systems for Autonomous Mental Development*, IEEE
//! Trans. Evol. Comput. 11(2), "the paper" below): the robot acts where its
//! predictions of the consequences of its actions improve fastest.
//!
//! The sensorimotor space SM(t) is cut into **regions**, each with its
//! **exemplars** (SM(t), S(t+1)) and its **expert**, which predicts S(t+1)
//! from SM(t). Here SM(t) is the motor vector M(t) alone: every action of
//! the playground starts from the same rest posture, so the sensory context
//! S(t) carries nothing. The experts are the learner's memory: the paper's
//! expert "is the set of exemplars" with nearest-neighbour prediction, and
//! the learner predicts from the nearest stored command, which for a query
//! inside a region is nearly always one of the region's own exemplars (one
//! memory rather than a copy per region; see [`crate::learner::synergy`]).
//!
//! Each step:
//! 1. `candidates` motor commands are drawn uniformly; each falls in a region;
//! 2. with probability 1 − ε the one whose region has the highest **learning
//!    progress** is done, else a random one (ε-greedy);
//! 3. the expert's prediction error e is filed in that region, with the
//!    exemplar; a region holding more than C1 exemplars **splits** (C2) at
//!    the cut that minimises the variance of S(t+1) on both sides, weighted
//!    by their sizes; both children inherit the parent's errors.
//!
//! Learning progress (the paper's eqs. 1–2), on a region's own errors
//! e(1) … e(t) in its own time: with ⟨e(t)⟩ the mean of e(t − θ) … e(t),
//! LP(t) = ⟨e(t − τ)⟩ − ⟨e(t)⟩, the decrease of the smoothed error over the
//! last τ exemplars; 0 until the region has θ + τ + 1 errors.

use rand::Rng as _;
use serde::{Deserialize, Serialize};

use super::{Strategy, StrategyKind, Unsupported};
use crate::Rng;
use crate::config::ConfigError;
use crate::event::{Event, TreeSpace};
use crate::goal_selection::Mode;
use crate::learner::Learner;
use crate::region_tree::RegionId;
use crate::social::{Demonstrator, MimicryParams};
use crate::space::Bounds;

/// IAC's parameters, with the paper's values as defaults.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IacParams {
    /// C1: a region splits once it holds more than this many exemplars. The
    /// paper's value is lost from its text's formulas; it works with
    /// regions of 250 exemplars throughout (training times "with 250
    /// examples", "250 distance computations" per look-up).
    pub c1: usize,
    /// Whether regions split at all; false is the baseline "IAC without its
    /// split": one region, so learning progress cannot tell activities apart.
    pub split: bool,
    /// τ: the delay over which learning progress compares the smoothed
    /// error, in the region's own steps ("typically equal to 15").
    pub tau: usize,
    /// θ: the smoothing window of the mean error ("typically equal to 25").
    pub theta: usize,
    /// ε: the probability of a random action ("typically 0.35"; 1 makes
    /// the baseline of random action choice).
    pub epsilon: f64,
    /// Candidate actions drawn per step. The paper draws "a sample of
    /// candidate actions" without a number; 50 lets a region holding 2 % of
    /// the space be offered at each step with probability 0.64.
    pub candidates: usize,
}

impl Default for IacParams {
    fn default() -> Self {
        Self { c1: 250, split: true, tau: 15, theta: 25, epsilon: 0.35, candidates: 50 }
    }
}

impl IacParams {
    /// Checks every field; the error names the first bad one, below `iac`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let limit = crate::config::limits::REGION_SAMPLES;
        for (field, v, min) in [("c1", self.c1, 2), ("tau", self.tau, 1), ("theta", self.theta, 0), ("candidates", self.candidates, 1)] {
            if !(min..=limit).contains(&v) {
                return Err(ConfigError::new(field, format!("{v} must be between {min} and {limit}")));
            }
        }
        if !(0.0..=1.0).contains(&self.epsilon) {
            return Err(ConfigError::new("epsilon", format!("{} must be a probability in [0, 1]", self.epsilon)));
        }
        Ok(())
    }
}

/// A region of SM(t): a box, and while it is a leaf its exemplars and errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Region {
    pub bounds: Bounds,
    pub parent: Option<RegionId>,
    /// The step of the split that made the region (0 for the root).
    pub created_at: u64,
    /// The step of its own split, once split.
    pub split_at: Option<u64>,
    /// The cut (dimension, value) and the children below and above it, once split.
    pub split: Option<(usize, f64, [RegionId; 2])>,
    /// Exemplars' SM(t), one after the other.
    points: Vec<f64>,
    /// Exemplars' S(t+1), in the same order.
    outcomes: Vec<f64>,
    /// Prediction errors in the region's own time (inherited ones first).
    errors: Vec<f64>,
}

impl Region {
    fn new(bounds: Bounds, parent: Option<RegionId>, created_at: u64) -> Self {
        Self { bounds, parent, created_at, split_at: None, split: None, points: Vec::new(), outcomes: Vec::new(), errors: Vec::new() }
    }

    pub fn is_leaf(&self) -> bool {
        self.split.is_none()
    }

    /// Exemplars held (0 once split: they went to the children).
    pub fn len(&self) -> usize {
        self.points.len() / self.bounds.dims().max(1)
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    pub fn errors(&self) -> &[f64] {
        &self.errors
    }

    /// The mean of the prediction errors it holds, inherited ones included.
    pub fn mean_error(&self) -> Option<f64> {
        (!self.errors.is_empty()).then(|| self.errors.iter().sum::<f64>() / self.errors.len() as f64)
    }
}

/// The mean of `errors[t − θ ..= t]` (fewer at the start): ⟨e(t)⟩.
fn smoothed(errors: &[f64], t: usize, theta: usize) -> f64 {
    let window = &errors[t.saturating_sub(theta)..=t];
    window.iter().sum::<f64>() / window.len() as f64
}

/// LP = ⟨e(t − τ)⟩ − ⟨e(t)⟩ at the last error t; 0 with fewer than θ + τ + 1 errors.
pub fn learning_progress(errors: &[f64], tau: usize, theta: usize) -> f64 {
    let n = errors.len();
    if n < theta + tau + 1 {
        return 0.0;
    }
    let t = n - 1;
    smoothed(errors, t - tau, theta) - smoothed(errors, t, theta)
}

/// C2: the cut (dimension, value) of `points` (rows of `dims`) that minimises
/// the size-weighted variance of `outcomes` (rows of `outcome_dims`) on its
/// two sides — the sum of squared deviations from each side's mean. Cuts
/// lie halfway between consecutive distinct values; of equal costs the
/// most even cut wins (a region whose outcomes are all the same, where
/// every cut costs 0, is halved rather than shaved). None when no
/// dimension has two distinct values.
pub fn best_cut(points: &[f64], dims: usize, outcomes: &[f64], outcome_dims: usize) -> Option<(usize, f64)> {
    let n = points.len() / dims;
    let mut order: Vec<usize> = (0..n).collect();
    let total: Vec<f64> = (0..outcome_dims).map(|j| (0..n).map(|i| outcomes[i * outcome_dims + j]).sum()).collect();
    let total2: f64 = outcomes.iter().map(|v| v * v).sum();
    let mut best: Option<(f64, usize, usize, f64)> = None; // (cost, imbalance, dim, cut)
    let mut sum = vec![0.0; outcome_dims];
    for d in 0..dims {
        order.sort_by(|&a, &b| points[a * dims + d].total_cmp(&points[b * dims + d]));
        sum.iter_mut().for_each(|s| *s = 0.0);
        let mut sum2 = 0.0;
        for k in 0..n.saturating_sub(1) {
            let i = order[k];
            let row = &outcomes[i * outcome_dims..(i + 1) * outcome_dims];
            for (s, v) in sum.iter_mut().zip(row) {
                *s += v;
            }
            sum2 += row.iter().map(|v| v * v).sum::<f64>();
            let (lo, hi) = (points[i * dims + d], points[order[k + 1] * dims + d]);
            if lo == hi {
                continue;
            }
            let (n1, n2) = ((k + 1) as f64, (n - k - 1) as f64);
            let below: f64 = sum.iter().map(|s| s * s).sum::<f64>() / n1;
            let above: f64 = sum.iter().zip(&total).map(|(s, t)| (t - s) * (t - s)).sum::<f64>() / n2;
            // SSE₁ + SSE₂ = Σv² − (Σ₁v)²/n₁ − (Σ₂v)²/n₂.
            let cost = (sum2 - below) + ((total2 - sum2) - above);
            let imbalance = (2 * (k + 1)).abs_diff(n);
            let better = match best {
                None => true,
                Some((c, im, ..)) => cost < c - 1e-12 * (1.0 + c.abs()) || (cost <= c + 1e-12 * (1.0 + c.abs()) && imbalance < im),
            };
            if better {
                best = Some((cost, imbalance, d, (lo + hi) / 2.0));
            }
        }
    }
    best.map(|(_, _, d, cut)| (d, cut))
}

#[derive(Serialize, Deserialize)]
pub struct Iac {
    params: IacParams,
    regions: Vec<Region>,
    space: Bounds,
    outcome_dims: usize,
    candidates: Vec<f64>,
    /// One candidate as it is drawn (scratch).
    draw: Vec<f64>,
}

impl Iac {
    /// IAC over the motor space `space`, predicting outcomes of `outcome_dims` numbers.
    pub fn new(space: Bounds, outcome_dims: usize, params: IacParams) -> Self {
        Self { regions: vec![Region::new(space.clone(), None, 0)], space, outcome_dims, params, candidates: Vec::new(), draw: Vec::new() }
    }

    pub fn params(&self) -> IacParams {
        self.params
    }

    /// SM(t): the box the root region covers.
    pub fn space(&self) -> &Bounds {
        &self.space
    }

    /// Every region, the root first; a region's children come after it.
    pub fn regions(&self) -> &[Region] {
        &self.regions
    }

    /// The leaves (regions not split), with their ids.
    pub fn leaves(&self) -> impl Iterator<Item = (RegionId, &Region)> {
        self.regions.iter().enumerate().filter(|(_, r)| r.is_leaf())
    }

    /// The leaf whose box holds `point` (below a cut goes to the first child).
    pub fn leaf_of(&self, point: &[f64]) -> RegionId {
        let mut id = 0;
        while let Some((d, cut, [lo, hi])) = self.regions[id].split {
            id = if point[d] < cut { lo } else { hi };
        }
        id
    }

    /// The learning progress of region `id` now.
    pub fn progress(&self, id: RegionId) -> f64 {
        learning_progress(&self.regions[id].errors, self.params.tau, self.params.theta)
    }

    /// Files an exemplar and its prediction error in its leaf; splits the
    /// leaf (C1, C2) when it holds too many. Returns the leaf and the split.
    pub fn add(&mut self, point: &[f64], outcome: &[f64], error: f64, step: u64, events: &mut Vec<Event>) -> RegionId {
        let id = self.leaf_of(point);
        let r = &mut self.regions[id];
        r.points.extend_from_slice(point);
        r.outcomes.extend_from_slice(outcome);
        r.errors.push(error);
        if self.params.split && r.len() > self.params.c1 {
            self.split(id, step, events);
        }
        id
    }

    fn split(&mut self, id: RegionId, step: u64, events: &mut Vec<Event>) {
        let dims = self.space.dims();
        let r = &self.regions[id];
        let Some((d, cut)) = best_cut(&r.points, dims, &r.outcomes, self.outcome_dims) else { return };
        let (lo_box, hi_box) = r.bounds.split(d, cut);
        let children = [self.regions.len(), self.regions.len() + 1];
        let mut lo = Region::new(lo_box, Some(id), step);
        let mut hi = Region::new(hi_box, Some(id), step);
        let r = &mut self.regions[id];
        let (points, outcomes, errors) = (std::mem::take(&mut r.points), std::mem::take(&mut r.outcomes), std::mem::take(&mut r.errors));
        for (p, o) in points.chunks_exact(dims).zip(outcomes.chunks_exact(self.outcome_dims)) {
            let side = if p[d] < cut { &mut lo } else { &mut hi };
            side.points.extend_from_slice(p);
            side.outcomes.extend_from_slice(o);
        }
        // "Both new regions inherit the list of past errors from their parent region."
        lo.errors.clone_from(&errors);
        hi.errors = errors;
        r.split = Some((d, cut, children));
        r.split_at = Some(step);
        self.regions.push(lo);
        self.regions.push(hi);
        events.push(Event::RegionSplit { step, space: TreeSpace::Sensorimotor, parent: id, dim: d, cut, children });
    }

    /// Draws the candidates and picks one: its index and how it was chosen.
    fn choose(&mut self, rng: &mut Rng) -> (usize, Mode) {
        let (n, dims) = (self.params.candidates, self.space.dims());
        self.candidates.clear();
        for _ in 0..n {
            self.space.sample_into(rng, &mut self.draw);
            self.candidates.extend_from_slice(&self.draw);
        }
        if rng.random::<f64>() < self.params.epsilon {
            return (0, Mode::Random);
        }
        let (mut best, mut high, mut low) = (0, f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..n {
            let lp = self.progress(self.leaf_of(&self.candidates[i * dims..(i + 1) * dims]));
            low = low.min(lp);
            if lp > high {
                (best, high) = (i, lp);
            }
        }
        // Every candidate's region promising the same: the choice is blind.
        (best, if high == low { Mode::Uniform } else { Mode::Interest })
    }
}

impl Strategy for Iac {
    fn kind(&self) -> StrategyKind {
        StrategyKind::Iac
    }

    fn explore(&mut self, learner: &mut dyn Learner, rng: &mut Rng, events: &mut Vec<Event>) {
        let (i, mode) = self.choose(rng);
        let dims = self.space.dims();
        let command = self.candidates[i * dims..(i + 1) * dims].to_vec();
        self.act(learner, command, mode, rng, events);
    }

    /// A demonstrated action and its mimicry: each predicted, done and
    /// filed as IAC's own are, logged as social.
    fn demonstrate(&mut self, learner: &mut dyn Learner, command: &[f64], mimicry: &MimicryParams, by: Demonstrator, rng: &mut Rng, events: &mut Vec<Event>) {
        crate::social::mimic(learner, command, mimicry, by, rng, events, |l, c, rng, events| self.act(l, c.to_vec(), Mode::Social, rng, events));
    }

    fn set_iac_params(&mut self, params: IacParams) -> Result<(), Unsupported> {
        self.params = params;
        Ok(())
    }

    fn iac(&self) -> Option<&Iac> {
        Some(self)
    }
}

impl Iac {
    /// Does `command`, files the exemplar and its prediction error, reports
    /// the action; the outcome, or None once the budget is spent.
    fn act(&mut self, learner: &mut dyn Learner, command: Vec<f64>, mode: Mode, rng: &mut Rng, events: &mut Vec<Event>) -> Option<Vec<f64>> {
        let error = learner.babble(&command, true, rng)?;
        let outcome = learner.outcome();
        let step = learner.steps();
        let at = events.len();
        let region = self.add(&command, &outcome, error, step, events);
        // The action before the split it caused.
        events.insert(at, Event::Action { step, command, outcome: outcome.clone(), error, mode, region });
        Some(outcome)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Hand-worked: errors 1, …, 1 (5 of them) then 0, …: with θ = 1, τ = 2,
    /// ⟨e⟩ at the last step is 0 and two steps earlier the mean of (1, 0).
    #[test]
    fn learning_progress_is_the_decrease_of_the_smoothed_error() {
        let errors = [1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
        // t = 7: ⟨e(7)⟩ = (0 + 0)/2 = 0; ⟨e(5)⟩ = (1 + 0)/2 = 0.5.
        assert_eq!(learning_progress(&errors, 2, 1), 0.5);
        // Rising errors: negative progress. (θ = 0: no smoothing.)
        assert!((learning_progress(&[0.0, 0.0, 0.2, 0.6], 1, 0) + 0.4).abs() < 1e-12);
        // Too few errors for θ + τ + 1 = 4.
        assert_eq!(learning_progress(&[1.0, 0.0, 0.0], 2, 1), 0.0);
        // The paper's τ = 15, θ = 25 on a linear decrease of 0.01 per step:
        // ⟨e(t − 15)⟩ − ⟨e(t)⟩ = 15 × 0.01.
        let errors: Vec<f64> = (0..100).map(|i| 1.0 - 0.01 * i as f64).collect();
        assert!((learning_progress(&errors, 15, 25) - 0.15).abs() < 1e-12);
    }

    /// Outcomes 0 below x = 0.3 and 1 above, whatever y: the cut that removes
    /// all variance is x between 0.2 and 0.4.
    #[test]
    fn c2_cuts_where_the_outcome_changes() {
        let points = [0.1, 0.9, 0.2, 0.1, 0.4, 0.5, 0.8, 0.3, 0.6, 0.7];
        let outcomes = [0.0, 0.0, 1.0, 1.0, 1.0];
        assert_eq!(best_cut(&points, 2, &outcomes, 1), Some((0, 0.30000000000000004)));
        // With x constant, along y (0.1, 0.3, 0.5, 0.7, 0.9 with outcomes
        // 0, 1, 1, 1, 0) the costs are 0 + 0.75, 0.5 + 0.667, 0.667 + 0.5 and
        // 0.75 + 0: the first and last tie, equally uneven, and the first stays.
        let flat = [0.5, 0.9, 0.5, 0.1, 0.5, 0.5, 0.5, 0.3, 0.5, 0.7];
        assert_eq!(best_cut(&flat, 2, &outcomes, 1), Some((1, 0.2)));
        // Constant outcomes: every cut costs 0, the even one is kept.
        let line = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(best_cut(&line, 1, &[7.0; 6], 1), Some((0, 2.5)));
        assert_eq!(best_cut(&[1.0, 1.0, 1.0], 1, &[0.0, 1.0, 0.0], 1), None);
    }

    /// A region over C1 exemplars splits at C2's cut; its exemplars go to the
    /// side they lie on and both children inherit its errors.
    #[test]
    fn a_full_region_splits_and_its_children_inherit_its_errors() {
        let params = IacParams { c1: 4, ..IacParams::default() };
        let mut iac = Iac::new(Bounds::new(vec![[0.0, 1.0]; 2]), 1, params);
        let mut events = Vec::new();
        for (i, x) in [0.1, 0.2, 0.7, 0.8, 0.9].into_iter().enumerate() {
            iac.add(&[x, 0.5], &[if x < 0.5 { 0.0 } else { 1.0 }], i as f64, i as u64, &mut events);
        }
        assert_eq!(events.len(), 1);
        let Event::RegionSplit { parent: 0, dim: 0, cut, children: [1, 2], .. } = events[0] else { panic!("{events:?}") };
        assert!((cut - 0.45).abs() < 1e-12);
        assert_eq!((iac.regions()[1].len(), iac.regions()[2].len(), iac.regions()[0].len()), (2, 3, 0));
        assert_eq!(iac.regions()[1].errors(), [0.0, 1.0, 2.0, 3.0, 4.0]);
        assert_eq!(iac.regions()[2].errors(), iac.regions()[1].errors());
        assert_eq!((iac.leaf_of(&[0.3, 0.0]), iac.leaf_of(&[0.6, 1.0])), (1, 2));
        // The fifth exemplar (step 4) made the split.
        assert_eq!((iac.regions()[0].split_at, iac.regions()[1].created_at, iac.regions()[2].split_at), (Some(4), 4, None));
        assert_eq!(iac.regions()[1].mean_error(), Some(2.0));
        // Without the split, one region whatever the count.
        let mut flat = Iac::new(Bounds::new(vec![[0.0, 1.0]; 2]), 1, IacParams { split: false, ..params });
        for i in 0..50 {
            flat.add(&[i as f64 / 50.0, 0.5], &[(i % 2) as f64], 0.0, i, &mut events);
        }
        assert_eq!(flat.regions().len(), 1);
    }

    /// ε-greedy: with every region's progress equal, the greedy choice is the
    /// first candidate; the random ones come at rate ε.
    #[test]
    fn epsilon_greedy_takes_random_actions_at_rate_epsilon() {
        let mut iac = Iac::new(Bounds::new(vec![[0.0, 1.0]; 2]), 1, IacParams { epsilon: 0.35, ..IacParams::default() });
        let mut rng = Rng::seed_from_u64(7);
        let n = 20_000;
        let random = (0..n).filter(|_| iac.choose(&mut rng).1 == Mode::Random).count();
        let rate = random as f64 / n as f64;
        // σ = √(0.35·0.65/20000) ≈ 0.0034: within 4σ.
        assert!((rate - 0.35).abs() < 0.014, "{rate}");
    }

    /// Greedy choices go to the region of highest progress.
    #[test]
    fn the_greedy_choice_is_in_the_region_of_highest_progress() {
        let params = IacParams { c1: 4, epsilon: 0.0, tau: 1, theta: 0, ..IacParams::default() };
        let mut iac = Iac::new(Bounds::new(vec![[0.0, 1.0]; 2]), 1, params);
        let mut events = Vec::new();
        for x in [0.1, 0.2, 0.7, 0.8, 0.9] {
            iac.add(&[x, 0.5], &[if x < 0.5 { 0.0 } else { 1.0 }], 1.0, 0, &mut events);
        }
        // Region 1 (x < 0.45) learns (its error falls), region 2 does not.
        iac.add(&[0.1, 0.1], &[0.0], 0.2, 0, &mut events);
        iac.add(&[0.9, 0.1], &[1.0], 1.0, 0, &mut events);
        assert!(iac.progress(1) > iac.progress(2));
        let mut rng = Rng::seed_from_u64(3);
        for _ in 0..200 {
            let (i, mode) = iac.choose(&mut rng);
            assert_eq!(mode, Mode::Interest);
            assert_eq!(iac.leaf_of(&iac.candidates[2 * i..2 * i + 2]), 1);
        }
    }
}
