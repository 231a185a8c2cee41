//! The region tree: a recursive partition of a space into boxes in which the
//! progress of competence (or of prediction) is monitored (§2.2.4, eq. 2).
//!
//! SAGG-RIAC builds one over the goal space S' and records a competence γ per
//! reaching attempt; ACTUATOR-RIAC builds one over the motor space (θ, Δθ) and
//! records minus the prediction error. The tree only sees `(point, value)` pairs
//! in time order, so both use it unchanged.
//!
//! Every region ever created is kept (the dashboard draws the split history and
//! the chapter keeps monitoring all of them): internal regions keep their value
//! history, leaves also keep their points, which the next split needs.

use serde::{Deserialize, Serialize};

use crate::space::Bounds;

/// Parameters of the tree, settable while a run goes on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RegionParams {
    /// g_max: a leaf splits when it holds more than this many samples (§2.4.1: 50).
    pub g_max: usize,
    /// ζ: the sliding window of eq. 2, the most recent samples of a region.
    /// The chapter gives no value for the arm; 20 keeps two halves of 10 within
    /// the ~25 samples each child inherits at a split of g_max = 50.
    pub zeta: usize,
    /// Candidate cuts per dimension when a leaf splits: 0 tries every midpoint
    /// between two consecutive samples; N > 0 tries N cuts evenly spaced across
    /// the box (see [`choose_cut`] for why fewer can be better). Default 7 (cuts
    /// at eighths): on the 15-DOF arm at 60 000 steps, over seeds 1–3, it put
    /// 22–38 % of SAGG-RIAC's goals in the reachable area against 10–22 % for
    /// every midpoint, and ended with a lower test error on each seed.
    pub candidate_cuts: usize,
    /// w ≥ 0 in the split score |R1|·|R2|·(|interest(R1) − interest(R2)| +
    /// w·|mean(R1) − mean(R2)|), both over each side's last ζ values (see
    /// [`choose_cut`]). 0, the default, is the chapter's criterion, under
    /// which a leaf that straddles the edge of the reachable area is not cut
    /// along that edge: the reached side (γ ≈ 0) and the failed side
    /// (γ ≈ min_C) are each uniform, so both have interest 0 and the cut
    /// scores nothing. The arm's SAGG presets set 3 (docs/results/arm.md).
    pub mean_weight: f64,
}

impl Default for RegionParams {
    fn default() -> Self {
        Self { g_max: 50, zeta: 20, candidate_cuts: 7, mean_weight: 0.0 }
    }
}

/// Index of a region in [`RegionTree::regions`]; the root is 0.
pub type RegionId = usize;

/// How a region was cut into its two children.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Split {
    pub dim: usize,
    pub cut: f64,
    /// `[lower, upper]`: samples with `x[dim] < cut` went to `lower`.
    pub children: [RegionId; 2],
    /// The step at which the split happened (the children's creation step).
    pub step: u64,
}

/// One box of the tree, leaf or internal.
#[derive(Clone, Debug, Serialize)]
pub struct Region {
    pub id: RegionId,
    pub parent: Option<RegionId>,
    pub depth: u32,
    pub bounds: Bounds,
    /// The step at which the region was created (0 for the root).
    pub created_at: u64,
    pub split: Option<Split>,
    /// Every value recorded in the region, oldest first (children inherit theirs).
    #[serde(skip)]
    values: Vec<f64>,
    /// The points of those values, flat (`dims` per sample); emptied when split.
    #[serde(skip)]
    points: Vec<f64>,
    /// Cached eq. 2 over `values` with the current ζ.
    interest: f64,
    sum: f64,
}

impl Region {
    pub fn is_leaf(&self) -> bool {
        self.split.is_none()
    }

    /// Number of samples recorded in the region over its life.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The region's values in time order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Interest by eq. 2 (cached; refreshed on every sample and on a change of ζ).
    pub fn interest(&self) -> f64 {
        self.interest
    }

    /// The local competence γ_R of eq. 1: the mean value, `None` when empty.
    pub fn mean(&self) -> Option<f64> {
        (!self.values.is_empty()).then(|| self.sum / self.values.len() as f64)
    }
}

