//! The learner's memory: every (key, command, outcome) it experienced, and a
//! nearest-neighbour index over the keys. For the arm a sample is one
//! micro-action (θ, Δθ, Δx); for the episodic arm one posture and its hand.
//!
//! The memory is all the learner knows of its body: Jacobians and inverse
//! models are computed from it, never from the body's own model.

pub mod index;

pub use index::{IndexKind, Neighbour, NeighbourIndex};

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

    pub fn key(&self, i: usize) -> &[f64] {
        &self.keys[i * self.key_dims..(i + 1) * self.key_dims]
    }

    /// The k nearest samples to `key`, searching only as far as the k-th
    /// nearest of the `hints` (sample ids the caller expects to be close, such
    /// as the previous query's neighbours) and of the newest samples: consecutive
    /// queries of a moving arm are close, so this bound prunes most of the index
    /// while the answer stays exact.
    pub fn nearest_hinted(&self, key: &[f64], k: usize, hints: &[usize], out: &mut Vec<Neighbour>) {
        const NEWEST: usize = 8;
        let n = self.len();
        let mut bound = [f64::INFINITY; 64];
        let k_b = k.min(bound.len());
        let mut seen = 0;
        let newest = n.saturating_sub(NEWEST)..n;
        for id in hints.iter().copied().filter(|id| !newest.contains(id)).chain(newest.clone()) {
            let d: f64 = self.key(id).iter().zip(key).map(|(a, b)| (a - b) * (a - b)).sum();
            seen += 1;
            // Keep the k_b smallest distances, sorted.
            if d < bound[k_b - 1] {
                let at = bound[..k_b].partition_point(|b| *b <= d);
                bound.copy_within(at..k_b - 1, at + 1);
                bound[at] = d;
            }
        }
        if k > 0 && k == k_b && seen >= k && bound[k - 1].is_finite() {
            // Inclusive of the bound itself, with room for rounding.
            self.index.nearest_within(key, k, bound[k - 1] * (1.0 + 1e-9), out);
        } else {
            self.index.nearest(key, k, out);
        }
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
