//! babble's k-d tree: exact k-nearest neighbours over a growing set of points
//! whose dimension is known only at run time.
//!
//! Why not a crate: the learner needs what none of those we measured offers
//! together (docs/results/performance.md): insertion one point at a time, a dimension
//! chosen at run time, a search bounded by neighbours already known, and a
//! (1 + ε)-approximate search. Exact and unbounded, it is as fast as the
//! `kdtree` crate it replaced (kiddo 5 and 6 were no faster). Its layout:
//! - leaves are buckets of up to `BUCKET` (32) points stored contiguously, each
//!   with the bounding box of the points it holds. The learner's samples lie
//!   along trajectories in a 15-D space, so a leaf's box is far smaller than
//!   its cell, and many leaves are skipped on the box alone;
//! - the distance from the query to a cell is kept incrementally on the way
//!   down (Arya & Mount), so an internal node costs a few flops;
//! - a search allocates nothing once its thread's scratch has grown: its
//!   state lives on the stack, in that scratch and in `out`.
//!
//! A search can also be (1 + ε)-approximate (Arya, Mount et al. 1998): a cell
//! is skipped unless it could hold a point more than (1 + ε) times closer than
//! the k-th found, so the i-th neighbour returned is at most (1 + ε) times as
//! far as the exact i-th. In 15-D this is what makes the search cheap
//! (docs/results/performance.md); `reaching.approximation` sets ε for the arm.
//!
//! A search can also stop after a number of leaves (Muja & Lowe's "checks",
//! here in a depth-first, nearer-child-first order). With ε alone the leaves
//! a search reads still grow with the memory, as about n^0.75 in a 15-DOF
//! SAGG-RIAC run with ε = 1 (`cargo bench -p babble-engine --bench arm --
//! growth` counts them); the cap limits them, and `reaching.max_leaves`
//! sets it for the arm. It does not bound the whole search: the leaves read
//! before k points are held, and those reached but skipped on their box,
//! still grow (about n^0.5 tree nodes a search; docs/results/performance.md,
//! where a search that bounds them all is measured to learn worse).
//!
//! A search can instead walk the tree best first ([`SearchOrder::BestFirst`]):
//! a priority queue hands out the nearest cell of the whole tree, keyed
//! with the cell's bounding box (each split keeps the box of all it holds),
//! under the same rules. Without the caller's bound, exact, and capped at
//! 64 leaves, it is the arm's default search: its work grows as log n with
//! the memory (counted by [`NeighbourIndex::work`]; docs/results/performance.md).
//!
//! A bounded memory moves its oldest point to the newest sample's place
//! ([`NeighbourIndex::replace`]): the point leaves its bucket, whose box
//! shrinks to what remains, and goes where the new coordinates lead.
//!
//! The nodes, leaves and boxes are stored in blocks behind `Arc`s
//! (`memory::blocks`), so that a copy of the tree ([`KdTree::copy`]) shares
//! them and a write copies only the block it lands in: a memory keeps the
//! tree of an earlier step that way, for the evaluation that reads it. A
//! search reads them through the table of blocks, which was measured to
//! cost it 0–2 %.
//!
//! Each full bucket is split at the median of its widest axis. A bucket whose
//! points are all equal is never split; it just grows, which is what a memory
//! that keeps returning to the same posture needs. The tree is never
//! rebalanced: rebuilding it balanced at doubling sizes was measured to make
//! the learner's searches visit more leaves, not fewer.

use std::cell::RefCell;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::blocks::Blocks;
use super::index::{Approximation, Neighbour, NeighbourIndex, SearchOrder, SearchWork};
use super::raw;
use crate::space::{distance2_within, lanes_sum};
use found::Found;
use packed::Packed;

mod found;
mod packed;

/// Points per leaf before it is split (not tuned).
const BUCKET: usize = 32;

/// Dimensions whose search state fits on the stack; larger ones use the heap.
const STACK_DIMS: usize = 64;

#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
enum Node {
    /// Points with `p[axis] < value` are under `below`, the others under
    /// `above`; `bbox` numbers the bounding box of every point ever stored
    /// below this node, in [`KdTree::boxes`].
    Split {
        axis: u32,
        value: f64,
        below: u32,
        above: u32,
        bbox: u32,
    },
    Leaf(u32),
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct Leaf {
    ids: Vec<u32>,
    /// `ids.len()` points of `dims` coordinates, in the order of `ids`.
    points: Vec<f64>,
    /// Bounding box of `points`: `dims` minima, then `dims` maxima.
    bounds: Vec<f64>,
}

/// See the module documentation. Serialised as it was when its storage was
/// three `Vec`s, which the blocks write as.
#[derive(Debug, Serialize, Deserialize)]
#[serde(try_from = "Flat")]
pub struct KdTree {
    dims: usize,
    len: usize,
    /// `nodes[0]` is the root.
    nodes: Blocks<Node, 1024>,
    /// A write to a shared block clones its 256 leaves (0.7 MB of points at
    /// 15 dimensions), but smaller blocks were measured to slow searches at
    /// 2 000 000 samples: by 4–11 % with 16 leaves, 2–5 % with 64, 0–2 %
    /// with 256.
    leaves: Blocks<Leaf, 256>,
    /// The boxes of the split nodes, `dims` minima then `dims` maxima each,
    /// which key the best-first search's queue. A box only grows (a moved
    /// point leaves it as large), so it stays a lower bound of the distance
    /// to what its subtree holds.
    boxes: Blocks<f64, 512>,
    /// [`SearchWork`]'s searches, nodes and leaves read, added once per
    /// search (searches may run in parallel, as evaluations do).
    work: [AtomicU64; 3],
    /// For a copy that is only read ([`Self::frozen`]): the same tree
    /// packed into a few contiguous arrays on its first search, which every
    /// search then reads instead.
    #[serde(skip)]
    packed: Option<Box<OnceLock<Packed>>>,
}

impl KdTree {
    /// A copy of the tree as it is, its work counters at zero. It shares the
    /// tree's blocks of nodes, leaves and boxes, which either copies before
    /// writing to one: it costs a pointer per block, and a block for each
    /// one written to later.
    pub fn copy(&self) -> Self {
        Self {
            dims: self.dims,
            len: self.len,
            nodes: self.nodes.clone(),
            leaves: self.leaves.clone(),
            boxes: self.boxes.clone(),
            work: Default::default(),
            packed: None,
        }
    }

    /// [`Self::copy`], for reading many times: its first search packs it
    /// (into a few contiguous arrays of nodes, boxes and points, a second
    /// copy of the points), and its searches read the packed tree,
    /// which returns the same neighbours bit for bit and misses the caches
    /// less. A write to it drops the packed tree.
    pub fn frozen(&self) -> Self {
        self.copy().packing()
    }

    /// This tree, packed on its first search (see [`Self::frozen`]).
    pub(super) fn packing(mut self) -> Self {
        self.packed = Some(Box::default());
        self
    }

