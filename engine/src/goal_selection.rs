//! Goal self-generation over a region tree: the three modes of §2.2.4 (eq. 3).

use rand::Rng as _;
use serde::{Deserialize, Serialize};

use crate::Rng;
use crate::region_tree::{RegionId, RegionTree};
use crate::space::Bounds;

/// How a goal was chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// Before two regions exist: uniform in S'.
    Uniform,
    /// Mode 1: a leaf drawn with P ∝ interest − min interest (eq. 3).
    Interest,
    /// Mode 2: uniform in the whole S'.
    Random,
    /// Mode 3: in the leaf of lowest mean competence.
    LowestCompetence,
    /// Given by a person (social guidance, §4).
    Social,
    /// Mode 1 drew an island a person opened (see [`crate::social::island`]),
    /// or SAGG-Random gave it its share.
    Island,
    /// Not a goal-space choice (motor babbling of the ACTUATOR strategies).
    Motor,
}

impl Mode {
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Uniform => "uniform",
            Mode::Interest => "interest",
            Mode::Random => "random",
            Mode::LowestCompetence => "lowest-competence",
            Mode::Social => "social",
            Mode::Island => "island",
            Mode::Motor => "motor",
        }
    }
}

/// p1, p2, p3: the probabilities of the three modes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModeProbabilities {
    pub p1: f64,
    pub p2: f64,
    pub p3: f64,
}

impl Default for ModeProbabilities {
    /// The chapter's 0.7 / 0.2 / 0.1.
    fn default() -> Self {
        Self { p1: 0.7, p2: 0.2, p3: 0.1 }
    }
}

/// Why a set of mode probabilities was refused; names the offending field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModeError {
    #[error("{field} = {value} must be a number in [0, 1]")]
    OutOfRange { field: &'static str, value: f64 },
    #[error("p1 + p2 + p3 = {sum} must be 1 (within 1e-6): set the three together")]
    Sum { sum: f64 },
}

impl ModeProbabilities {
    /// Accepts finite probabilities in [0, 1] that sum to 1 within 1e-6.
    pub fn validate(&self) -> Result<(), ModeError> {
        for (field, value) in [("p1", self.p1), ("p2", self.p2), ("p3", self.p3)] {
            if !(0.0..=1.0).contains(&value) {
                return Err(ModeError::OutOfRange { field, value });
            }
        }
        let sum = self.p1 + self.p2 + self.p3;
        if (sum - 1.0).abs() > 1e-6 {
            return Err(ModeError::Sum { sum });
        }
        Ok(())
    }

    /// Draws a mode; `u` is uniform in [0, 1).
    pub fn pick(&self, u: f64) -> Mode {
        if u < self.p1 {
            Mode::Interest
        } else if u < self.p1 + self.p2 {
            Mode::Random
        } else {
            Mode::LowestCompetence
        }
    }
}

/// Eq. 3: P_n = |interest_n − min_i interest_i| / Σ_i |interest_i − min_i interest_i|,
/// uniform when every interest is the same. Writes one probability per input.
pub fn region_probabilities(interests: &[f64], out: &mut Vec<f64>) {
    out.clear();
    let min = interests.iter().copied().fold(f64::INFINITY, f64::min);
    out.extend(interests.iter().map(|i| (i - min).abs()));
    let total: f64 = out.iter().sum();
    if total > 0.0 {
        out.iter_mut().for_each(|p| *p /= total);
    } else {
        let uniform = 1.0 / interests.len() as f64;
        out.iter_mut().for_each(|p| *p = uniform);
    }
}

/// Index drawn from a discrete distribution (`weights` sum to 1) with `u` in [0, 1).
pub fn draw_index(weights: &[f64], u: f64) -> usize {
    let mut acc = 0.0;
    for (i, w) in weights.iter().enumerate() {
        acc += w;
        if u < acc {
            return i;
        }
    }
    // Rounding left u just above the total: the last non-zero weight.
    weights.iter().rposition(|&w| w > 0.0).unwrap_or(0)
}

/// A goal, how it was chosen and the leaf it falls in.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalChoice {
    pub mode: Mode,
    pub region: RegionId,
    /// Mode 1 drew the island of this index among those given to
    /// [`GoalSelector::choose_among`]: the caller draws the goal in it (and
    /// `region` is 0 until it does).
    pub island: Option<usize>,
}

/// The goal generator of SAGG-RIAC; holds only scratch buffers besides the modes,
/// so choosing a goal does not allocate.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct GoalSelector {
    pub modes: ModeProbabilities,
    interests: Vec<f64>,
    probabilities: Vec<f64>,
    candidates: Vec<RegionId>,
}

