//! Nearest-neighbour indexes over the memory's keys.
//!
//! Three are offered so that the choice stays a measurement, not a belief
//! (`cargo bench -p babble-engine --bench arm -- index` compares them on the
//! keys of a real run; docs/results/performance.md has the figures, and those of the
//! other crates we tried):
//! - [`IndexKind::KdTree`], babble's own bucketed k-d tree
//!   ([`super::kd_tree`]) — the default, the fastest on the learner's queries;
//! - [`IndexKind::KdtreeCrate`], the dynamic-dimension k-d tree of the
//!   `kdtree` crate, the default until it was measured slower than ours;
//! - [`IndexKind::BruteForce`], a linear scan, exact and allocation-free.
//!
//! All answer [`NeighbourIndex::nearest`] exactly. Only babble's tree can
//! answer approximately ([`Approximation`]), which the arm's Jacobian asks for
//! by default; with `reaching.approximation = 0` and `reaching.max_leaves = 0`
//! a run's results do not depend on the choice.

use serde::{Deserialize, Serialize};

use crate::space::distance2;

/// One neighbour: sample id (insertion order) and squared distance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Neighbour {
    pub id: usize,
    pub dist2: f64,
}

/// How far a search may depart from the exact k nearest neighbours, for speed.
/// Exact indexes ignore it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Approximation {
    /// ε ≥ 0: the i-th neighbour returned is at most 1 + ε times as far as the
    /// exact i-th (0: exact).
    pub epsilon: f64,
    /// The k-d tree reads at most this many leaves (buckets of up to 32
    /// samples) per search, more only while it holds fewer than k points
    /// (`usize::MAX`: no limit); the answer is then the best k it has seen,
    /// with no distance guarantee.
    pub max_leaves: usize,
    /// The order in which the k-d tree visits its cells.
    pub order: SearchOrder,
}

impl Approximation {
    pub const EXACT: Self = Self { epsilon: 0.0, max_leaves: usize::MAX, order: SearchOrder::DepthFirst };
}

/// How babble's k-d tree walks its cells. Both follow the same rules (the
/// caller's bound, ε, and the cap on leaves read once k are held), are exact
/// without a cap, and keep the ε guarantee; with a cap they read different
/// leaves (measured on the 15-DOF arm: docs/results/performance.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SearchOrder {
    /// Depth first, nearer child first: a capped search reads the leaves
    /// near the query's own leaf in the tree.
    #[default]
    DepthFirst,
    /// Nearest cell first over the whole tree, from a priority queue keyed
    /// by a lower bound of each cell's distance that uses its bounding box
    /// (Beis & Lowe's best-bin-first, with boxes): a capped search reads the
    /// leaves nearest in space.
    BestFirst,
}

/// Which index a memory uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IndexKind {
    #[default]
    KdTree,
    KdtreeCrate,
    BruteForce,
}

/// An incremental k-nearest-neighbour index; ids are insertion order.
pub trait NeighbourIndex: Send + Sync {
    fn len(&self) -> usize;
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    fn insert(&mut self, point: &[f64]);
    /// Moves point `id`, now at `old`, to `new` (a bounded memory reusing
    /// the slot of its oldest sample).
    fn replace(&mut self, id: usize, old: &[f64], new: &[f64]);
    /// Writes the `k` nearest points to `query` into `out`, nearest first.
    fn nearest(&self, query: &[f64], k: usize, out: &mut Vec<Neighbour>);
    /// [`Self::nearest`], given `bound` ≥ the squared distance of the k-th
    /// nearest point (from points the caller already knows), which lets the
    /// search skip more of the index, and allowed the `approximation`. Exact
    /// indexes ignore both, and answer exactly.
    fn nearest_within(&self, query: &[f64], k: usize, bound: f64, approximation: Approximation, out: &mut Vec<Neighbour>) {
        let _ = (bound, approximation);
        self.nearest(query, k, out);
    }
    /// [`Self::nearest_within`] among the points of ids below `below` only:
    /// for a memory that only appends, the index as it was when it held
    /// `below` points (exactly that with an exact search).
    fn nearest_below(&self, query: &[f64], k: usize, below: usize, bound: f64, approximation: Approximation, out: &mut Vec<Neighbour>);
    fn heap_bytes(&self) -> usize;
    /// The work of every search so far, for indexes that count it (babble's
    /// k-d tree); zeros for the others.
    fn work(&self) -> SearchWork {
        SearchWork::default()
    }
}

/// What the searches of an index have cost so far, counted as work rather
/// than time, so that it does not depend on the machine or its load: how the
/// cost of a search grows with the memory (docs/results/performance.md) is read here.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SearchWork {
    /// Searches answered.
    pub searches: u64,
    /// Tree nodes (splits and leaves) the searches entered.
    pub nodes: u64,
    /// Leaves whose points were read.
    pub leaves_read: u64,
}

