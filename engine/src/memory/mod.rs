//! The learner's memory: every (key, command, outcome) it experienced, and a
//! nearest-neighbour index over the keys. For the arm a sample is one
//! micro-action (θ, Δθ, Δx); for the episodic arm one posture and its hand.
//!
//! The memory is all the learner knows of its body: Jacobians and inverse
//! models are computed from it, never from the body's own model.

pub mod index;
pub mod kd_tree;

mod cursor;

pub use cursor::NeighbourCursor;
pub use index::{Approximation, IndexKind, Neighbour, NeighbourIndex};

/// Append-only sample store with a nearest-neighbour index over the keys.
pub struct Memory {
    key_dims: usize,
    command_dims: usize,
    outcome_dims: usize,
    index: Box<dyn NeighbourIndex>,
    keys: Vec<f64>,
    commands: Vec<f64>,
    outcomes: Vec<f64>,
}

impl std::fmt::Debug for Memory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Memory").field("len", &self.len()).field("key_dims", &self.key_dims).finish()
    }
}

impl Memory {
    pub fn new(kind: IndexKind, key_dims: usize, command_dims: usize, outcome_dims: usize) -> Self {
        Self {
            key_dims,
            command_dims,
            outcome_dims,
            index: index::build(kind, key_dims),
            keys: Vec::new(),
            commands: Vec::new(),
            outcomes: Vec::new(),
        }
    }

    pub fn len(&self) -> usize {
        self.index.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn key_dims(&self) -> usize {
        self.key_dims
    }

    /// Stores one sample.
    pub fn push(&mut self, key: &[f64], command: &[f64], outcome: &[f64]) {
        debug_assert_eq!(
            (key.len(), command.len(), outcome.len()),
            (self.key_dims, self.command_dims, self.outcome_dims)
        );
        self.index.insert(key);
        self.keys.extend_from_slice(key);
        self.commands.extend_from_slice(command);
        self.outcomes.extend_from_slice(outcome);
    }

    /// The k samples whose keys are nearest to `key`, nearest first.
    pub fn nearest(&self, key: &[f64], k: usize, out: &mut Vec<Neighbour>) {
        self.index.nearest(key, k, out);
    }

    /// [`Self::nearest`], within the `approximation` where the index can be
    /// approximate (see [`Approximation`]), and faster when
    /// `hints` holds k distinct samples near `key` (the neighbours of a nearby
    /// earlier query, say): the farthest of them bounds the search.
    pub fn nearest_hinted(&self, key: &[f64], k: usize, approximation: Approximation, hints: &[Neighbour], out: &mut Vec<Neighbour>) {
        let bound = if k > 0 && hints.len() >= k {
            hints[..k].iter().map(|h| crate::space::distance2(self.key(h.id), key)).fold(0.0, f64::max)
        } else {
            f64::INFINITY
        };
        self.index.nearest_within(key, k, bound, approximation, out);
    }

    /// The same answer as [`Self::nearest`], through a caller's cursor that
    /// remembers the neighbourhood of its previous query (see [`NeighbourCursor`]).
    pub fn nearest_with(&self, cursor: &mut NeighbourCursor, key: &[f64], k: usize, out: &mut Vec<Neighbour>) {
        cursor.nearest(self, key, k, out);
    }

    pub(crate) fn index(&self) -> &dyn NeighbourIndex {
        self.index.as_ref()
    }

    pub fn key(&self, i: usize) -> &[f64] {
        &self.keys[i * self.key_dims..(i + 1) * self.key_dims]
    }

    pub fn command(&self, i: usize) -> &[f64] {
        &self.commands[i * self.command_dims..(i + 1) * self.command_dims]
    }

    pub fn outcome(&self, i: usize) -> &[f64] {
        &self.outcomes[i * self.outcome_dims..(i + 1) * self.outcome_dims]
    }

    /// Approximate heap bytes held (samples and index), for benchmarks.
    pub fn heap_bytes(&self) -> usize {
        8 * (self.keys.capacity() + self.commands.capacity() + self.outcomes.capacity()) + self.index.heap_bytes()
    }
}