    pub fn new(dims: usize) -> Self {
        assert!(dims > 0, "a k-d tree needs at least one dimension");
        let (mut nodes, mut leaves) = (Blocks::new(1, Node::Leaf(0)), Blocks::new(1, Leaf::default()));
        nodes.push(Node::Leaf(0));
        leaves.push(Leaf::default());
        Self { dims, len: 0, nodes, leaves, boxes: Blocks::new(2 * dims, 0.0), work: Default::default(), packed: None }
    }

    fn leaf_of(&self, point: &[f64]) -> (usize, u32) {
        let mut at = 0;
        loop {
            match self.nodes[at] {
                Node::Split { axis, value, below, above, .. } => {
                    at = if point[axis as usize] < value { below } else { above } as usize;
                }
                Node::Leaf(leaf) => return (at, leaf),
            }
        }
    }

    fn insert_with_id(&mut self, id: u32, point: &[f64]) {
        assert_eq!(point.len(), self.dims, "point of the index's dimension");
        self.packed = None;
        assert!(point.iter().all(|x| x.is_finite()), "finite point");
        // Down to the point's leaf, growing the box of each split passed.
        let dims = self.dims;
        let mut at = 0;
        let leaf = loop {
            match self.nodes[at] {
                Node::Split { axis, value, below, above, bbox } => {
                    // Read first: most points fall within the boxes above
                    // them, and a write may copy a block a copy shares.
                    if !holds(self.boxes.row(bbox as usize), point) {
                        grow(self.boxes.row_mut(bbox as usize), point);
                    }
                    at = if point[axis as usize] < value { below } else { above } as usize;
                }
                Node::Leaf(leaf) => break leaf,
            }
        };
        self.leaves.get_mut(leaf as usize).push(id, point, dims);
        self.len += 1;
        if self.leaves[leaf as usize].ids.len() > BUCKET {
            self.split(at, leaf);
        }
    }

    /// Splits the full leaf under node `at` at the median of its widest axis.
    fn split(&mut self, at: usize, leaf: u32) {
        let dims = self.dims;
        let old = &self.leaves[leaf as usize];
        let (axis, spread) = (0..dims).map(|d| (d, old.bounds[dims + d] - old.bounds[d])).fold((0, 0.0), |best, c| if c.1 > best.1 { c } else { best });
        if spread <= 0.0 || spread.is_nan() {
            return; // all points equal: nothing to cut
        }
        let mut values: Vec<f64> = old.points.iter().skip(axis).step_by(dims).copied().collect();
        values.sort_unstable_by(f64::total_cmp);
        let min = values[0];
        let median = values[values.len() / 2];
        // The median may equal the minimum when many points share it: cut
        // above them instead, so that neither side is empty.
        let value = if median > min { median } else { *values.iter().find(|v| **v > min).expect("spread > 0") };
        let old = std::mem::take(self.leaves.get_mut(leaf as usize));
        let mut below = Leaf::default();
        let mut above = Leaf::default();
        for (id, p) in old.ids.iter().zip(old.points.chunks_exact(dims)) {
            let side = if p[axis] < value { &mut below } else { &mut above };
            side.push(*id, p, dims);
        }
        let above_leaf = self.leaves.len() as u32;
        *self.leaves.get_mut(leaf as usize) = below;
        self.leaves.push(above);
        let below_node = self.nodes.len() as u32;
        self.nodes.push(Node::Leaf(leaf));
        self.nodes.push(Node::Leaf(above_leaf));
        // The new split's box is the old leaf's: what both halves hold.
        let bbox = u32::try_from(self.boxes.len()).expect("fewer than 2³² splits");
        self.boxes.push_row(&old.bounds);
        *self.nodes.get_mut(at) = Node::Split { axis: axis as u32, value, below: below_node, above: below_node + 1, bbox };
    }

    /// Shares `other`'s blocks wherever they hold, bit for bit, what this
    /// tree's do: a copy read back from a snapshot, which holds all its own,
    /// then shares with the tree what it shared when it was written.
    pub(super) fn share_with(&mut self, other: &Self) {
        let bits = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        self.nodes.share_with(&other.nodes, |a, b| match (*a, *b) {
            (Node::Split { axis, value, below, above, bbox }, Node::Split { axis: a2, value: v2, below: b2, above: o2, bbox: x2 }) => {
                (axis, value.to_bits(), below, above, bbox) == (a2, v2.to_bits(), b2, o2, x2)
            }
            (Node::Leaf(x), Node::Leaf(y)) => x == y,
            _ => false,
        });
        self.leaves.share_with(&other.leaves, |a, b| a.ids == b.ids && bits(&a.points, &b.points) && bits(&a.bounds, &b.bounds));
        self.boxes.share_with(&other.boxes, |a, b| a.to_bits() == b.to_bits());
    }

    /// The heap bytes that only this tree holds, none of its copies (see
    /// [`Self::copy`]) sharing them.
    pub fn unshared_heap_bytes(&self) -> usize {
        self.bytes(true)
    }

    fn bytes(&self, unshared_only: bool) -> usize {
        let points = |l: &Leaf| 4 * l.ids.capacity() + 8 * (l.points.capacity() + l.bounds.capacity());
        let leaves: usize = if unshared_only { self.leaves.unshared().map(points).sum() } else { self.leaves.iter().map(points).sum() };
        let packed = self.packed.as_ref().and_then(|p| p.get()).map_or(0, Packed::heap_bytes);
        leaves + self.leaves.heap_bytes(unshared_only) + self.nodes.heap_bytes(unshared_only) + self.boxes.heap_bytes(unshared_only) + packed
    }

    /// [`NeighbourIndex::nearest_within`], returning the number of leaves it
    /// read (the tests check the leaf cap with it).
    pub fn nearest_counted(&self, query: &[f64], k: usize, bound: f64, approximation: Approximation, out: &mut Vec<Neighbour>) -> usize {
        self.nearest_among(query, k, usize::MAX, bound, approximation, out)
    }

    /// [`Self::nearest_counted`] among the points of ids below `below`. The
    /// others are still in the tree's cells and boxes, which then only bound
    /// the distances less tightly: exact, the answer is the one the tree had
    /// when it held just those (up to the order of equidistant points); with
    /// a leaf cap or ε it may differ, since the later points changed which
    /// leaves there are and the cap counts leaves read.
    #[allow(clippy::too_many_arguments)]
    fn nearest_among(&self, query: &[f64], k: usize, below: usize, bound: f64, approximation: Approximation, out: &mut Vec<Neighbour>) -> usize {
        out.clear();
        if k == 0 || self.len == 0 || below == 0 {
            return 0;
        }
        assert_eq!(query.len(), self.dims, "query of the index's dimension");
        let e = approximation.epsilon;
        let b = Bounds { bound, shrink: (1.0 + e) * (1.0 + e), max_leaves: approximation.max_leaves, below };
        let mut tally = Tally::default();
        FOUND.with_borrow_mut(|found| {
            found.start(k);
            match &self.packed {
                Some(packed) => packed.get_or_init(|| Packed::of(self)).search_from_root(query, b, approximation.order, &mut tally, found),
                None => self.search_from_root(query, b, approximation.order, &mut tally, found),
            }
            found.write_sorted(out);
        });
        for (counter, n) in self.work.iter().zip([1, tally.nodes, tally.read as u64]) {
            counter.fetch_add(n, Ordering::Relaxed);
        }
        tally.read
    }
}

/// What a search reads of a tree: its nodes, the boxes of its splits, and
/// its leaves. The tree itself and its packed copy (`packed.rs`) give the
/// same cells under the same numbers, so every search of either reads the
/// same cells in the same order and returns the same neighbours, bit for bit.
trait Cells {
    fn node(&self, at: u32) -> Node;
    /// The box a split node numbers `bbox`.
    fn split_box(&self, bbox: u32) -> &[f64];
    /// The leaf a leaf node numbers `leaf`.
    fn leaf(&self, leaf: u32) -> LeafView<'_>;