/// Eq. 2: |Σ older half − Σ newer half| of the last ζ values, over ζ.
///
/// With fewer than ζ values the window is what there is; an odd window drops
/// its oldest value so that both halves have the same length h, and the sum is
/// divided by 2h — which is ζ itself for a full window of even ζ. Fewer than two
/// values give 0.
pub fn interest(values: &[f64], zeta: usize) -> f64 {
    let half = zeta.min(values.len()) / 2;
    if half == 0 {
        return 0.0;
    }
    let n = values.len();
    let older: f64 = values[n - 2 * half..n - half].iter().sum();
    let newer: f64 = values[n - half..].iter().sum();
    (older - newer).abs() / (2 * half) as f64
}

/// Mean of a non-empty window (both sides of a candidate cut hold a sample).
fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// The best cut of a leaf's samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CutChoice {
    pub dim: usize,
    pub cut: f64,
    /// |R1|·|R2|·(|interest(R1) − interest(R2)| + w·|mean(R1) − mean(R2)|);
    /// 0 for the fallback cut.
    pub score: f64,
}

/// Chooses the cut of a leaf's samples that maximises
/// |R1|·|R2|·|interest(R1) − interest(R2)| (the R-IAC split criterion), plus
/// `mean_weight`·|R1|·|R2|·|mean(R1) − mean(R2)| when that weight is not 0
/// ([`RegionParams::mean_weight`]: a term that separates reached from failed
/// goals, which the interest alone does not).
///
/// Candidates: every dimension, and on each either every midpoint between two
/// consecutive distinct sample coordinates (`candidate_cuts = 0`; with g_max = 50
/// at most 49 a dimension, each scored in O(ζ)) or `candidate_cuts` cuts evenly
/// spaced across the box. Interest is a noisy statistic of a few values, and the
/// maximum over many candidates picks noise as readily as structure; fewer,
/// evenly spaced candidates trade resolution for robustness. Ties keep the first
/// candidate (lowest dimension, lowest cut), so the choice is deterministic.
/// When no cut separates interests (every score is 0, as in a region where
/// every goal failed the same way), the box is halved along its widest
/// dimension relative to `scale`: unreachable areas keep being split into
/// smaller boxes, as the chapter observes, rather than never.
pub fn choose_cut(points: &[f64], values: &[f64], bounds: &Bounds, scale: &Bounds, zeta: usize, candidate_cuts: usize, mean_weight: f64) -> CutChoice {
    let dims = bounds.dims();
    let n = values.len();
    let mut best: Option<CutChoice> = None;
    let mut order: Vec<usize> = (0..n).collect();
    let mut rank = vec![0usize; n];
    let mut lower = Vec::with_capacity(zeta);
    let mut upper = Vec::with_capacity(zeta);
    let mut cuts: Vec<(usize, f64)> = Vec::new();
    for dim in 0..dims {
        let coord = |i: usize| points[i * dims + dim];
        order.sort_by(|&a, &b| coord(a).total_cmp(&coord(b)).then(a.cmp(&b)));
        for (r, &i) in order.iter().enumerate() {
            rank[i] = r;
        }
        // (samples below the cut, cut)
        cuts.clear();
        if candidate_cuts == 0 {
            for k in 1..n {
                let (a, b) = (coord(order[k - 1]), coord(order[k]));
                if a != b {
                    cuts.push((k, 0.5 * (a + b)));
                }
            }
        } else {
            for i in 1..=candidate_cuts {
                let cut = bounds.lo(dim) + bounds.width(dim) * i as f64 / (candidate_cuts + 1) as f64;
                let k = order.partition_point(|&j| coord(j) < cut);
                if k > 0 && k < n {
                    cuts.push((k, cut));
                }
            }
        }
        for &(k, cut) in &cuts {
            // The last ζ values on each side, collected newest first.
            lower.clear();
            upper.clear();
            for i in (0..n).rev() {
                let side = if rank[i] < k { &mut lower } else { &mut upper };
                if side.len() < zeta {
                    side.push(values[i]);
                }
                if lower.len() == zeta && upper.len() == zeta {
                    break;
                }
            }
            lower.reverse();
            upper.reverse();
            let mut separation = (interest(&lower, zeta) - interest(&upper, zeta)).abs();
            if mean_weight > 0.0 {
                separation += mean_weight * (mean(&lower) - mean(&upper)).abs();
            }
            let score = (k * (n - k)) as f64 * separation;
            if best.is_none_or(|b| score > b.score) {
                best = Some(CutChoice { dim, cut, score });
            }
        }
    }
    match best {
        Some(choice) if choice.score > 0.0 => choice,
        _ => {
            let dim = (0..dims)
                .max_by(|&a, &b| {
                    let ra = bounds.width(a) / scale.width(a);
                    let rb = bounds.width(b) / scale.width(b);
                    // Prefer the lower dimension on ties: max_by keeps the last maximum.
                    ra.total_cmp(&rb).then(b.cmp(&a))
                })
                .unwrap_or(0);
            CutChoice { dim, cut: 0.5 * (bounds.lo(dim) + bounds.hi(dim)), score: 0.0 }
        }
    }
}