impl std::ops::Add for SearchWork {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self { searches: self.searches + o.searches, nodes: self.nodes + o.nodes, leaves_read: self.leaves_read + o.leaves_read }
    }
}

impl std::ops::Sub for SearchWork {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self { searches: self.searches - o.searches, nodes: self.nodes - o.nodes, leaves_read: self.leaves_read - o.leaves_read }
    }
}

pub fn build(kind: IndexKind, dims: usize) -> Box<dyn NeighbourIndex> {
    match AnyIndex::new(kind, dims) {
        AnyIndex::BruteForce(i) => Box::new(i),
        AnyIndex::KdTree(i) => Box::new(i),
        AnyIndex::KdtreeCrate(i) => Box::new(i),
    }
}

/// An index of any kind as one type, which learners hold so that their
/// state can be saved (see [`crate::run::Run::snapshot`]).
#[derive(Debug, Serialize, Deserialize)]
pub enum AnyIndex {
    KdTree(super::kd_tree::KdTree),
    KdtreeCrate(DynKdTree),
    BruteForce(BruteForce),
}

impl AnyIndex {
    pub fn new(kind: IndexKind, dims: usize) -> Self {
        match kind {
            IndexKind::BruteForce => Self::BruteForce(BruteForce::new(dims)),
            IndexKind::KdTree => Self::KdTree(super::kd_tree::KdTree::new(dims)),
            IndexKind::KdtreeCrate => Self::KdtreeCrate(DynKdTree::new(dims)),
        }
    }

    fn get(&self) -> &dyn NeighbourIndex {
        match self {
            Self::KdTree(i) => i,
            Self::KdtreeCrate(i) => i,
            Self::BruteForce(i) => i,
        }
    }

    fn get_mut(&mut self) -> &mut dyn NeighbourIndex {
        match self {
            Self::KdTree(i) => i,
            Self::KdtreeCrate(i) => i,
            Self::BruteForce(i) => i,
        }
    }
}

impl NeighbourIndex for AnyIndex {
    fn len(&self) -> usize {
        self.get().len()
    }

    fn insert(&mut self, point: &[f64]) {
        self.get_mut().insert(point);
    }

    fn replace(&mut self, id: usize, old: &[f64], new: &[f64]) {
        self.get_mut().replace(id, old, new);
    }

    fn nearest(&self, query: &[f64], k: usize, out: &mut Vec<Neighbour>) {
        self.get().nearest(query, k, out);
    }

    fn nearest_within(&self, query: &[f64], k: usize, bound: f64, approximation: Approximation, out: &mut Vec<Neighbour>) {
        self.get().nearest_within(query, k, bound, approximation, out);
    }

    fn nearest_below(&self, query: &[f64], k: usize, below: usize, bound: f64, approximation: Approximation, out: &mut Vec<Neighbour>) {
        self.get().nearest_below(query, k, below, bound, approximation, out);
    }

    fn heap_bytes(&self) -> usize {
        self.get().heap_bytes()
    }

    fn work(&self) -> SearchWork {
        self.get().work()
    }
}

/// Keeps `out` as the k best (smallest dist2) seen so far, sorted.
#[inline]
pub(crate) fn offer(out: &mut Vec<Neighbour>, k: usize, id: usize, dist2: f64) {
    if out.len() == k {
        if dist2 >= out[k - 1].dist2 {
            return;
        }
        out.pop();
    }
    let at = out.partition_point(|n| n.dist2 <= dist2);
    out.insert(at, Neighbour { id, dist2 });
}

/// Linear scan over a flat array.
#[derive(Debug, Serialize, Deserialize)]
pub struct BruteForce {
    dims: usize,
    points: Vec<f64>,
}

impl BruteForce {
    pub fn new(dims: usize) -> Self {
        Self { dims, points: Vec::new() }
    }

    /// The scan of `points`, flat, `dims` coordinates each, ids in order.
    pub(crate) fn from_points(dims: usize, points: Vec<f64>) -> Self {
        Self { dims, points }
    }
}

impl NeighbourIndex for BruteForce {
    fn len(&self) -> usize {
        self.points.len() / self.dims.max(1)
    }

    fn insert(&mut self, point: &[f64]) {
        self.points.extend_from_slice(point);
    }

    fn replace(&mut self, id: usize, _old: &[f64], new: &[f64]) {
        self.points[id * self.dims..(id + 1) * self.dims].copy_from_slice(new);
    }

    fn nearest(&self, query: &[f64], k: usize, out: &mut Vec<Neighbour>) {
        self.nearest_below(query, k, usize::MAX, f64::INFINITY, Approximation::EXACT, out);
    }

    fn nearest_below(&self, query: &[f64], k: usize, below: usize, _bound: f64, _approximation: Approximation, out: &mut Vec<Neighbour>) {
        out.clear();
        if k == 0 {
            return;
        }
        for (id, p) in self.points.chunks_exact(self.dims).take(below).enumerate() {
            offer(out, k, id, distance2(p, query));
        }
    }