    /// Best first: cells come out of a priority queue nearest first, each
    /// followed down to a leaf, the farther child of every split on the way
    /// queued. A cell's key is a lower bound of its distance to the query:
    /// the larger of its parent's, of the distance to the cut, and of the
    /// distance to its box (a split's box holds its whole subtree). The box
    /// is what makes the key tight in 15-D, where the cut alone says little;
    /// keying every node by its box alone and queueing both children was
    /// measured 2.6× slower (docs/results/performance.md).
    fn search_best_first(&self, q: &[f64], b: Bounds, tally: &mut Tally, found: &mut Found) {
        QUEUE.with_borrow_mut(|queue| self.best_first_with(queue, q, b, tally, found));
    }

    fn best_first_with(&self, queue: &mut Queue, q: &[f64], b: Bounds, tally: &mut Tally, found: &mut Found) {
        queue.clear();
        queue.push(Reverse((0.0f64.to_bits(), 0)));
        let Tally { mut read, mut nodes } = *tally;
        // Keys are squared distances ≥ 0, whose bit patterns sort as the numbers.
        while let Some(Reverse((key, node))) = queue.pop() {
            let rd = f64::from_bits(key);
            if !visit_cell(rd, found, b, read) {
                break; // every cell still queued is as far or farther
            }
            let mut at = node;
            loop {
                nodes += 1;
                match self.node(at) {
                    Node::Split { axis, value, below, above, .. } => {
                        let diff = q[axis as usize] - value;
                        let (near, far) = if diff < 0.0 { (below, above) } else { (above, below) };
                        let far_rd = rd.max(diff * diff);
                        // The cut alone first: it is cheaper than the box.
                        if visit_cell(far_rd, found, b, read)
                            && let Some(d2) = self.box_distance2(far, q, |d| !visit_cell(d, found, b, read))
                            && let far_key = far_rd.max(d2)
                            && visit_cell(far_key, found, b, read)
                        {
                            queue.push(Reverse((far_key.to_bits(), far)));
                        }
                        at = near;
                    }
                    Node::Leaf(leaf) => {
                        let leaf = self.leaf(leaf);
                        if !leaf.ids.is_empty() && visit_cell(leaf.box_distance2(q, |d| !visit_cell(d, found, b, read)), found, b, read) {
                            read += 1;
                            leaf.offer_points(q, b, found);
                        }
                        break;
                    }
                }
            }
        }
        *tally = Tally { read, nodes };
    }

    /// Squared distance from `q` to the box of node `at` (or, as
    /// [`box_distance2`], a part of it already `far_enough`), `None` for an
    /// empty leaf (which has no box).
    #[inline]
    fn box_distance2(&self, at: u32, q: &[f64], far_enough: impl Fn(f64) -> bool) -> Option<f64> {
        match self.node(at) {
            Node::Split { bbox, .. } => Some(box_distance2(self.split_box(bbox), q, far_enough)),
            Node::Leaf(leaf) => {
                let leaf = self.leaf(leaf);
                (!leaf.ids.is_empty()).then(|| leaf.box_distance2(q, far_enough))
            }
        }
    }

    /// Depth first, nearer child first. `rd` is the squared distance from the
    /// query to this node's cell, `off[a]` its part along axis a; a cell or box
    /// is skipped when `rd · shrink` could not beat the k-th found
    /// (`shrink` = (1 + ε)², 1 when exact), or when k were found and the
    /// leaves read so far reached the cap.
    #[allow(clippy::too_many_arguments)]
    fn search(&self, at: u32, q: &[f64], b: Bounds, rd: f64, off: &mut [f64], tally: &mut Tally, found: &mut Found) {
        tally.nodes += 1;
        match self.node(at) {
            Node::Split { axis, value, below, above, .. } => {
                let axis = axis as usize;
                let diff = q[axis] - value;
                let (near, far) = if diff < 0.0 { (below, above) } else { (above, below) };
                self.search(near, q, b, rd, off, tally, found);
                let old = off[axis];
                let far_rd = rd - old * old + diff * diff;
                if visit_cell(far_rd, found, b, tally.read) {
                    off[axis] = diff;
                    self.search(far, q, b, far_rd, off, tally, found);
                    off[axis] = old;
                }
            }
            Node::Leaf(leaf) => {
                let leaf = self.leaf(leaf);
                if leaf.ids.is_empty() || !visit_cell(leaf.box_distance2(q, |d| !visit_cell(d, found, b, tally.read)), found, b, tally.read) {
                    return;
                }
                tally.read += 1;
                leaf.offer_points(q, b, found);
            }
        }
    }

    /// The search `b` and `order` ask for, from the root.
    fn search_from_root(&self, q: &[f64], b: Bounds, order: SearchOrder, tally: &mut Tally, found: &mut Found) {
        let dims = q.len();
        if order == SearchOrder::BestFirst {
            self.search_best_first(q, b, tally, found);
        } else if dims <= STACK_DIMS {
            let mut off = [0.0; STACK_DIMS];
            self.search(0, q, b, 0.0, &mut off[..dims], tally, found);
        } else {
            self.search(0, q, b, 0.0, &mut vec![0.0; dims], tally, found);
        }
    }
}

impl Cells for KdTree {
    #[inline]
    fn node(&self, at: u32) -> Node {
        self.nodes[at as usize]
    }

    #[inline]
    fn split_box(&self, bbox: u32) -> &[f64] {
        self.boxes.row(bbox as usize)
    }

    #[inline]
    fn leaf(&self, leaf: u32) -> LeafView<'_> {
        self.leaves[leaf as usize].view()
    }
}

/// A tree as a memory saves it: its leaves hold ids only, their points are
/// the memory's keys (see [`super::saved`]), and its long runs of numbers
/// are byte strings ([`super::raw`]) ...
#[derive(Serialize)]
pub(super) struct SkeletonRef<'a> {
    dims: usize,
    len: usize,
    nodes: &'a Blocks<Node, 1024>,
    /// How many ids each leaf holds ...
    #[serde(serialize_with = "raw::serialize")]
    leaf_lens: Vec<u32>,
    /// ... and the ids, leaf after leaf.
    #[serde(serialize_with = "raw::serialize")]
    ids: Vec<u32>,
    #[serde(serialize_with = "boxes")]
    boxes: &'a Blocks<f64, 512>,
    work: [u64; 3],
}