/// The region tree over one space.
#[derive(Clone, Debug, Serialize)]
pub struct RegionTree {
    space: Bounds,
    params: RegionParams,
    regions: Vec<Region>,
    /// Ids of the current leaves, in creation order.
    #[serde(skip)]
    leaves: Vec<RegionId>,
}

impl RegionTree {
    pub fn new(space: Bounds, params: RegionParams) -> Self {
        let root = Region {
            id: 0,
            parent: None,
            depth: 0,
            bounds: space.clone(),
            created_at: 0,
            split: None,
            values: Vec::new(),
            points: Vec::new(),
            interest: 0.0,
            sum: 0.0,
        };
        Self { space, params, regions: vec![root], leaves: vec![0] }
    }

    pub fn space(&self) -> &Bounds {
        &self.space
    }

    pub fn params(&self) -> RegionParams {
        self.params
    }

    /// Changes g_max and ζ; interests are recomputed with the new window.
    /// A smaller g_max splits full leaves at their next sample.
    pub fn set_params(&mut self, params: RegionParams) {
        self.params = params;
        for r in &mut self.regions {
            r.interest = interest(&r.values, params.zeta);
        }
    }

    /// Every region ever created; index = [`RegionId`].
    pub fn regions(&self) -> &[Region] {
        &self.regions
    }

    pub fn region(&self, id: RegionId) -> &Region {
        &self.regions[id]
    }

    /// The current leaves, which partition the space.
    pub fn leaves(&self) -> &[RegionId] {
        &self.leaves
    }

    /// The leaf whose box holds `point` (descending the cuts: `x < cut` goes low).
    pub fn leaf_of(&self, point: &[f64]) -> RegionId {
        let mut id = 0;
        while let Some(split) = &self.regions[id].split {
            id = split.children[usize::from(point[split.dim] >= split.cut)];
        }
        id
    }

    /// Leaves whose box may hold a point whose first `context.len()` coordinates
    /// are `context`: the slice of the tree at a given state (ACTUATOR-RIAC picks
    /// a Δθ region among the leaves that contain the current θ).
    pub fn leaves_at(&self, context: &[f64], out: &mut Vec<RegionId>) {
        out.clear();
        let mut stack = vec![0];
        while let Some(id) = stack.pop() {
            match &self.regions[id].split {
                None => out.push(id),
                Some(s) if s.dim < context.len() => stack.push(s.children[usize::from(context[s.dim] >= s.cut)]),
                Some(s) => stack.extend([s.children[1], s.children[0]]),
            }
        }
    }