    fn heap_bytes(&self) -> usize {
        8 * self.points.capacity()
    }
}

/// The `kdtree` crate's tree; dimension chosen at run time.
#[derive(Debug, Serialize, Deserialize)]
pub struct DynKdTree {
    dims: usize,
    tree: kdtree::KdTree<f64, u32, Vec<f64>>,
}

impl DynKdTree {
    pub fn new(dims: usize) -> Self {
        Self { dims, tree: kdtree::KdTree::new(dims) }
    }
}

impl NeighbourIndex for DynKdTree {
    fn len(&self) -> usize {
        self.tree.size()
    }

    fn insert(&mut self, point: &[f64]) {
        let id = self.tree.size() as u32;
        self.tree.add(point.to_vec(), id).expect("finite point of the index's dimension");
    }

    /// Not offered: the crate's `remove` loops forever when a bucket holds
    /// a point equal to the one removed under another id (kdtree 0.7), and
    /// a memory may hold equal keys. Config validation refuses
    /// `memory.capacity` with this index.
    fn replace(&mut self, _id: usize, _old: &[f64], _new: &[f64]) {
        panic!("the kdtree-crate index cannot replace points: use memory.index = \"kd-tree\" with memory.capacity");
    }

    fn nearest(&self, query: &[f64], k: usize, out: &mut Vec<Neighbour>) {
        out.clear();
        if k == 0 || self.tree.size() == 0 {
            return;
        }
        let found = self.tree.nearest(query, k, &kdtree::distance::squared_euclidean).expect("finite query");
        out.extend(found.into_iter().map(|(d, &id)| Neighbour { id: id as usize, dist2: d }));
    }

    /// The crate's nearest-first iterator, filtered.
    fn nearest_below(&self, query: &[f64], k: usize, below: usize, _bound: f64, _approximation: Approximation, out: &mut Vec<Neighbour>) {
        if below >= self.tree.size() {
            return self.nearest(query, k, out);
        }
        out.clear();
        let found = self.tree.iter_nearest(query, &kdtree::distance::squared_euclidean).expect("finite query");
        out.extend(found.filter(|&(_, &id)| (id as usize) < below).take(k).map(|(d, &id)| Neighbour { id: id as usize, dist2: d }));
    }

    fn heap_bytes(&self) -> usize {
        self.tree.size() * (8 * self.dims + 24 + 4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng as _, SeedableRng};

    /// Every index returns the same neighbours as the brute-force scan.
    #[test]
    fn indexes_agree_with_brute_force() {
        let mut rng = crate::Rng::seed_from_u64(11);
        for dims in [2, 5, 15, 30] {
            let mut all: Vec<Box<dyn NeighbourIndex>> = [IndexKind::BruteForce, IndexKind::KdTree, IndexKind::KdtreeCrate].map(|k| build(k, dims)).into();
            for _ in 0..3000 {
                let p: Vec<f64> = (0..dims).map(|_| rng.random_range(-1.0..1.0)).collect();
                all.iter_mut().for_each(|i| i.insert(&p));
            }
            let (mut want, mut got) = (Vec::new(), Vec::new());
            for _ in 0..50 {
                let q: Vec<f64> = (0..dims).map(|_| rng.random_range(-1.0..1.0)).collect();
                all[0].nearest(&q, 20, &mut want);
                assert_eq!(want.len(), 20);
                for idx in &all[1..] {
                    idx.nearest(&q, 20, &mut got);
                    let ids = |v: &[Neighbour]| v.iter().map(|n| n.id).collect::<Vec<_>>();
                    assert_eq!(ids(&got), ids(&want), "dims {dims}");
                }
            }
        }
    }

    /// The rest posture puts thousands of samples on one point; the tree must
    /// take them (kiddo 5.3.1 panicked past a bucket of equal coordinates).
    #[test]
    fn many_equal_points_are_fine() {
        for kind in [IndexKind::BruteForce, IndexKind::KdTree, IndexKind::KdtreeCrate] {
            let mut i = build(kind, 15);
            for n in 0..5000 {
                let mut p = vec![0.0; 15];
                if n % 10 == 0 {
                    p[n % 15] = n as f64 * 1e-3;
                }
                i.insert(&p);
            }
            let mut out = Vec::new();
            i.nearest(&[0.0; 15], 20, &mut out);
            assert_eq!(out.len(), 20, "{kind:?}");
            assert!(out.iter().all(|n| n.dist2 == 0.0), "{kind:?}");
        }
    }

    #[test]
    fn fewer_points_than_k() {
        let mut i = build(IndexKind::KdTree, 3);
        i.insert(&[0.0, 0.0, 1.0]);
        i.insert(&[0.0, 0.0, 0.0]);
        let mut out = Vec::new();
        i.nearest(&[0.0, 0.0, 0.1], 5, &mut out);
        assert_eq!(out.iter().map(|n| n.id).collect::<Vec<_>>(), vec![1, 0]);
    }
}