fn boxes<S: serde::Serializer>(boxes: &&Blocks<f64, 512>, s: S) -> Result<S::Ok, S::Error> {
    raw::serialize_parts(boxes.parts(), s)
}

/// ... and as it reads it back: the same fields, in the same order.
#[derive(Deserialize)]
pub(super) struct Skeleton {
    dims: usize,
    len: usize,
    nodes: Vec<Node>,
    #[serde(deserialize_with = "raw::deserialize")]
    leaf_lens: Vec<u32>,
    #[serde(deserialize_with = "raw::deserialize")]
    ids: Vec<u32>,
    #[serde(deserialize_with = "raw::deserialize_parts")]
    boxes: Vec<f64>,
    work: [u64; 3],
}

impl KdTree {
    pub(super) fn skeleton(&self) -> SkeletonRef<'_> {
        let leaves = || self.leaves.iter();
        SkeletonRef {
            dims: self.dims,
            len: self.len,
            nodes: &self.nodes,
            leaf_lens: leaves().map(|l| l.ids.len() as u32).collect(),
            ids: leaves().flat_map(|l| &l.ids).copied().collect(),
            boxes: &self.boxes,
            work: self.work.each_ref().map(|c| c.load(Ordering::Relaxed)),
        }
    }

    /// The tree `s` describes, its leaves' points read from `keys` (`dims`
    /// coordinates per id) and their boxes recomputed: a leaf's box is
    /// grown point by point in its order, as [`Leaf::recompute_bounds`]
    /// does, so it is the one saved.
    pub(super) fn from_skeleton(s: Skeleton, dims: usize, keys: &[f64]) -> Result<Self, String> {
        let n = keys.len() / dims.max(1);
        let w = 2 * dims;
        let ok_node = |node: &Node| match *node {
            Node::Split { axis, below, above, bbox, .. } => {
                (axis as usize) < dims && (below as usize) < s.nodes.len() && (above as usize) < s.nodes.len() && (bbox as usize + 1) * w <= s.boxes.len()
            }
            Node::Leaf(leaf) => (leaf as usize) < s.leaf_lens.len(),
        };
        let ids: u64 = s.leaf_lens.iter().map(|&l| u64::from(l)).sum();
        if dims == 0
            || s.dims != dims
            || !s.boxes.len().is_multiple_of(w)
            || s.nodes.is_empty()
            || !s.nodes.iter().all(ok_node)
            || ids != s.len as u64
            || s.ids.len() != s.len
            || s.ids.iter().any(|&id| id as usize >= n)
        {
            return Err("a k-d tree that does not fit its memory".into());
        }
        // The leaves' points are a second copy of the keys: at 2 000 000
        // samples half a gigabyte of fresh pages, which the cores fill faster
        // together.
        let starts: Vec<usize> = s.leaf_lens.iter().scan(0, |at, &len| Some(std::mem::replace(at, *at + len as usize))).collect();
        let leaves = s
            .leaf_lens
            .par_iter()
            .zip(&starts)
            .map(|(&len, &at)| {
                let ids = s.ids[at..at + len as usize].to_vec();
                let mut points = Vec::with_capacity(ids.len() * dims);
                for &id in &ids {
                    points.extend_from_slice(&keys[id as usize * dims..(id as usize + 1) * dims]);
                }
                let mut leaf = Leaf { points, ids, bounds: Vec::new() };
                leaf.recompute_bounds(dims);
                leaf
            })
            .collect();
        Ok(Self::from_vecs(dims, s.len, s.nodes, leaves, s.boxes, s.work.map(AtomicU64::new)))
    }

    /// The tree whose storage is these vectors, each cut into blocks.
    fn from_vecs(dims: usize, len: usize, nodes: Vec<Node>, leaves: Vec<Leaf>, boxes: Vec<f64>, work: [AtomicU64; 3]) -> Self {
        Self {
            dims,
            len,
            nodes: Blocks::from_vec(1, nodes, Node::Leaf(0)),
            leaves: Blocks::from_vec(1, leaves, Leaf::default()),
            boxes: Blocks::from_vec(2 * dims, boxes, 0.0),
            work,
            packed: None,
        }
    }
}

/// [`KdTree`] as it is read back: the same fields, each storage a `Vec`.
#[derive(Deserialize)]
struct Flat {
    dims: usize,
    len: usize,
    nodes: Vec<Node>,
    leaves: Vec<Leaf>,
    boxes: Vec<f64>,
    work: [AtomicU64; 3],
}

impl TryFrom<Flat> for KdTree {
    type Error = String;

    fn try_from(f: Flat) -> Result<Self, String> {
        if f.dims == 0 || !f.boxes.len().is_multiple_of(2 * f.dims) {
            return Err("a k-d tree whose boxes do not fit its dimension".into());
        }
        Ok(Self::from_vecs(f.dims, f.len, f.nodes, f.leaves, f.boxes, f.work))
    }
}

/// The best-first search's queue of (squared distance bits, node).
type Queue = BinaryHeap<Reverse<(u64, u32)>>;

thread_local! {
    /// Scratch for best-first searches, one per thread: a search allocates
    /// nothing once it has grown, and searches on other threads (the
    /// evaluations run in parallel) do not wait for it.
    static QUEUE: RefCell<Queue> = RefCell::default();
    /// The k nearest a search has found so far, one per thread likewise.
    static FOUND: RefCell<Found> = RefCell::default();
}

/// A search's work so far: leaves read (which the cap counts) and nodes entered.
#[derive(Clone, Copy, Default)]
struct Tally {
    read: usize,
    nodes: u64,
}

#[derive(Clone, Copy)]
struct Bounds {
    bound: f64,
    shrink: f64,
    max_leaves: usize,
    /// Only points of ids below this are offered.
    below: usize,
}

/// Whether a cell or box at squared distance `rd` may hold one of the k
/// best: ε-approximate against the k-th found once there are k, and only
/// while fewer than `max_leaves` leaves were `read`; exact against the
/// caller's bound before (scaling that too could leave fewer than k found).
#[inline]
fn visit_cell(rd: f64, found: &Found, b: Bounds, read: usize) -> bool {
    if found.full() { read < b.max_leaves && rd * b.shrink < found.farthest() } else { rd <= b.bound }
}

/// Whether a point at squared distance `d2` can still enter the k best:
/// closer than the current k-th once there are k, and no farther than `bound`
/// (a caller's upper bound on the k-th distance) before.
#[inline]
fn visit(d2: f64, found: &Found, bound: f64) -> bool {
    if found.full() { d2 < found.farthest() } else { d2 <= bound }
}