impl GoalSelector {
    pub fn new(modes: ModeProbabilities) -> Self {
        Self { modes, ..Self::default() }
    }

    /// Chooses the next goal into `goal`.
    pub fn choose(&mut self, tree: &RegionTree, rng: &mut Rng, goal: &mut Vec<f64>) -> GoalChoice {
        self.choose_within(tree, &WholeSpace, rng, goal)
    }

    /// Chooses the next goal inside `domain` (McSAGG-RIAC's goal-space
    /// constraint): the modes only consider leaves that meet the domain, and
    /// the goal is drawn uniformly in leaf ∩ domain. With [`WholeSpace`] this is
    /// SAGG-RIAC's choice, random draws included.
    pub fn choose_within(&mut self, tree: &RegionTree, domain: &impl GoalDomain, rng: &mut Rng, goal: &mut Vec<f64>) -> GoalChoice {
        self.choose_among(tree, domain, &[], rng, goal)
    }

    /// [`Self::choose_within`] with islands of interests `islands` competing
    /// with the leaves in mode 1 (eq. 3 over both). When it draws an island
    /// the goal is left to the caller ([`GoalChoice::island`]). With no
    /// islands it draws exactly what [`Self::choose_within`] does.
    pub fn choose_among(&mut self, tree: &RegionTree, domain: &impl GoalDomain, islands: &[f64], rng: &mut Rng, goal: &mut Vec<f64>) -> GoalChoice {
        self.candidates.clear();
        self.candidates.extend(tree.leaves().iter().copied().filter(|&l| domain.meets(&tree.region(l).bounds)));
        let leaves = &self.candidates;
        let regions = tree.leaves().len() + islands.len();
        let mode = if regions < 2 || leaves.len() + islands.len() == 0 { Mode::Uniform } else { self.modes.pick(rng.random()) };
        let region = match mode {
            Mode::Interest => {
                self.interests.clear();
                self.interests.extend(leaves.iter().map(|&l| tree.region(l).interest()));
                self.interests.extend_from_slice(islands);
                region_probabilities(&self.interests, &mut self.probabilities);
                let k = draw_index(&self.probabilities, rng.random());
                if k >= leaves.len() {
                    return GoalChoice { mode: Mode::Island, region: 0, island: Some(k - leaves.len()) };
                }
                leaves[k]
            }
            Mode::LowestCompetence if !leaves.is_empty() => lowest_mean_of(tree, leaves),
            _ => {
                domain.sample_in(tree.space(), rng, goal);
                return GoalChoice { mode, region: tree.leaf_of(goal), island: None };
            }
        };
        domain.sample_in(&tree.region(region).bounds, rng, goal);
        GoalChoice { mode, region, island: None }
    }
}

/// Where goals may be drawn: the whole of S' for SAGG-RIAC, a union of
/// growing spheres for McSAGG-RIAC (eq. 8).
pub trait GoalDomain {
    /// Whether the box holds any point of the domain.
    fn meets(&self, b: &Bounds) -> bool;
    /// Writes a point uniform in `b` ∩ domain into `out`; `b` must meet the domain.
    fn sample_in(&self, b: &Bounds, rng: &mut Rng, out: &mut Vec<f64>);
}

/// No constraint: goals anywhere in the box.
pub struct WholeSpace;

impl GoalDomain for WholeSpace {
    fn meets(&self, _b: &Bounds) -> bool {
        true
    }

    fn sample_in(&self, b: &Bounds, rng: &mut Rng, out: &mut Vec<f64>) {
        b.sample_into(rng, out);
    }
}

/// The leaf of lowest mean value among those that have samples (first on ties);
/// the first leaf when none has any.
pub fn lowest_mean(tree: &RegionTree) -> RegionId {
    lowest_mean_of(tree, tree.leaves())
}

