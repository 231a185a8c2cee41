//! A k-d tree packed for reading: the nodes, boxes and points of a
//! [`KdTree`] in a few contiguous arrays.
//!
//! The tree grows one point at a time, so each leaf holds its points and
//! its box in allocations of their own, and the boxes of the splits sit in
//! blocks in the order the splits happened. A search reads a few hundred
//! boxes and some fifty leaves scattered over the heap, and its time is
//! then mostly the caches' misses (docs/results/performance.md). A tree
//! that stops growing (the copy an evaluation reads) can be laid out for
//! its reader instead:
//! - every node keeps its number, so a search walks and queues the same
//!   nodes in the same order, ties included, and returns the same
//!   neighbours bit for bit;
//! - every node's box (a split's, or a leaf's own) is stored at its
//!   number; the two children of a split are numbered one after the other,
//!   so the boxes a search compares, the near and the far child's, are
//!   neighbours in memory;
//! - the leaves' points are stored leaf after leaf in the tree's depth-first
//!   order, so a leaf is one run of memory, and leaves near in space are
//!   near in memory.

use super::{Cells, KdTree, LeafView, Node};

#[derive(Debug)]
pub(in crate::memory) struct Packed {
    dims: usize,
    /// The tree's nodes under their numbers; a split's `bbox` and a leaf's
    /// number are the node's own, which number its box and its span.
    nodes: Vec<Node>,
    /// `2 · dims` per node: its box (minima, then maxima); unused for an
    /// empty leaf.
    boxes: Vec<f64>,
    /// Per node, where its leaf's ids start in `ids` and how many (0, 0 for
    /// a split).
    spans: Vec<(u32, u32)>,
    ids: Vec<u32>,
    /// `dims` coordinates per id of `ids`.
    points: Vec<f64>,
}

impl Packed {
    /// `tree`, packed.
    pub(in crate::memory) fn of(tree: &KdTree) -> Self {
        let (dims, n) = (tree.dims, tree.nodes.len());
        let w = 2 * dims;
        let mut packed = Self {
            dims,
            nodes: Vec::with_capacity(n),
            boxes: vec![0.0; n * w],
            spans: vec![(0, 0); n],
            ids: Vec::with_capacity(tree.len),
            points: Vec::with_capacity(tree.len * dims),
        };
        for at in 0..n {
            let node = tree.nodes[at];
            packed.nodes.push(match node {
                Node::Split { axis, value, below, above, bbox } => {
                    packed.boxes[at * w..(at + 1) * w].copy_from_slice(tree.boxes.row(bbox as usize));
                    Node::Split { axis, value, below, above, bbox: at as u32 }
                }
                Node::Leaf(_) => Node::Leaf(at as u32),
            });
        }
        // The points, depth first.
        let mut stack = vec![0u32];
        while let Some(at) = stack.pop() {
            match tree.nodes[at as usize] {
                Node::Split { below, above, .. } => stack.extend([above, below]),
                Node::Leaf(leaf) => {
                    let leaf = &tree.leaves[leaf as usize];
                    let at = at as usize;
                    packed.spans[at] = (packed.ids.len() as u32, leaf.ids.len() as u32);
                    packed.ids.extend_from_slice(&leaf.ids);
                    packed.points.extend_from_slice(&leaf.points);
                    if !leaf.ids.is_empty() {
                        packed.boxes[at * w..(at + 1) * w].copy_from_slice(&leaf.bounds);
                    }
                }
            }
        }
        packed
    }

    pub(in crate::memory) fn heap_bytes(&self) -> usize {
        std::mem::size_of::<Node>() * self.nodes.capacity()
            + 8 * (self.boxes.capacity() + self.points.capacity())
            + 8 * self.spans.capacity()
            + 4 * self.ids.capacity()
    }
}

impl Cells for Packed {
    #[inline]
    fn node(&self, at: u32) -> Node {
        self.nodes[at as usize]
    }

    #[inline]
    fn split_box(&self, at: u32) -> &[f64] {
        let w = 2 * self.dims;
        &self.boxes[at as usize * w..(at as usize + 1) * w]
    }

    #[inline]
    fn leaf(&self, at: u32) -> LeafView<'_> {
        let (start, len) = self.spans[at as usize];
        let (start, len, w) = (start as usize, len as usize, 2 * self.dims);
        let bounds = if len == 0 { &[][..] } else { &self.boxes[at as usize * w..(at as usize + 1) * w] };
        LeafView { ids: &self.ids[start..start + len], points: &self.points[start * self.dims..(start + len) * self.dims], bounds }
    }
}