/// Squared distance from `q` to the box `bounds` (minima, then maxima), or
/// a part of it once `far_enough` says that part is: a part only grows, so
/// whatever a search decides from such a part it would decide from the
/// whole distance. Summed in the lanes of `space::distance2`, so that the
/// whole distance is always the same number.
#[inline]
fn box_distance2(bounds: &[f64], q: &[f64], far_enough: impl Fn(f64) -> bool) -> f64 {
    let (lo, hi) = bounds.split_at(q.len());
    // Branch free: at most one of the two is positive (l ≤ h), so the sum is
    // exactly the distance along the axis. Which side of the box the query
    // lies on is data the branch predictor cannot guess.
    let along = |x: f64, l: f64, h: f64| {
        let e = positive(l - x) + positive(x - h);
        e * e
    };
    let ((qc, qr), (lc, lr), (hc, hr)) = (q.as_chunks::<4>(), lo.as_chunks::<4>(), hi.as_chunks::<4>());
    let mut lanes = [0.0; 4];
    for ((x, l), h) in qc.iter().zip(lc).zip(hc) {
        for i in 0..4 {
            lanes[i] += along(x[i], l[i], h[i]);
        }
        let part = lanes_sum(&lanes);
        if far_enough(part) {
            return part;
        }
    }
    let mut to_box = lanes_sum(&lanes);
    for ((x, l), h) in qr.iter().zip(lr).zip(hr) {
        to_box += along(*x, *l, *h);
    }
    to_box
}

/// `x` if positive, else 0, without a branch (`maxsd`).
#[inline]
fn positive(x: f64) -> f64 {
    if x > 0.0 { x } else { 0.0 }
}

/// Whether growing the box `bounds` to hold `p` would change none of its
/// bits: `p` is inside, and has no coordinate ±0, which the box's bounds
/// may equal with the other sign (then [`grow`] decides, as it always did).
#[inline]
fn holds(bounds: &[f64], p: &[f64]) -> bool {
    let d = p.len();
    let (lo, hi) = (&bounds[..d], &bounds[d..2 * d]);
    let mut inside = true;
    for i in 0..d {
        inside &= (lo[i] <= p[i]) & (p[i] <= hi[i]) & (p[i] != 0.0);
    }
    inside
}

/// Grows the box `bounds` (minima, then maxima) to hold `p`.
#[inline]
fn grow(bounds: &mut [f64], p: &[f64]) {
    let (lo, hi) = bounds.split_at_mut(p.len());
    for ((x, l), h) in p.iter().zip(lo).zip(hi) {
        *l = l.min(*x);
        *h = h.max(*x);
    }
}

/// A leaf as a search reads it, wherever it is stored.
#[derive(Clone, Copy)]
struct LeafView<'a> {
    ids: &'a [u32],
    /// `ids.len()` points of `dims` coordinates, in the order of `ids`.
    points: &'a [f64],
    /// The box of `points`, `dims` minima then `dims` maxima (none when empty).
    bounds: &'a [f64],
}

impl LeafView<'_> {
    /// Squared distance from `q` to this leaf's box; the leaf holds points
    /// (an empty one has no box, and both searches skip it before asking).
    #[inline]
    fn box_distance2(&self, q: &[f64], far_enough: impl Fn(f64) -> bool) -> f64 {
        box_distance2(self.bounds, q, far_enough)
    }

    /// Offers this leaf's points (of ids below `b.below`) to `found`, the k best so far.
    #[inline]
    fn offer_points(&self, q: &[f64], b: Bounds, found: &mut Found) {
        let bound = b.bound;
        for (id, p) in self.ids.iter().zip(self.points.chunks_exact(q.len())) {
            if *id as usize >= b.below {
                continue;
            }
            let limit = if found.full() { found.farthest() } else { bound };
            let d2 = distance2_within(p, q, limit);
            if visit(d2, found, bound) {
                found.offer(*id, d2);
            }
        }
    }
}

impl Leaf {
    #[inline]
    fn view(&self) -> LeafView<'_> {
        LeafView { ids: &self.ids, points: &self.points, bounds: &self.bounds }
    }

    fn recompute_bounds(&mut self, dims: usize) {
        self.bounds.clear();
        let mut points = self.points.chunks_exact(dims);
        let Some(first) = points.next() else { return };
        self.bounds.extend_from_slice(first);
        self.bounds.extend_from_slice(first);
        for p in points {
            grow(&mut self.bounds, p);
        }
    }

    fn push(&mut self, id: u32, p: &[f64], dims: usize) {
        debug_assert_eq!(p.len(), dims);
        if self.ids.is_empty() {
            self.bounds.clear();
            self.bounds.extend_from_slice(p);
            self.bounds.extend_from_slice(p);
        } else {
            grow(&mut self.bounds, p);
        }
        self.ids.push(id);
        self.points.extend_from_slice(p);
    }
}

impl NeighbourIndex for KdTree {
    fn len(&self) -> usize {
        self.len
    }

    fn insert(&mut self, point: &[f64]) {
        let id = u32::try_from(self.len).expect("fewer than 2³² points");
        self.insert_with_id(id, point);
    }

    /// Takes the point out of its leaf (found by the path `old` takes down
    /// the tree, as when it was inserted), shrinks that leaf's box to what
    /// remains, and inserts `new` under the same id. Leaves are never merged.
    fn replace(&mut self, id: usize, old: &[f64], new: &[f64]) {
        let dims = self.dims;
        let (_, leaf) = self.leaf_of(old);
        let leaf = self.leaves.get_mut(leaf as usize);
        let at = leaf.ids.iter().position(|&i| i as usize == id).expect("the point is in the leaf its coordinates lead to");
        leaf.ids.swap_remove(at);
        let last = leaf.ids.len();
        leaf.points.copy_within(last * dims..(last + 1) * dims, at * dims);
        leaf.points.truncate(last * dims);
        leaf.recompute_bounds(dims);
        self.len -= 1;
        self.insert_with_id(id as u32, new);
    }

    fn nearest(&self, query: &[f64], k: usize, out: &mut Vec<Neighbour>) {
        self.nearest_within(query, k, f64::INFINITY, Approximation::EXACT, out);
    }

    fn nearest_within(&self, query: &[f64], k: usize, bound: f64, approximation: Approximation, out: &mut Vec<Neighbour>) {
        self.nearest_counted(query, k, bound, approximation, out);
    }

    fn nearest_below(&self, query: &[f64], k: usize, below: usize, bound: f64, approximation: Approximation, out: &mut Vec<Neighbour>) {
        self.nearest_among(query, k, below, bound, approximation, out);
    }

    fn heap_bytes(&self) -> usize {
        self.bytes(false)
    }