    /// Records `value` at `point` (reached at `step`) in its leaf and every
    /// ancestor, then splits the leaf if it now holds more than g_max samples.
    /// Returns the split, if one happened.
    pub fn add(&mut self, point: &[f64], value: f64, step: u64) -> Option<Split> {
        debug_assert_eq!(point.len(), self.space.dims());
        let zeta = self.params.zeta;
        let mut id = 0;
        loop {
            let r = &mut self.regions[id];
            r.values.push(value);
            r.sum += value;
            r.interest = interest(&r.values, zeta);
            match &r.split {
                Some(s) => id = s.children[usize::from(point[s.dim] >= s.cut)],
                None => {
                    r.points.extend_from_slice(point);
                    break;
                }
            }
        }
        (self.regions[id].values.len() > self.params.g_max).then(|| self.split(id, step))
    }

    fn split(&mut self, id: RegionId, step: u64) -> Split {
        let dims = self.space.dims();
        let zeta = self.params.zeta;
        let parent = &mut self.regions[id];
        let choice = choose_cut(&parent.points, &parent.values, &parent.bounds, &self.space, zeta, self.params.candidate_cuts, self.params.mean_weight);
        let points = std::mem::take(&mut parent.points);
        let (lower_box, upper_box) = parent.bounds.split(choice.dim, choice.cut);
        let depth = parent.depth + 1;
        let first = self.regions.len();
        let children = [first, first + 1];
        for (k, bounds) in [lower_box, upper_box].into_iter().enumerate() {
            let (mut values, mut pts) = (Vec::new(), Vec::new());
            for (i, p) in points.chunks_exact(dims).enumerate() {
                if usize::from(p[choice.dim] >= choice.cut) == k {
                    values.push(self.regions[id].values[i]);
                    pts.extend_from_slice(p);
                }
            }
            self.regions.push(Region {
                id: first + k,
                parent: Some(id),
                depth,
                bounds,
                created_at: step,
                split: None,
                interest: interest(&values, zeta),
                sum: values.iter().sum(),
                values,
                points: pts,
            });
        }
        let split = Split { dim: choice.dim, cut: choice.cut, children, step };
        self.regions[id].split = Some(split);
        let at = self.leaves.iter().position(|&l| l == id).expect("split a leaf");
        self.leaves.remove(at);
        self.leaves.extend(children);
        split
    }
}

/// The whole tree for a run's snapshot, with what its `Serialize` view
/// skips (each region's values and points, the leaves in their order); for
/// `#[serde(with = "crate::region_tree::whole")]`.
pub(crate) mod whole {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use super::{Region, RegionId, RegionParams, RegionTree, Split};
    use crate::space::Bounds;

    /// A region's fields, in declaration order.
    type Saved = (RegionId, Option<RegionId>, u32, Bounds, u64, Option<Split>, Vec<f64>, Vec<f64>, f64, f64);