/// [`lowest_mean`] among `leaves` (non-empty).
fn lowest_mean_of(tree: &RegionTree, leaves: &[RegionId]) -> RegionId {
    let mut best: Option<(RegionId, f64)> = None;
    for &l in leaves {
        if let Some(m) = tree.region(l).mean()
            && best.is_none_or(|(_, b)| m < b)
        {
            best = Some((l, m));
        }
    }
    best.map_or(leaves[0], |(l, _)| l)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::region_tree::RegionParams;
    use crate::space::Bounds;
    use rand::SeedableRng;

    #[test]
    fn eq3_by_hand() {
        let mut p = Vec::new();
        // interests 0.1, 0.3, 0.6: minus the min → 0, 0.2, 0.5; total 0.7.
        region_probabilities(&[0.1, 0.3, 0.6], &mut p);
        let expect = [0.0, 0.2 / 0.7, 0.5 / 0.7];
        for (a, b) in p.iter().zip(expect) {
            assert!((a - b).abs() < 1e-12, "{p:?}");
        }
        region_probabilities(&[0.2, 0.2], &mut p);
        assert_eq!(p, vec![0.5, 0.5]);
        assert_eq!(draw_index(&[0.0, 0.25, 0.75], 0.1), 1);
        assert_eq!(draw_index(&[0.0, 0.25, 0.75], 0.3), 2);
        assert_eq!(draw_index(&[0.5, 0.5, 0.0], 0.999_999_999_999_999_9), 1);
    }

    #[test]
    fn validation_names_the_field() {
        let bad = ModeProbabilities { p1: 0.7, p2: 0.2, p3: 0.2 };
        assert!(matches!(bad.validate(), Err(ModeError::Sum { .. })));
        let nan = ModeProbabilities { p1: f64::NAN, p2: 0.2, p3: 0.1 };
        assert_eq!(nan.validate().unwrap_err().to_string().split(' ').next(), Some("p1"));
        let neg = ModeProbabilities { p1: 1.1, p2: -0.1, p3: 0.0 };
        assert!(matches!(neg.validate(), Err(ModeError::OutOfRange { field: "p1", .. })));
        assert!(ModeProbabilities::default().validate().is_ok());
    }

    /// Mode frequencies over many draws match p1/p2/p3, and within each mode the
    /// leaf frequencies match what the mode prescribes: eq. 3 for mode 1, volume
    /// for mode 2, the lowest-mean leaf for mode 3.
    #[test]
    fn mode_and_region_frequencies() {
        let space = Bounds::new(vec![[0.0, 10.0]]);
        let mut tree = RegionTree::new(space.clone(), RegionParams { g_max: 4, zeta: 4, candidate_cuts: 0, ..Default::default() });
        // The split of the region-tree test: cut at 5, left improving, right flat.
        for (x, v) in [(1.0, -1.0), (9.0, -0.5), (2.0, -0.8), (8.0, -0.5), (1.5, -0.1), (6.0, -1.0)] {
            tree.add(&[x], v, 0);
        }
        let [left, right] = [1, 2];
        assert_eq!(tree.leaves(), &[left, right]);
        // Interests: left [-1, -0.8, -0.1] → 0.35, right [-0.5, -0.5, -1] → 0.25, so eq. 3
        // gives the left leaf all of mode 1. Means: right -2/3 < left -1.9/3: mode 3 → right.
        let modes = ModeProbabilities { p1: 0.5, p2: 0.3, p3: 0.2 };
        let mut sel = GoalSelector::new(modes);
        let mut rng = Rng::seed_from_u64(7);
        let mut goal = Vec::new();
        let n = 100_000;
        let mut counts = std::collections::HashMap::<(Mode, usize), usize>::new();
        for _ in 0..n {
            let c = sel.choose(&tree, &mut rng, &mut goal);
            assert_eq!(tree.leaf_of(&goal), c.region);
            assert!(tree.region(c.region).bounds.contains(&goal));
            *counts.entry((c.mode, c.region)).or_default() += 1;
        }
        let f = |m, r| counts.get(&(m, r)).copied().unwrap_or(0) as f64 / n as f64;
        let mut p = Vec::new();
        let interests: Vec<f64> = [left, right].iter().map(|&l| tree.region(l).interest()).collect();
        assert!((interests[0] - 0.35).abs() < 1e-12 && (interests[1] - 0.25).abs() < 1e-12);
        region_probabilities(&interests, &mut p);
        assert_eq!(p, vec![1.0, 0.0]);
        let lowest = lowest_mean(&tree);
        assert_eq!(lowest, right);
        // 4σ of a binomial proportion at n = 1e5 is at most 0.0064.
        let tol = 0.0064;
        for (k, &leaf) in [left, right].iter().enumerate() {
            let share = tree.region(leaf).bounds.volume() / space.volume();
            assert!((f(Mode::Interest, leaf) - modes.p1 * p[k]).abs() < tol);
            assert!((f(Mode::Random, leaf) - modes.p2 * share).abs() < tol);
            let expect3 = if leaf == lowest { modes.p3 } else { 0.0 };
            assert!((f(Mode::LowestCompetence, leaf) - expect3).abs() < tol);
        }
    }

    #[test]
    fn one_region_means_uniform() {
        let tree = RegionTree::new(Bounds::new(vec![[0.0, 1.0], [0.0, 1.0]]), RegionParams::default());
        let mut sel = GoalSelector::new(ModeProbabilities::default());
        let mut rng = Rng::seed_from_u64(1);
        let mut goal = Vec::new();
        assert_eq!(sel.choose(&tree, &mut rng, &mut goal).mode, Mode::Uniform);
    }
}