    fn work(&self) -> SearchWork {
        let [searches, nodes, leaves_read] = self.work.each_ref().map(|c| c.load(Ordering::Relaxed));
        SearchWork { searches, nodes, leaves_read }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::memory::index::BruteForce;
    use crate::space::distance2;
    use rand::{Rng as _, SeedableRng};

    const ORDERS: [SearchOrder; 2] = [SearchOrder::DepthFirst, SearchOrder::BestFirst];

    fn ids(v: &[Neighbour]) -> Vec<usize> {
        v.iter().map(|n| n.id).collect()
    }

    /// The squared distance of the farthest of `from`'s points from `q`: the
    /// bound that known neighbours set.
    fn bound_of(from: &[Neighbour], points: &[Vec<f64>], q: &[f64]) -> f64 {
        from.iter().map(|n| distance2(&points[n.id], q)).fold(0.0, f64::max)
    }

    /// The box and point distances give up only where the whole distance
    /// would also be past the limit, and the box's is otherwise exactly the
    /// sum `space::distance2` takes to the box's nearest point.
    #[test]
    fn partial_distances_decide_as_whole_ones() {
        let mut rng = crate::Rng::seed_from_u64(5);
        for dims in [1, 3, 4, 5, 15, 30] {
            for _ in 0..200 {
                let q: Vec<f64> = (0..dims).map(|_| rng.random_range(-1.0..1.0)).collect();
                let p: Vec<f64> = (0..dims).map(|_| rng.random_range(-1.0..1.0)).collect();
                let lo: Vec<f64> = (0..dims).map(|_| rng.random_range(-1.0..0.5)).collect();
                let hi: Vec<f64> = lo.iter().map(|l| l + rng.random_range(0.0..0.5)).collect();
                let bounds = [lo, hi].concat();
                // The box's nearest point to q is q clamped into it.
                let clamped: Vec<f64> = (0..dims).map(|d| q[d].clamp(bounds[d], bounds[dims + d])).collect();
                let whole_box = distance2(&q, &clamped);
                assert_eq!(box_distance2(&bounds, &q, |_| false).to_bits(), whole_box.to_bits());
                let limit = rng.random_range(0.0..dims as f64 * 0.5);
                let part = box_distance2(&bounds, &q, |d| d > limit);
                assert_eq!(part > limit, whole_box > limit, "box, {dims} dims");
                assert!(part <= whole_box);
                let part = distance2_within(&p, &q, limit);
                assert_eq!(part > limit, distance2(&p, &q) > limit, "point, {dims} dims");
            }
        }
    }

    /// 20 000 points of random walks that restart from the origin every 300
    /// steps, in a tree and a linear scan (and as a list).
    fn walks_from_rest(dims: usize, rng: &mut crate::Rng) -> (KdTree, BruteForce, Vec<Vec<f64>>) {
        let (mut tree, mut scan) = (KdTree::new(dims), BruteForce::new(dims));
        let mut points = Vec::new();
        let mut walk = vec![0.0; dims];
        for t in 0..20_000 {
            if t % 300 == 0 {
                walk.fill(0.0);
            }
            walk.iter_mut().for_each(|x| *x += rng.random_range(-0.01..0.01));
            tree.insert(&walk);
            scan.insert(&walk);
            points.push(walk.clone());
        }
        (tree, scan, points)
    }

    /// Random walks from the origin, the shape of the arm's memory: every
    /// query, plain or bounded by the previous answer, gives what a linear
    /// scan gives, in the same order.
    #[test]
    fn agrees_with_brute_force_on_walks_from_rest() {
        for dims in [2, 7, 15, 30] {
            let mut rng = crate::Rng::seed_from_u64(dims as u64);
            let (mut tree, mut scan) = (KdTree::new(dims), BruteForce::new(dims));
            let mut walk = vec![0.0; dims];
            let mut points: Vec<Vec<f64>> = Vec::new();
            let (mut want, mut got, mut previous) = (Vec::new(), Vec::new(), Vec::<Neighbour>::new());
            for t in 0..8000 {
                if t % 250 == 0 {
                    walk.fill(0.0);
                }
                walk.iter_mut().for_each(|x| *x += rng.random_range(-0.01..0.01));
                tree.insert(&walk);
                scan.insert(&walk);
                points.push(walk.clone());
                if t % 7 == 0 {
                    let q: Vec<f64> = walk.iter().map(|x| x + rng.random_range(-0.005..0.005)).collect();
                    scan.nearest(&q, 20, &mut want);
                    tree.nearest(&q, 20, &mut got);
                    assert_eq!(ids(&got), ids(&want), "dims {dims}, query {t}");
                    // Bounded by the previous answer's farthest point, seen
                    // from q, or by exactly the 20th distance, either order
                    // is still exact.
                    if previous.len() == 20 {
                        for order in ORDERS {
                            let exact = Approximation { order, ..Approximation::EXACT };
                            tree.nearest_within(&q, 20, bound_of(&previous, &points, &q), exact, &mut got);
                            assert_eq!(ids(&got), ids(&want), "dims {dims}, {order:?} bounded query {t}");
                            tree.nearest_within(&q, 20, want[19].dist2, exact, &mut got);
                            assert_eq!(ids(&got), ids(&want), "dims {dims}, {order:?} tight bound {t}");
                        }
                    }
                    previous.clone_from(&want);
                }
            }
            assert!(tree.leaves.len() > 8000 / BUCKET, "the tree split: {} leaves", tree.leaves.len());
        }
    }

    /// A (1 + ε)-approximate search returns k points, each at most 1 + ε
    /// times as far as the exact one of its rank, and is exact at ε = 0.
    #[test]
    fn approximate_search_keeps_its_guarantee() {
        let dims = 15;
        let mut rng = crate::Rng::seed_from_u64(4);
        let (tree, scan, _) = walks_from_rest(dims, &mut rng);
        let (mut want, mut got) = (Vec::new(), Vec::new());
        let mut inexact = 0;
        for _ in 0..300 {
            let q: Vec<f64> = (0..dims).map(|_| rng.random_range(-0.1..0.1)).collect();
            scan.nearest(&q, 20, &mut want);
            for (eps, order) in [0.0, 0.5, 1.0, 3.0].into_iter().flat_map(|e| ORDERS.map(|o| (e, o))) {
                // Also bounded, as the learner asks: by the exact 20th distance.
                for bound in [f64::INFINITY, want[19].dist2] {
                    tree.nearest_within(&q, 20, bound, Approximation { epsilon: eps, max_leaves: usize::MAX, order }, &mut got);
                    assert_eq!(got.len(), 20);
                    for (g, w) in got.iter().zip(&want) {
                        assert!(g.dist2 <= (1.0 + eps) * (1.0 + eps) * w.dist2 * (1.0 + 1e-12), "ε {eps} {order:?}: {g:?} vs {w:?}");
                    }
                    if eps == 0.0 {
                        assert_eq!(ids(&got), ids(&want), "{order:?}");
                    } else if ids(&got) != ids(&want) {
                        inexact += 1;
                    }
                }
            }
        }
        assert!(inexact > 0, "an approximate search that is always exact saves nothing");
    }

    /// A search capped at m leaves reads at most m once it holds k points (it
    /// reads on only to find k), returns k distinct points at their true
    /// distances, nearest first, never nearer than the exact k-th; uncapped
    /// it is exact. A bound (a poor one here) keeps every point within it.
    #[test]
    fn leaf_cap_bounds_the_leaves_read() {
        let dims = 15;
        let mut rng = crate::Rng::seed_from_u64(5);
        let (tree, scan, points) = walks_from_rest(dims, &mut rng);
        let (mut want, mut got) = (Vec::new(), Vec::new());
        let (mut binding, mut inexact) = ([0; 2], [0; 2]);
        for _ in 0..200 {
            let q: Vec<f64> = (0..dims).map(|_| rng.random_range(-0.1..0.1)).collect();
            scan.nearest(&q, 20, &mut want);
            // The bound that poor known neighbours set: 20 stored points at random.
            let some: Vec<Neighbour> = (0..20).map(|i| Neighbour { id: i * 997 + rng.random_range(0..997), dist2: 0.0 }).collect();
            let loose = bound_of(&some, &points, &q);
            for (o, order) in ORDERS.into_iter().enumerate() {
                let capped = |m| Approximation { epsilon: 0.0, max_leaves: m, order };
                let all = tree.nearest_counted(&q, 20, f64::INFINITY, capped(usize::MAX), &mut got);
                assert_eq!(ids(&got), ids(&want), "{order:?}");
                // With a cap of 1 the search stops as soon as it holds k: the
                // leaves it needs to fill k, whatever the cap.
                let fill = tree.nearest_counted(&q, 20, f64::INFINITY, capped(1), &mut got);
                for m in [1, 2, 8] {
                    for bounded in [false, true] {
                        let bound = if bounded { loose } else { f64::INFINITY };
                        let read = tree.nearest_counted(&q, 20, bound, capped(m), &mut got);
                        if !bounded {
                            assert!(read <= m.max(fill), "{order:?} cap {m}: read {read}, fill {fill}");
                        }
                        assert_eq!(got.len(), 20);
                        let mut seen = ids(&got);
                        seen.sort_unstable();
                        seen.dedup();
                        assert_eq!(seen.len(), 20, "{order:?}: an id twice");
                        for (i, n) in got.iter().enumerate() {
                            assert_eq!(n.dist2, distance2(&points[n.id], &q));
                            assert!(i == 0 || got[i - 1].dist2 <= n.dist2);
                            assert!(n.dist2 >= want[i].dist2);
                            if bounded {
                                assert!(n.dist2 <= loose, "{order:?}: beyond the bound");
                            }
                        }
                        if read < all && ids(&got) != ids(&want) {
                            inexact[o] += 1;
                        }
                    }
                }
                binding[o] += usize::from(all > 8);
            }
        }
        assert!(binding.iter().chain(&inexact).all(|&n| n > 0), "the cap never bound ({binding:?}) or never changed the answer ({inexact:?})");
    }

    /// Best first reads the nearest leaves: with the same cap it finds the
    /// exact neighbours more often than depth first, on walks from rest.
    #[test]
    fn best_first_reads_the_nearer_leaves() {
        let dims = 15;
        let mut rng = crate::Rng::seed_from_u64(6);
        let (tree, scan, _) = walks_from_rest(dims, &mut rng);
        let (mut want, mut got) = (Vec::new(), Vec::new());
        let mut found = [0; 2];
        for _ in 0..300 {
            let q: Vec<f64> = (0..dims).map(|_| rng.random_range(-0.1..0.1)).collect();
            scan.nearest(&q, 20, &mut want);
            for (o, order) in ORDERS.into_iter().enumerate() {
                tree.nearest_within(&q, 20, f64::INFINITY, Approximation { epsilon: 0.0, max_leaves: 4, order }, &mut got);
                found[o] += got.iter().filter(|g| want.iter().any(|w| w.id == g.id)).count();
            }
        }
        assert!(found[1] > found[0], "exact neighbours found, depth first {} against best first {}", found[0], found[1]);
    }

    /// Every split's box holds every point below it, after insertions and
    /// after points were moved (as a bounded memory moves them): the
    /// best-first search's keys are lower bounds.
    #[test]
    fn split_boxes_hold_their_subtrees() {
        fn check(tree: &KdTree, at: usize, inside: &[&[f64]]) -> usize {
            let holds = |p: &[f64]| inside.iter().all(|b| p.iter().enumerate().all(|(d, x)| b[d] <= *x && *x <= b[tree.dims + d]));
            match tree.nodes[at] {
                Node::Split { below, above, bbox, .. } => {
                    let mut boxes = inside.to_vec();
                    boxes.push(tree.boxes.row(bbox as usize));
                    check(tree, below as usize, &boxes) + check(tree, above as usize, &boxes)
                }
                Node::Leaf(leaf) => {
                    let leaf = &tree.leaves[leaf as usize];
                    assert!(leaf.points.chunks_exact(tree.dims).all(holds), "a point outside a box above it");
                    leaf.ids.len()
                }
            }
        }
        let dims = 7;
        let mut rng = crate::Rng::seed_from_u64(9);
        let (mut tree, _, points) = walks_from_rest(dims, &mut rng);
        assert_eq!(check(&tree, 0, &[]), points.len());
        assert!(tree.boxes.len() > 100, "the tree has splits");
        for id in (0..points.len()).step_by(7) {
            let to: Vec<f64> = points[id].iter().map(|x| x + rng.random_range(-0.3..0.3)).collect();
            tree.replace(id, &points[id], &to);
        }
        assert_eq!(check(&tree, 0, &[]), points.len());
    }

    /// A frozen copy, packed on its first search, answers every search as
    /// the tree does: the same neighbours at the same distances, bit for
    /// bit, in either order, exact, approximate, capped, bounded or among
    /// the first points only, and it counts the same work; a write to it
    /// unpacks it.
    #[test]
    fn a_packed_copy_answers_as_the_tree() {
        let mut rng = crate::Rng::seed_from_u64(15);
        let (tree, _, points) = walks_from_rest(15, &mut rng);
        let mut frozen = tree.frozen();
        assert!(frozen.packed.as_ref().is_some_and(|p| p.get().is_none()), "packed only once searched");
        let (mut want, mut got) = (Vec::new(), Vec::new());
        let bits = |v: &[Neighbour]| v.iter().map(|n| (n.id, n.dist2.to_bits())).collect::<Vec<_>>();
        for t in 0..300 {
            let p = &points[rng.random_range(0..points.len())];
            let q: Vec<f64> = p.iter().map(|x| x + rng.random_range(-0.02..0.02)).collect();
            let order = ORDERS[t % 2];
            let a = [
                Approximation { order, ..Approximation::EXACT },
                Approximation { epsilon: 1.0, max_leaves: usize::MAX, order },
                Approximation { epsilon: 0.0, max_leaves: 8, order },
            ][t % 3];
            let (k, below) = ([1, 20, 60][t % 3], [usize::MAX, points.len() / 2][t / 3 % 2]);
            tree.nearest_among(&q, k, below, f64::INFINITY, a, &mut want);
            frozen.nearest_among(&q, k, below, f64::INFINITY, a, &mut got);
            assert_eq!(bits(&got), bits(&want), "query {t}");
            let bound = want.last().map_or(f64::INFINITY, |n| n.dist2 * 1.5);
            tree.nearest_among(&q, k, below, bound, a, &mut want);
            frozen.nearest_among(&q, k, below, bound, a, &mut got);
            assert_eq!(bits(&got), bits(&want), "bounded query {t}");
        }
        assert!(frozen.packed.as_ref().is_some_and(|p| p.get().is_some()));
        let (w, f) = (tree.work(), frozen.work());
        assert_eq!((w.searches, w.nodes, w.leaves_read), (f.searches, f.nodes, f.leaves_read));
        assert!(frozen.heap_bytes() > tree.heap_bytes(), "the packed points are a second copy");
        frozen.insert(&points[0]);
        assert!(frozen.packed.is_none(), "a write unpacks");
    }

    /// A copy answers as the tree did when it was taken, bit for bit, however
    /// the tree changes after (points added, leaves split, boxes grown,
    /// points moved): as a tree built from the points of then, for every
    /// search, approximate and capped ones included. The tree itself answers
    /// as one built from its points of now.
    #[test]
    fn a_copy_is_unaffected_by_later_changes() {
        let dims = 15;
        let mut rng = crate::Rng::seed_from_u64(11);
        let (mut tree, _, mut points) = walks_from_rest(dims, &mut rng);
        let copy = tree.copy();
        assert!(copy.unshared_heap_bytes() < copy.heap_bytes() / 100, "{} of {}", copy.unshared_heap_bytes(), copy.heap_bytes());
        let searches: Vec<Approximation> = ORDERS
            .into_iter()
            .flat_map(|order| {
                [(0.0, usize::MAX), (1.0, usize::MAX), (0.0, 4), (1.0, 16)].map(|(epsilon, max_leaves)| Approximation { epsilon, max_leaves, order })
            })
            .collect();
        let queries: Vec<Vec<f64>> = (0..200).map(|_| (0..dims).map(|_| rng.random_range(-0.1..0.1)).collect()).collect();
        let answers = |t: &KdTree| {
            let mut out = Vec::new();
            let mut all = Vec::new();
            for (q, a) in queries.iter().zip(searches.iter().cycle()) {
                t.nearest_within(q, 20, f64::INFINITY, *a, &mut out);
                all.push(out.clone());
            }
            all
        };
        let (before, then) = (answers(&tree), points.clone());
        // Walks that leave the box of the first points, moves of some of
        // them, and walks again.
        let mut walk = vec![0.0; dims];
        for t in 0..5000 {
            walk.iter_mut().for_each(|x| *x += rng.random_range(-0.02..0.03));
            tree.insert(&walk);
            points.push(walk.clone());
            if t % 5 == 4 {
                let id = rng.random_range(0..points.len());
                let to: Vec<f64> = points[id].iter().map(|x| x + rng.random_range(-0.05..0.05)).collect();
                tree.replace(id, &points[id], &to);
                points[id] = to;
            }
        }
        let mut first = KdTree::new(dims);
        then.iter().for_each(|p| first.insert(p));
        assert_eq!(answers(&copy), before);
        assert_eq!(answers(&first), before);
        assert_eq!(copy.len(), 20_000);
        let (mut scan, mut want, mut got) = (BruteForce::new(dims), Vec::new(), Vec::new());
        points.iter().for_each(|p| scan.insert(p));
        for q in &queries {
            scan.nearest(q, 20, &mut want);
            tree.nearest(q, 20, &mut got);
            assert_eq!(ids(&got), ids(&want));
        }
    }

    /// Apart from the tree, a copy holds only the blocks written since it
    /// was taken: after one insertion, into a tree of 200 000 points, a
    /// block of leaves, one of nodes and a few of boxes, a few percent of it.
    #[test]
    fn a_copy_shares_what_the_tree_did_not_write() {
        let dims = 15;
        let mut rng = crate::Rng::seed_from_u64(12);
        let mut tree = KdTree::new(dims);
        let mut walk = vec![0.0; dims];
        let mut step = |tree: &mut KdTree, t: usize| {
            if t.is_multiple_of(300) {
                walk.fill(0.0);
            }
            walk.iter_mut().for_each(|x| *x += rng.random_range(-0.01..0.01));
            tree.insert(&walk);
        };
        (0..200_000).for_each(|t| step(&mut tree, t));
        let copy = tree.copy();
        let own = |copy: &KdTree| copy.unshared_heap_bytes() as f64 / copy.heap_bytes() as f64;
        assert!(own(&copy) < 0.001, "{}", own(&copy));
        step(&mut tree, 200_000);
        assert!(own(&copy) < 0.05, "{}", own(&copy));
    }

    /// A bucket of equal points is not split, and still answers.
    #[test]
    fn equal_points_stay_in_one_growing_leaf() {
        let mut tree = KdTree::new(3);
        for _ in 0..200 {
            tree.insert(&[1.0, 2.0, 3.0]);
        }
        tree.insert(&[1.0, 2.0, 4.0]);
        let mut out = Vec::new();
        tree.nearest(&[1.0, 2.0, 4.1], 3, &mut out);
        assert_eq!(out[0].id, 200);
        assert!((out[1].dist2 - 1.21).abs() < 1e-12);
        assert_eq!(tree.len(), 201);
    }

    #[test]
    fn fewer_points_than_k_and_k_zero() {
        let mut tree = KdTree::new(2);
        let mut out = Vec::new();
        tree.nearest(&[0.0, 0.0], 3, &mut out);
        assert!(out.is_empty());
        tree.insert(&[1.0, 0.0]);
        tree.insert(&[0.0, 0.5]);
        tree.nearest(&[0.0, 0.0], 3, &mut out);
        assert_eq!(ids(&out), vec![1, 0]);
        tree.nearest(&[0.0, 0.0], 0, &mut out);
        assert!(out.is_empty());
    }

    /// The work counters add up what each search did: one search, the leaves
    /// `nearest_counted` says it read, and at least one node per leaf read;
    /// a tree that is one leaf costs one node a search.
    #[test]
    fn work_counts_every_search() {
        let mut tree = KdTree::new(2);
        for i in 0..10 {
            tree.insert(&[f64::from(i), 0.0]);
        }
        let mut out = Vec::new();
        tree.nearest(&[3.0, 0.0], 2, &mut out);
        assert_eq!(tree.work(), SearchWork { searches: 1, nodes: 1, leaves_read: 1 });
        let (dims, mut rng) = (15, crate::Rng::seed_from_u64(5));
        let (tree, _, points) = walks_from_rest(dims, &mut rng);
        let mut read = 0;
        for (i, order) in (0..50).zip(ORDERS.iter().cycle()) {
            let exact = Approximation { order: *order, ..Approximation::EXACT };
            read += tree.nearest_counted(&points[i * 37], 20, f64::INFINITY, exact, &mut out);
        }
        let work = tree.work();
        assert_eq!((work.searches, work.leaves_read), (50, read as u64));
        assert!(read >= 50 && work.nodes > work.leaves_read, "{work:?}");
    }
}