    pub fn serialize<S: Serializer>(tree: &RegionTree, s: S) -> Result<S::Ok, S::Error> {
        let regions: Vec<_> =
            tree.regions.iter().map(|r| (r.id, r.parent, r.depth, &r.bounds, r.created_at, r.split, &r.values, &r.points, r.interest, r.sum)).collect();
        (&tree.space, tree.params, regions, &tree.leaves).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<RegionTree, D::Error> {
        let (space, params, regions, leaves) = <(Bounds, RegionParams, Vec<Saved>, Vec<RegionId>)>::deserialize(d)?;
        let regions: Vec<Region> = regions
            .into_iter()
            .map(|(id, parent, depth, bounds, created_at, split, values, points, interest, sum)| Region {
                id,
                parent,
                depth,
                bounds,
                created_at,
                split,
                values,
                points,
                interest,
                sum,
            })
            .collect();
        let bad = |id: RegionId| id >= regions.len();
        if regions.is_empty() || leaves.iter().any(|&l| bad(l)) || regions.iter().any(|r| r.split.is_some_and(|s| s.children.into_iter().any(bad))) {
            return Err(serde::de::Error::custom("a region tree's ids point outside it"));
        }
        Ok(RegionTree { space, params, regions, leaves })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interest_of_a_known_sequence() {
        // ζ = 4 over [-1, -1, -0.5, -0.2, -0.1, 0]: window [-0.5, -0.2, -0.1, 0],
        // older sum -0.7, newer sum -0.1, |−0.7 − (−0.1)| / 4 = 0.15.
        let v = [-1.0, -1.0, -0.5, -0.2, -0.1, 0.0];
        assert!((interest(&v, 4) - 0.15).abs() < 1e-12);
        // ζ = 6: older [-1,-1,-0.5] = -2.5, newer [-0.2,-0.1,0] = -0.3 → 2.2 / 6.
        assert!((interest(&v, 6) - 2.2 / 6.0).abs() < 1e-12);
        // A partial window (ζ = 20 > 6) uses all six values: the same 2.2 / 6.
        assert!((interest(&v, 20) - 2.2 / 6.0).abs() < 1e-12);
        // Odd window of 5 drops the oldest of the five: [-0.2] vs... h = 2:
        // older [-0.5, -0.2] = -0.7, newer [-0.1, 0] = -0.1 → 0.6 / 4.
        assert!((interest(&v, 5) - 0.15).abs() < 1e-12);
        // Getting worse is as interesting as getting better (absolute value).
        let w: Vec<f64> = v.iter().rev().copied().collect();
        assert!((interest(&w, 6) - 2.2 / 6.0).abs() < 1e-12);
        assert_eq!(interest(&[-0.3], 20), 0.0);
        assert_eq!(interest(&[], 20), 0.0);
    }

    /// Left of x = 30 competence improves over time (interest > 0), right of it
    /// it is constant (interest 0): the best cut must fall between the two
    /// groups, at the midpoint of the two samples that border x = 30.
    #[test]
    fn split_cuts_a_two_interest_layout_where_it_changes() {
        let space = Bounds::new(vec![[0.0, 100.0], [0.0, 100.0]]);
        let (points, values) = two_interest_layout();
        // Largest left x: i = 38 → 24; smallest right x: i = 1 → 41.
        let choice = choose_cut(&points, &values, &space, &space, 20, 0, 0.0);
        assert_eq!(choice.dim, 0);
        assert_eq!(choice.cut, 0.5 * (24.0 + 41.0));
        assert!(choice.score > 0.0);
    }

    /// With three evenly spaced candidates per dimension the same layout is cut
    /// at the candidate nearest the change: x = 25 of the box [0, 100].
    #[test]
    fn evenly_spaced_candidates() {
        let space = Bounds::new(vec![[0.0, 100.0], [0.0, 100.0]]);
        let (points, values) = two_interest_layout();
        let choice = choose_cut(&points, &values, &space, &space, 20, 3, 0.0);
        assert_eq!((choice.dim, choice.cut), (0, 25.0));
    }

    fn two_interest_layout() -> (Vec<f64>, Vec<f64>) {
        let mut points = Vec::new();
        let mut values = Vec::new();
        for i in 0..40 {
            let left = i % 2 == 0;
            let x = if left { 5.0 + (i as f64) * 0.5 } else { 40.0 + (i as f64) };
            let y = 50.0 + ((i * 7) % 13) as f64; // same spread of y on both sides
            points.extend([x, y]);
            values.push(if left { -1.0 + i as f64 / 40.0 } else { -0.5 });
        }
        (points, values)
    }

    /// A leaf across the edge of what can be reached: goals left of x = 2 are
    /// reached (γ = 0), those right of it fail (γ = −0.5), in an order that
    /// leaves every candidate side with interest 0 (each half of its window
    /// holds as many failures as the other). The chapter's criterion scores
    /// every cut 0 and halves the box, at 3; with mean_weight = 1 the cut at 2
    /// scores 4·8·|0 − (−0.5)| = 16 and wins over x = 1 (2·10·0.4 = 8),
    /// x = 3 (6·6·(0.5 − 1/6) = 12), x = 4 (8·4·0.25 = 8), x = 5 (10·2·0.2 = 4).
    #[test]
    fn mean_weight_cuts_reached_from_failed() {
        let space = Bounds::new(vec![[0.0, 6.0]]);
        let points: Vec<f64> = [0.5, 2.5, 3.5, 1.5, 4.5, 5.5].repeat(2);
        let values: Vec<f64> = points.iter().map(|&x| if x < 2.0 { 0.0 } else { -0.5 }).collect();
        let chapter = choose_cut(&points, &values, &space, &space, 20, 5, 0.0);
        assert_eq!((chapter.cut, chapter.score), (3.0, 0.0));
        let weighted = choose_cut(&points, &values, &space, &space, 20, 5, 1.0);
        assert_eq!(weighted.cut, 2.0);
        assert!((weighted.score - 16.0).abs() < 1e-12);
    }

    #[test]
    fn split_without_any_difference_halves_the_widest_side() {
        let space = Bounds::new(vec![[0.0, 150.0], [-150.0, 150.0]]);
        let points: Vec<f64> = (0..10).flat_map(|i| [i as f64, i as f64]).collect();
        let values = vec![-1.0; 10];
        let choice = choose_cut(&points, &values, &space, &space, 20, 0, 0.0);
        // Both dimensions are at full relative width: the first one is halved.
        assert_eq!((choice.dim, choice.cut, choice.score), (0, 75.0, 0.0));
        let narrow = Bounds::new(vec![[0.0, 75.0], [-150.0, 150.0]]);
        assert_eq!(choice_dim(&narrow, &space), 1);
    }

    fn choice_dim(b: &Bounds, scale: &Bounds) -> usize {
        choose_cut(&[1.0, 1.0, 2.0, 2.0], &[-1.0, -1.0], b, scale, 20, 0, 0.0).dim
    }

    #[test]
    fn tree_splits_past_g_max_and_children_inherit_in_order() {
        let space = Bounds::new(vec![[0.0, 10.0]]);
        let mut tree = RegionTree::new(space, RegionParams { g_max: 4, zeta: 4, candidate_cuts: 0, ..Default::default() });
        // Left half improves, right half stays flat.
        let samples = [(1.0, -1.0), (9.0, -0.5), (2.0, -0.8), (8.0, -0.5), (1.5, -0.1)];
        let mut splits = Vec::new();
        for (step, (x, v)) in samples.iter().enumerate() {
            if let Some(s) = tree.add(&[*x], *v, step as u64 + 1) {
                splits.push(s);
            }
        }
        assert_eq!(splits.len(), 1);
        let s = splits[0];
        assert_eq!((s.dim, s.step, s.children), (0, 5, [1, 2]));
        assert_eq!(s.cut, 0.5 * (2.0 + 8.0));
        assert_eq!(tree.region(1).values(), &[-1.0, -0.8, -0.1]);
        assert_eq!(tree.region(2).values(), &[-0.5, -0.5]);
        assert_eq!(tree.region(1).created_at, 5);
        assert_eq!(tree.leaves(), &[1, 2]);
        assert_eq!(tree.leaf_of(&[4.9]), 1);
        assert_eq!(tree.leaf_of(&[5.0]), 2);
        // The root keeps its whole history and keeps being monitored.
        tree.add(&[7.0], -0.4, 6);
        assert_eq!(tree.region(0).len(), 6);
        assert_eq!(tree.region(2).len(), 3);
        assert!((tree.region(1).interest() - interest(&[-1.0, -0.8, -0.1], 4)).abs() < 1e-15);
        assert!((tree.region(1).mean().unwrap() - (-1.9 / 3.0)).abs() < 1e-12);
    }

    #[test]
    fn leaves_at_a_context_slice() {
        // 2-D (θ, Δθ): split on θ at 0, then the θ ≥ 0 side on Δθ at 0.
        let space = Bounds::new(vec![[-1.0, 1.0], [-1.0, 1.0]]);
        let mut tree = RegionTree::new(space, RegionParams { g_max: 1000, zeta: 4, candidate_cuts: 0, ..Default::default() });
        let s = tree.split(0, 1);
        assert_eq!(s.dim, 0);
        let s2 = tree.split(2, 2);
        let mut out = Vec::new();
        tree.leaves_at(&[0.5], &mut out);
        assert_eq!(out, s2.children.to_vec());
        tree.leaves_at(&[-0.5], &mut out);
        assert_eq!(out, vec![1]);
    }
}
